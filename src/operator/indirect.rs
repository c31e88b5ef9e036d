//! Δᴬ and Δᴸ: the indirect discretization (3.3) of the Gauss formula (3.2),
//!
//! `Δf(p_i) = 1/(2𝒜(p_i)) Σ_j n̄_jᵀ [∇f(p_j) + ∇f(p_{j₊})]`,
//!
//! with `n̄_j` the outward normal of the edge `[p_j p_{j₊}]` in the face `(i, j, j₊)`, of length
//! `‖p_j − p_{j₊}‖` ((3.6); computed as `e × N/‖N‖`, `e = p_{j₊} − p_j`, `N` the face normal), and
//! `𝒜(p_i)` the total area of the fan. The gradient is ∇ᴬ (4.2) for Δᴬ, ∇ᴸ (Section 4.2) for Δᴸ
//! ([`super::gradient`]); the row is composed from the gradient operator's rows, so
//! `Δ = D·G` exactly, with `D` the `N × 3N` edge-flux matrix. Neighbour `j_k` receives
//! `(n̄_{k−1} + n̄_k)/(2𝒜)` against its three gradient rows.
//!
//! Convention: the crate's (Δ = div ∇, `L·1 = 0` to rounding, `Δx = −(κ₁+κ₂) n`). Exact (zero) for
//! linear `f` on planar meshes. Convergent (Corollary 3.1) where the neighbours' gradients are
//! `O(h²)`, i.e. under (4.4) at every neighbour — the four- and three-directional grids.
//!
//! **Boundary and validity:** vertex `i` is valid iff it is interior with a non-degenerate fan and
//! every neighbour is interior with a valid gradient row. A boundary neighbour's ∇ᴬ is defined but
//! only first-order (no fan symmetry), which Corollary 3.1 does not allow, so such vertices are
//! [`VertexStatus::NearBoundary`] for both Δᴬ and Δᴸ; a neighbour with a degenerate gradient makes
//! the vertex [`VertexStatus::Degenerate`].
//!
//! Cost: O(Σ_j valence(j)) per vertex (two-ring support, about 19 columns at valence 6). Δᴬ and
//! Δᴸ never build the gradient matrix: each block of rows computes the gradients it needs once and
//! merges its rows straight from them ([`divergence_of`] composes with an assembled one).
// Fans are cyclic (k and k + 1 index the ring together), and `!(x > t)` is the comparison that
// also rejects NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use std::cell::RefCell;

use crate::error::Result;
use crate::geometry::{add, cross, norm, scale, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::gradient::{averaged_row_with, loop_row_with, ring_status_with};
use crate::operator::sparse::{join_blocks, BoundedRows, Ranker, RowBlock};
use crate::operator::{assemble_rows, one_ring_status, Operator, RowBuilder, Scheme, VertexStatus};

/// Δᴬ: (3.3) on the averaged gradient ∇ᴬ.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
pub fn averaged_gradient_laplacian(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    Ok(compose_fused(
        mesh,
        topology,
        true,
        Scheme::AveragedGradient,
    ))
}

/// Δᴸ: (3.3) on the Loop limit gradient ∇ᴸ.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
pub fn loop_gradient_laplacian(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    Ok(compose_fused(mesh, topology, false, Scheme::LoopGradient))
}

/// (3.3) on an arbitrary `3N × N` gradient operator `grad` (rows `3j..3j+2` = x, y, z at `p_j`):
/// the divergence of `grad` over each interior fan. Rows follow the validity rule of the module docs.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `grad` or `topology` does not match `mesh`.
pub fn divergence_of(
    mesh: &TriMesh,
    topology: &Topology,
    grad: &Operator,
    scheme: Scheme,
) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    if grad.matrix().nrows() != 3 * n || grad.matrix().ncols() != n || grad.status().len() != n {
        return Err(crate::Error::LengthMismatch {
            what: "gradient operator rows",
            expected: 3 * n,
            found: grad.matrix().nrows(),
        });
    }
    Ok(compose(mesh, topology, grad, scheme))
}

fn compose(mesh: &TriMesh, topology: &Topology, grad: &Operator, scheme: Scheme) -> Operator {
    let n = mesh.vertex_count();
    let (matrix, status) = assemble_rows(n, n, 1, |i, row| {
        divergence_row(mesh, topology, grad, i, row)
    });
    Operator::new(scheme, matrix, status)
}

/// Writes vertex `i`'s row of (3.3) on the gradient operator `grad` and returns its status.
pub(crate) fn divergence_row(
    mesh: &TriMesh,
    topology: &Topology,
    grad: &Operator,
    i: usize,
    row: &mut RowBuilder,
) -> VertexStatus {
    if let Some(s) = one_ring_status(mesh, topology, i) {
        return s;
    }
    let pos = mesh.positions();
    let g = grad.matrix();
    let ring = topology.one_ring(i);
    let m = ring.len();
    for &j in ring {
        let j = j as usize;
        if topology.is_boundary(j) {
            return VertexStatus::NearBoundary;
        }
        if !grad.status()[j].is_valid() {
            return VertexStatus::Degenerate;
        }
    }
    let p = pos[i];
    let at = |k: usize| pos[ring[k % m] as usize];
    // Doubled area of face (i, j_k, j_{k+1}) and its n̄_k = e × N / ‖N‖.
    let face = |k: usize| {
        let (a, b) = (at(k), at(k + 1));
        let nn = cross(sub(a, p), sub(b, p));
        let l = norm(nn);
        (scale(cross(sub(b, a), nn), 1.0 / l), l)
    };
    let area2: f64 = (0..m).map(|k| face(k).1).sum();
    // 1/(2𝒜) = 1/area2.
    let s = 1.0 / area2;
    SCRATCH.with(|cell| {
        let (slot, acc) = &mut *cell.borrow_mut();
        if slot.len() < g.ncols() {
            slot.resize(g.ncols(), u32::MAX);
        }
        acc.clear();
        let mut prev = face(m - 1).0;
        for k in 0..m {
            let cur = face(k).0;
            // j_k borders the edges k−1 and k.
            add_gradient_rows(g, ring[k] as usize, scale(add(prev, cur), s), slot, acc);
            prev = cur;
        }
        for &(c, _) in acc.iter() {
            slot[c as usize] = u32::MAX;
        }
        // Sorted input is the assembler's cheap case.
        acc.sort_unstable_by_key(|e| e.0);
        for &(c, v) in acc.iter() {
            row.push(c, v);
        }
    });
    VertexStatus::Valid
}

/// Column → slot map and merged `(column, value)` entries.
type Scratch = (Vec<u32>, Vec<(u32, f64)>);

thread_local! {
    /// Per thread: column → slot in the row being merged (`u32::MAX` when absent; reset after each
    /// row), and the merged entries. Merging here leaves the assembler about 19 entries to sort at
    /// valence 6 instead of about 42.
    static SCRATCH: RefCell<Scratch> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// Adds `w · [row 3j; row 3j+1; row 3j+2]` of the gradient matrix to the merged row `acc`.
#[inline]
fn add_gradient_rows(
    g: &crate::SparseMatrix,
    j: usize,
    w: [f64; 3],
    slot: &mut [u32],
    acc: &mut Vec<(u32, f64)>,
) {
    let mut add = |c: u32, v: f64| {
        let s = &mut slot[c as usize];
        if *s == u32::MAX {
            *s = acc.len() as u32;
            acc.push((c, v));
        } else {
            acc[*s as usize].1 += v;
        }
    };
    let (c0, v0) = g.row(3 * j);
    let (c1, v1) = g.row(3 * j + 1);
    let (c2, v2) = g.row(3 * j + 2);
    if c0 == c1 && c1 == c2 {
        // The gradient schemes store the same columns in all three rows.
        for (idx, &c) in c0.iter().enumerate() {
            add(c, w[0] * v0[idx] + w[1] * v1[idx] + w[2] * v2[idx]);
        }
    } else {
        for (r, (cs, vs)) in [(c0, v0), (c1, v1), (c2, v2)].into_iter().enumerate() {
            for (&c, &v) in cs.iter().zip(vs) {
                add(c, w[r] * v);
            }
        }
    }
}

/// Per-block gradient cache and row merge state of [`compose_fused`].
#[derive(Default)]
struct Fused {
    /// Vertex → index into `start`/`status` (`u32::MAX` when not cached; reset after each block).
    gslot: Vec<u32>,
    /// Column → slot in `acc_cols`/`acc_vals` (`u32::MAX` when absent; reset after each row).
    cslot: Vec<u32>,
    /// Cached vertices, their first entry in `cols`/`weights`, and their gradient status.
    cached: Vec<u32>,
    start: Vec<u32>,
    status: Vec<VertexStatus>,
    /// Gradient columns and weights of the cached vertices: the one-ring in order, then the centre
    /// for ∇ᴬ.
    cols: Vec<u32>,
    weights: Vec<[f64; 3]>,
    /// The row's neighbours' gradients, as ranges of `cols`/`weights`.
    spans: Vec<(u32, u32)>,
    /// The row being merged: columns and values, the first `acc_len` of them (the arrays only grow).
    acc_cols: Vec<u32>,
    acc_vals: Vec<f64>,
    acc_len: usize,
    /// The edge normals `n̄_k` of the row's fan.
    normals: Vec<[f64; 3]>,
    /// Sorts the merged row into place.
    ranker: Ranker,
}

thread_local! {
    static FUSED: RefCell<Fused> = RefCell::new(Fused::default());
}

/// Δᴬ (`averaged`) or Δᴸ without the gradient matrix: each block of rows computes the gradient
/// weights of the vertices it touches once (a halo of neighbours is recomputed by adjacent blocks),
/// keeps them in a small cache, and writes its two-ring rows merged and sorted. The arithmetic is the
/// same as composing with the assembled gradient, entry for entry and in the same order, so the
/// result equals `divergence_of(gradient)`, which would write and re-read a `3N × N` matrix larger
/// than the result.
///
/// Rows go straight into the final arrays, at offsets from [`two_ball_bound`], which is exact on
/// common meshes; shorter rows are moved up afterwards. A row longer than its bound (possible only
/// on tiny closed meshes such as the octahedron) sends the whole assembly to
/// [`compose_fused_blocks`], which needs no bound.
fn compose_fused(mesh: &TriMesh, topology: &Topology, averaged: bool, scheme: Scheme) -> Operator {
    use rayon::prelude::*;
    const BLOCK: usize = 16384;
    let n = mesh.vertex_count();
    let degenerate = degenerate_faces(mesh);
    let bounds: Vec<usize> = (0..n)
        .into_par_iter()
        .map(|i| two_ball_bound(topology, i))
        .collect();
    let mut starts = Vec::with_capacity(n + 1);
    starts.push(0usize);
    for (i, b) in bounds.iter().enumerate() {
        starts.push(starts[i] + b);
    }
    drop(bounds);
    let mut rows = BoundedRows::new(starts);
    let (starts, blocks) = rows.blocks(BLOCK);
    let (exact, overflow) = blocks
        .into_par_iter()
        .map(|slots| {
            FUSED.with(|cell| {
                let f = &mut *cell.borrow_mut();
                let (mut exact, mut overflow) = (true, false);
                for i in slots.lo..slots.hi {
                    let s = merged_row(mesh, topology, averaged, &degenerate, i, f);
                    let span = starts[i] - slots.base..starts[i + 1] - slots.base;
                    let len = f.acc_len;
                    let len = if len > span.len() {
                        overflow = true;
                        0
                    } else {
                        let to = span.start..span.start + len;
                        let placed = f.ranker.place(
                            &f.acc_cols[..len],
                            &f.acc_vals[..len],
                            &mut slots.cols[to.clone()],
                            &mut slots.vals[to],
                        );
                        debug_assert!(placed, "merged columns are distinct");
                        len
                    };
                    exact &= len == span.len();
                    (slots.status[i - slots.lo], slots.lens[i - slots.lo]) = (s, len);
                }
                end_block(f);
                (exact, overflow)
            })
        })
        .reduce(|| (true, false), |a, b| (a.0 && b.0, a.1 || b.1));
    if overflow {
        return compose_fused_blocks(mesh, topology, averaged, scheme, &degenerate);
    }
    let (matrix, status) = rows.finish(exact, n);
    Operator::new(scheme, matrix, status)
}

/// Per face, whether it is degenerate: each face is in three fans, and each fan is checked as a
/// row's and as a gradient's.
fn degenerate_faces(mesh: &TriMesh) -> Vec<bool> {
    use rayon::prelude::*;
    (0..mesh.face_count())
        .into_par_iter()
        .map(|t| mesh.is_degenerate(t))
        .collect()
}

/// An upper bound of the length of vertex `i`'s row: its two-ring ball, counted from valences.
/// Interior neighbour `j_k` adds its neighbours other than `i, j_{k±1}`, `valence − 3` of them; the
/// vertex across `[j_k, j_{k+1}]` is one of those of both `j_k` and `j_{k+1}`, unless either has
/// valence 3 (then it is `j_{k−1}` or `j_{k+2}`), so it is counted once less. Further coincidences
/// only shorten the row. 0 where the row is known to be empty (boundary, or a boundary neighbour).
fn two_ball_bound(topology: &Topology, i: usize) -> usize {
    let ring = topology.one_ring(i);
    if ring.is_empty()
        || topology.is_boundary(i)
        || ring.iter().any(|&j| topology.is_boundary(j as usize))
    {
        return 0;
    }
    let m = ring.len();
    let valence = |k: usize| topology.valence(ring[k] as usize);
    let mut b = valence(0);
    (0..m).rev().fold(1 + m, |bound, k| {
        let a = valence(k);
        let bound = bound + a.saturating_sub(3) - usize::from(a != 3 && b != 3);
        b = a;
        bound
    })
}

/// The same rows as [`compose_fused`], each block into its own buffers, joined at the end.
fn compose_fused_blocks(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    scheme: Scheme,
    degenerate: &[bool],
) -> Operator {
    use rayon::prelude::*;
    const BLOCK: usize = 16384;
    let n = mesh.vertex_count();
    let blocks: Vec<RowBlock> = (0..n.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let (lo, hi) = (b * BLOCK, ((b + 1) * BLOCK).min(n));
            FUSED.with(|cell| {
                let f = &mut *cell.borrow_mut();
                let mut out = RowBlock {
                    lens: Vec::with_capacity(hi - lo),
                    cols: Vec::with_capacity((hi - lo) * 20),
                    vals: Vec::with_capacity((hi - lo) * 20),
                    status: Vec::with_capacity(hi - lo),
                };
                for i in lo..hi {
                    let st = merged_row(mesh, topology, averaged, degenerate, i, f);
                    let (at, len) = (out.cols.len(), f.acc_len);
                    out.cols.resize(at + len, 0);
                    out.vals.resize(at + len, 0.0);
                    let placed = f.ranker.place(
                        &f.acc_cols[..len],
                        &f.acc_vals[..len],
                        &mut out.cols[at..],
                        &mut out.vals[at..],
                    );
                    debug_assert!(placed, "merged columns are distinct");
                    out.lens.push(len);
                    out.status.push(st);
                }
                end_block(f);
                out
            })
        })
        .collect();
    let (matrix, status) = join_blocks(blocks, n, n);
    Operator::new(scheme, matrix, status)
}

/// Forgets the block's cached gradients.
fn end_block(f: &mut Fused) {
    for &j in &f.cached {
        f.gslot[j as usize] = u32::MAX;
    }
    f.cached.clear();
    f.start.clear();
    f.status.clear();
    f.cols.clear();
    f.weights.clear();
}

/// The cache index of vertex `j`'s gradient, computing it on first use.
#[inline]
fn cached_gradient(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    degenerate: &[bool],
    j: usize,
    f: &mut Fused,
) -> usize {
    let slot = f.gslot[j];
    if slot != u32::MAX {
        return slot as usize;
    }
    let start = f.weights.len();
    let len = topology.valence(j) + usize::from(averaged);
    f.cols.extend_from_slice(topology.one_ring(j));
    if averaged {
        f.cols.push(j as u32);
    }
    f.weights.resize(start + len, [0.0; 3]);
    let w = &mut f.weights[start..];
    let mut st = if averaged {
        averaged_row_with(mesh, topology, j, w, |f| degenerate[f])
    } else {
        loop_row_with(mesh, topology, j, w, |f| degenerate[f])
    };
    // As the gradient assembly does: a non-finite gradient is degenerate.
    if st.is_valid() && !w.iter().flatten().all(|x| x.is_finite()) {
        st = VertexStatus::Degenerate;
    }
    let idx = f.cached.len();
    f.gslot[j] = idx as u32;
    f.cached.push(j as u32);
    f.start.push(start as u32);
    f.status.push(st);
    idx
}

/// [`divergence_row`] on the cached gradient weights: row `i` merged into the first `f.acc_len` of
/// `f.acc_cols`/`f.acc_vals`, distinct columns in no order; empty unless the row is valid (a
/// non-finite row is [`VertexStatus::Degenerate`]).
fn merged_row(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    degenerate: &[bool],
    i: usize,
    f: &mut Fused,
) -> VertexStatus {
    let n = mesh.vertex_count();
    if f.gslot.len() < n {
        f.gslot.resize(n, u32::MAX);
        f.cslot.resize(n, u32::MAX);
    }
    f.acc_len = 0;
    if let Some(s) = ring_status_with(topology, i, |t| degenerate[t]) {
        return s;
    }
    let pos = mesh.positions();
    let ring = topology.one_ring(i);
    let m = ring.len();
    // Room for every gradient entry; the merged row is `len` long.
    let mut most = 0;
    f.spans.clear();
    for &j in ring {
        let j = j as usize;
        if topology.is_boundary(j) {
            return VertexStatus::NearBoundary;
        }
        let c = cached_gradient(mesh, topology, averaged, degenerate, j, f);
        if !f.status[c].is_valid() {
            return VertexStatus::Degenerate;
        }
        let len = topology.valence(j) + usize::from(averaged);
        f.spans.push((f.start[c], len as u32));
        most += len;
    }
    let p = pos[i];
    // n̄_k of every face, and the doubled fan area, in one pass.
    f.normals.resize(m, [0.0; 3]);
    let mut area2 = 0.0;
    let mut a = pos[ring[0] as usize];
    let next = ring[1..].iter().chain(&ring[..1]);
    for (normal, &jn) in f.normals.iter_mut().zip(next) {
        let b = pos[jn as usize];
        let nn = cross(sub(a, p), sub(b, p));
        let l = norm(nn);
        *normal = scale(cross(sub(b, a), nn), 1.0 / l);
        area2 += l;
        a = b;
    }
    let s = 1.0 / area2;
    let Fused {
        cslot,
        cols,
        weights,
        spans,
        acc_cols,
        acc_vals,
        acc_len,
        normals,
        ..
    } = f;
    if acc_cols.len() < most {
        acc_cols.resize(most, 0);
        acc_vals.resize(most, 0.0);
    }
    // Every column is a vertex (`cslot` has one slot per vertex), and the row is never longer than
    // its `most` entries, so the unchecked accesses below stay in bounds.
    debug_assert!(cslot.len() >= n && acc_cols.len() >= most && acc_vals.len() >= most);
    let (cslot, acc_cols, acc_vals) = (&mut cslot[..], &mut acc_cols[..], &mut acc_vals[..]);
    let mut len = 0;
    let mut prev = normals[m - 1];
    for (&cur, &(at, count)) in normals.iter().zip(spans.iter()) {
        let w = scale(add(prev, cur), s);
        prev = cur;
        let span = at as usize..(at + count) as usize;
        for (&c, g) in cols[span.clone()].iter().zip(&weights[span]) {
            let v = w[0] * g[0] + w[1] * g[1] + w[2] * g[2];
            debug_assert!((c as usize) < n && len < most);
            // SAFETY: `c < n ≤ cslot.len()` and `len < most ≤ acc_*.len()` (see above).
            unsafe {
                let sl = cslot.get_unchecked_mut(c as usize);
                if *sl == u32::MAX {
                    *sl = len as u32;
                    *acc_cols.get_unchecked_mut(len) = c;
                    *acc_vals.get_unchecked_mut(len) = v;
                    len += 1;
                } else {
                    *acc_vals.get_unchecked_mut(*sl as usize) += v;
                }
            }
        }
    }
    for &c in &acc_cols[..len] {
        cslot[c as usize] = u32::MAX;
    }
    if !acc_vals[..len].iter().all(|v| v.is_finite()) {
        return VertexStatus::Degenerate;
    }
    *acc_len = len;
    VertexStatus::Valid
}
