//! Δᴬ and Δᴸ: the indirect discretization (3.3) of the Gauss formula (3.2),
//!
//! `Δf(p_i) = 1/(2𝒜(p_i)) Σ_j n̄_jᵀ [∇f(p_j) + ∇f(p_{j₊})]`,
//!
//! with `n̄_j` the outward normal of the edge `[p_j p_{j₊}]` in the face `(i, j, j₊)`, of length
//! `‖p_j − p_{j₊}‖` ((3.6); computed as `e × n`, `e = p_{j₊} − p_j`, `n` the unit face normal, from
//! the two cross products ∇ᴬ is made of, `gradient::fan_face_crosses`), and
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
//! the vertex [`VertexStatus::Degenerate`]. A vertex whose two-ring ball has more than
//! [`crate::operator::MAX_TWO_RING_SUPPORT`] vertices (next to a vertex of very high valence) is
//! [`VertexStatus::SupportTooLarge`], which bounds the work and the matrix near-linearly.
//!
//! Cost: O(Σ_j valence(j)) per vertex (two-ring support, about 19 columns at valence 6; at most
//! `MAX_TWO_RING_SUPPORT` columns). Δᴬ and
//! Δᴸ never build the gradient matrix: each block of rows computes the gradients it needs once and
//! writes its rows straight from them ([`divergence_of`] composes with an assembled one). From the
//! second assembly on a topology, the rows' columns and where each gradient entry adds come from
//! the topology's two-ring pattern (`mesh::two_ring`).
// Fans are cyclic (k and k + 1 index the ring together), and `!(x > t)` is the comparison that
// also rejects NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use std::cell::RefCell;
use std::sync::Arc;

use crate::error::Result;
use crate::geometry::{add, scale, sub};
use crate::mesh::two_ring::{support_too_large, Positions, TwoRing};
use crate::mesh::{Topology, TriMesh};
use crate::operator::gradient::{
    averaged_fan, averaged_row_with, fan_face_crosses, loop_row_and_normals, loop_row_with,
    ring_status_with,
};
use crate::operator::sparse::{
    all_finite, compact_rows, join_blocks, BoundedRows, Ranker, RowBlock,
};
use crate::operator::{assemble_rows, one_ring_status, Operator, RowBuilder, Scheme, VertexStatus};
use crate::SparseMatrix;

/// Δᴬ: (3.3) on the averaged gradient ∇ᴬ.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
pub fn averaged_gradient_laplacian(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    Ok(
        compose_fused(mesh, topology, true, Scheme::AveragedGradient)
            .with_non_manifold(topology, true),
    )
}

/// Δᴸ: (3.3) on the Loop limit gradient ∇ᴸ.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
pub fn loop_gradient_laplacian(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    Ok(
        compose_fused(mesh, topology, false, Scheme::LoopGradient)
            .with_non_manifold(topology, true),
    )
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
    Ok(compose(mesh, topology, grad, scheme).with_non_manifold(topology, true))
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
    if support_too_large(topology, i) {
        return VertexStatus::SupportTooLarge;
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
    // n̄_k of face (i, j_k, j_{k+1}), and its doubled area.
    let face = |k: usize| {
        let (a, b, l) = fan_face_crosses(sub(at(k), p), sub(at(k + 1), p));
        (sub(a, b), l)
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

/// Per-thread state of [`compose_fused`]: the block's gradients and the row being merged.
#[derive(Default)]
struct Fused {
    block: Block,
    merge: Merge,
}

/// The gradients of a block's vertices `lo..hi`, with the edge normals and doubled area of their
/// fans, and the gradients of halo vertices (outside the block, neighbours of its rows), computed on
/// first use.
#[derive(Default)]
struct Block {
    lo: usize,
    hi: usize,
    /// `ring_offsets[lo]`: block vertex `j`'s gradient weights start at
    /// `ring_offsets[j] − base + (j − lo)` for ∇ᴬ (one per neighbour, then the centre) and at
    /// `ring_offsets[j] − base` for ∇ᴸ; its edge normals at `ring_offsets[j] − base`.
    base: usize,
    /// Gradient status and doubled fan area of each block vertex, and why its own row is empty
    /// ([`ring_status_with`]; `None` when it is not known to be).
    status: Vec<VertexStatus>,
    fan: Vec<Option<VertexStatus>>,
    area2: Vec<f64>,
    normals: Vec<[f64; 3]>,
    /// The block's gradient weights, then the halo's.
    weights: Vec<[f64; 3]>,
    /// Halo vertex → index into `halo`/`halo_at`/`halo_status` (`u32::MAX` when not cached;
    /// reset after each block).
    gslot: Vec<u32>,
    halo: Vec<u32>,
    halo_at: Vec<u32>,
    halo_status: Vec<VertexStatus>,
}

/// The row being merged.
#[derive(Default)]
struct Merge {
    /// Per neighbour of the row: where its weights start in `Block::weights`, and its one-ring's
    /// range in the topology's ring array.
    spans: Vec<(u32, u32, u32)>,
    /// Column → slot in `acc_cols`/`acc_vals` (`u32::MAX` when absent; reset after each row).
    cslot: Vec<u32>,
    /// Columns and values, the first `acc_len` of them (the arrays only grow).
    acc_cols: Vec<u32>,
    acc_vals: Vec<f64>,
    acc_len: usize,
    /// Sorts the merged row into place.
    ranker: Ranker,
}

thread_local! {
    static FUSED: RefCell<Fused> = RefCell::new(Fused::default());
}

/// Δᴬ (`averaged`) or Δᴸ without the gradient matrix: each block of rows first computes the
/// gradients of its own vertices, with their fans' edge normals (for ∇ᴬ in the same pass over the
/// faces), then writes its two-ring rows, computing the gradients of halo neighbours outside the
/// block on first use (adjacent blocks compute them again). The arithmetic is the same as composing
/// with the assembled gradient, entry for entry and in the same order, so the result equals
/// `divergence_of(gradient)`, which would write and re-read a `3N × N` matrix larger than the
/// result.
///
/// The first assembly on a topology merges and sorts each row ([`compose_merged`]). Later ones
/// reassemble on the same connectivity (as a flow does at every step), so they take the topology's
/// two-ring pattern ([`Topology::two_ring_on_reuse`], built by the second) and only add each
/// weighted gradient at the position it gives ([`compose_on_pattern`]).
fn compose_fused(mesh: &TriMesh, topology: &Topology, averaged: bool, scheme: Scheme) -> Operator {
    let degenerate = degenerate_faces(mesh);
    match topology.two_ring_on_reuse() {
        Some(pattern) => compose_on_pattern(mesh, topology, averaged, scheme, &degenerate, pattern),
        None => compose_merged(mesh, topology, averaged, scheme, &degenerate),
    }
}

/// [`compose_fused`] row by row: each row merged, then sorted into place. Rows go straight into
/// the final arrays, at offsets from [`two_ball_bound`], which is exact on common meshes; shorter
/// rows are moved up afterwards. A row longer than its bound (possible only on tiny closed meshes
/// such as the octahedron) sends the whole assembly to [`compose_fused_blocks`], which needs no
/// bound.
fn compose_merged(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    scheme: Scheme,
    degenerate: &[bool],
) -> Operator {
    use rayon::prelude::*;
    // Measured best among 4096–32768 rows on the 1M-face benchmark mesh (alternating A/B runs).
    const BLOCK: usize = 8192;
    let n = mesh.vertex_count();
    let mut rows = BoundedRows::with_bounds(n, |i| two_ball_bound(topology, i));
    let (starts, blocks) = rows.blocks(BLOCK);
    let (exact, overflow) = blocks
        .into_par_iter()
        .map(|slots| {
            FUSED.with(|cell| {
                let Fused { block, merge } = &mut *cell.borrow_mut();
                begin_block(
                    mesh, topology, averaged, degenerate, slots.lo, slots.hi, block,
                );
                let (mut exact, mut overflow) = (true, false);
                for i in slots.lo..slots.hi {
                    let s = merged_row(mesh, topology, averaged, degenerate, i, block, merge);
                    let span = starts[i] - slots.base..starts[i + 1] - slots.base;
                    let len = merge.acc_len;
                    let len = if len > span.len() {
                        overflow = true;
                        0
                    } else {
                        let to = span.start..span.start + len;
                        let placed = merge.ranker.place(
                            &merge.acc_cols[..len],
                            &merge.acc_vals[..len],
                            &mut slots.cols[to.clone()],
                            &mut slots.vals[to],
                        );
                        debug_assert!(placed, "merged columns are distinct");
                        len
                    };
                    exact &= len == span.len();
                    (slots.status[i - slots.lo], slots.lens[i - slots.lo]) = (s, len);
                }
                end_block(block);
                (exact, overflow)
            })
        })
        .reduce(|| (true, false), |a, b| (a.0 && b.0, a.1 || b.1));
    if overflow {
        return compose_fused_blocks(mesh, topology, averaged, scheme, degenerate);
    }
    let (matrix, status) = rows.finish(exact, n);
    Operator::new(scheme, matrix, status)
}

/// [`compose_fused`] on the two-ring pattern: the matrix shares the pattern's rows and only its
/// values are computed. Should a row turn out empty (degenerate), the rows are copied and closed up.
fn compose_on_pattern(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    scheme: Scheme,
    degenerate: &[bool],
    pattern: &TwoRing,
) -> Operator {
    use rayon::prelude::*;
    let n = mesh.vertex_count();
    let structure = pattern.structure();
    let starts = &structure.row_offsets;
    let mut vals = vec![0.0f64; structure.col_indices.len()];
    crate::memory::advise_huge_pages(&vals);
    let mut status = vec![VertexStatus::Valid; n];
    let mut pieces = Vec::with_capacity(pattern.blocks().len());
    {
        let (mut v_rest, mut s_rest) = (&mut vals[..], &mut status[..]);
        for (b, part) in pattern.blocks().iter().enumerate() {
            let lo = b * TwoRing::BLOCK;
            let hi = (lo + TwoRing::BLOCK).min(n);
            let (v, vr) = std::mem::take(&mut v_rest).split_at_mut(starts[hi] - starts[lo]);
            let (s, sr) = std::mem::take(&mut s_rest).split_at_mut(hi - lo);
            (v_rest, s_rest) = (vr, sr);
            pieces.push((lo, hi, part, v, s));
        }
    }
    let full = pieces
        .into_par_iter()
        .map(|(lo, hi, part, vals, status)| {
            FUSED.with(|cell| {
                let Fused { block, merge } = &mut *cell.borrow_mut();
                begin_block(mesh, topology, averaged, degenerate, lo, hi, block);
                let rows = PatternRows {
                    lo,
                    hi,
                    starts,
                    offsets: &part.scatter_offsets,
                };
                let full = match &part.scatter {
                    Positions::Narrow(p) => rows.fill(
                        mesh, topology, averaged, degenerate, block, merge, p, vals, status,
                    ),
                    Positions::Wide(p) => rows.fill(
                        mesh, topology, averaged, degenerate, block, merge, p, vals, status,
                    ),
                };
                end_block(block);
                full
            })
        })
        .reduce(|| true, |a, b| a && b);
    let matrix = if full {
        SparseMatrix::from_structure_unchecked(n, Arc::clone(structure), vals)
    } else {
        let mut cols = structure.col_indices.clone();
        let lens: Vec<usize> = (0..n)
            .map(|i| {
                if status[i].is_valid() {
                    starts[i + 1] - starts[i]
                } else {
                    0
                }
            })
            .collect();
        let offsets = compact_rows(&starts[..n], &lens, &mut cols, &mut vals);
        SparseMatrix::from_parts_unchecked(n, n, offsets, cols, vals)
    };
    Operator::new(scheme, matrix, status)
}

/// A block's rows `lo..hi` on the two-ring pattern: row `i`'s values at
/// `starts[i] − starts[lo]..` of the block's, its positions at `offsets[i − lo]..offsets[i − lo + 1]`.
struct PatternRows<'a> {
    lo: usize,
    hi: usize,
    starts: &'a [usize],
    offsets: &'a [usize],
}

impl PatternRows<'_> {
    /// Writes the block's values and statuses; whether every non-empty row is valid.
    #[allow(clippy::too_many_arguments)]
    fn fill<P: Copy>(
        &self,
        mesh: &TriMesh,
        topology: &Topology,
        averaged: bool,
        degenerate: &[bool],
        block: &mut Block,
        merge: &mut Merge,
        positions: &[P],
        vals: &mut [f64],
        status: &mut [VertexStatus],
    ) -> bool
    where
        usize: From<P>,
    {
        let (lo, starts) = (self.lo, self.starts);
        let mut full = true;
        for i in lo..self.hi {
            let r = i - lo;
            let span = starts[i] - starts[lo]..starts[i + 1] - starts[lo];
            let s = scattered_row(
                mesh,
                topology,
                averaged,
                degenerate,
                i,
                block,
                &mut merge.spans,
                &positions[self.offsets[r]..self.offsets[r + 1]],
                &mut vals[span.clone()],
            );
            full &= s.is_valid() || span.is_empty();
            status[r] = s;
        }
        full
    }
}

/// Per face, whether it is degenerate: each face is in three fans, and each fan is checked as a
/// row's and as a gradient's.
fn degenerate_faces(mesh: &TriMesh) -> Vec<bool> {
    use rayon::prelude::*;
    const CHUNK: usize = 4096;
    let (pos, faces) = (mesh.positions(), mesh.faces());
    let mut flags = vec![false; faces.len()];
    flags
        .par_chunks_mut(CHUNK)
        .zip(faces.par_chunks(CHUNK))
        .for_each(|(flags, faces)| {
            for (flag, f) in flags.iter_mut().zip(faces) {
                let [a, b, c] = f.map(|v| pos[v as usize]);
                *flag = crate::geometry::is_degenerate(a, b, c);
            }
        });
    flags
}

/// An upper bound of the length of vertex `i`'s row: its two-ring ball, counted from valences.
/// Interior neighbour `j_k` adds its neighbours other than `i, j_{k±1}`, `valence − 3` of them; the
/// vertex across `[j_k, j_{k+1}]` is one of those of both `j_k` and `j_{k+1}`, unless either has
/// valence 3 (then it is `j_{k−1}` or `j_{k+2}`), so it is counted once less. Further coincidences
/// only shorten the row. 0 where the row is known to be empty (boundary, a boundary neighbour, or a
/// support too large).
fn two_ball_bound(topology: &Topology, i: usize) -> usize {
    let (offsets, _) = topology.ring_arrays();
    let boundary = topology.boundary_flags();
    let ring = topology.one_ring(i);
    let Some(&first) = ring.first() else {
        return 0;
    };
    let valence = |j: u32| {
        let j = j as usize;
        debug_assert!(j + 1 < offsets.len());
        // SAFETY: `j` is a vertex, and the ring offsets have one entry per vertex and one more.
        unsafe { (*offsets.get_unchecked(j + 1) - *offsets.get_unchecked(j)) as usize }
    };
    let mut near_boundary = boundary[i];
    let mut bound = 1 + ring.len();
    // Walking the ring backwards, `next` is the valence of `j_{k+1}`.
    let mut next = valence(first);
    for &j in ring.iter().rev() {
        near_boundary |= boundary[j as usize];
        let a = valence(j);
        // Added before subtracting: a boundary neighbour's valence can be below 3.
        bound = bound + a.saturating_sub(3) - usize::from(a != 3 && next != 3);
        next = a;
    }
    if near_boundary || support_too_large(topology, i) {
        0
    } else {
        bound
    }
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
                let Fused { block, merge } = &mut *cell.borrow_mut();
                begin_block(mesh, topology, averaged, degenerate, lo, hi, block);
                let mut out = RowBlock {
                    lens: Vec::with_capacity(hi - lo),
                    cols: Vec::with_capacity((hi - lo) * 20),
                    vals: Vec::with_capacity((hi - lo) * 20),
                    status: Vec::with_capacity(hi - lo),
                };
                for i in lo..hi {
                    let st = merged_row(mesh, topology, averaged, degenerate, i, block, merge);
                    let (at, len) = (out.cols.len(), merge.acc_len);
                    out.cols.resize(at + len, 0);
                    out.vals.resize(at + len, 0.0);
                    let placed = merge.ranker.place(
                        &merge.acc_cols[..len],
                        &merge.acc_vals[..len],
                        &mut out.cols[at..],
                        &mut out.vals[at..],
                    );
                    debug_assert!(placed, "merged columns are distinct");
                    out.lens.push(len);
                    out.status.push(st);
                }
                end_block(block);
                out
            })
        })
        .collect();
    let (matrix, status) = join_blocks(blocks, n, n);
    Operator::new(scheme, matrix, status)
}

/// Computes the gradients of the block's vertices `lo..hi`, and the edge normals and doubled area
/// of their fans (for ∇ᴬ in the same pass over the faces).
fn begin_block(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    degenerate: &[bool],
    lo: usize,
    hi: usize,
    f: &mut Block,
) {
    let n = mesh.vertex_count();
    if f.gslot.len() < n {
        f.gslot.resize(n, u32::MAX);
    }
    let (offsets, _) = topology.ring_arrays();
    let c = usize::from(averaged);
    let base = offsets[lo] as usize;
    let ring_len = offsets[hi] as usize - base;
    (f.lo, f.hi, f.base) = (lo, hi, base);
    // Every entry of a valid vertex is written before it is read, so the arrays are only grown,
    // never cleared.
    f.weights.resize(ring_len + c * (hi - lo), [0.0; 3]);
    if f.normals.len() < ring_len {
        f.normals.resize(ring_len, [0.0; 3]);
    }
    f.status.clear();
    f.fan.clear();
    f.area2.clear();
    let boundary = topology.boundary_flags();
    for (j, range) in (lo..hi).zip(offsets[lo..=hi].windows(2)) {
        let (r0, r1) = (range[0] as usize - base, range[1] as usize - base);
        let w = &mut f.weights[r0 + c * (j - lo)..r1 + c * (j - lo + 1)];
        let normals = &mut f.normals[r0..r1];
        let (st, fan, area2) = if averaged {
            let (st, area2) =
                averaged_fan::<true>(mesh, topology, j, w, normals, |t| degenerate[t]);
            // `ring_status_with`, from what `averaged_fan` found: it has rejected isolated vertices
            // and degenerate fans (the latter with no area) before anything else.
            let fan = match st {
                VertexStatus::Isolated => Some(st),
                _ if boundary[j] => Some(VertexStatus::Boundary),
                VertexStatus::Degenerate if area2 == 0.0 => Some(st),
                _ => None,
            };
            (st, fan, area2)
        } else {
            match ring_status_with(topology, j, |t| degenerate[t]) {
                Some(st) => (st, Some(st), 0.0),
                // The row at `j` needs its fan's normals even where ∇ᴸ(p_j) is degenerate.
                None => {
                    let (st, area2) = loop_row_and_normals(mesh, topology, j, w, normals);
                    (finite_or_degenerate(st, w), None, area2)
                }
            }
        };
        f.status.push(st);
        f.fan.push(fan);
        f.area2.push(area2);
    }
}

/// As the gradient assembly does: a non-finite gradient is degenerate.
fn finite_or_degenerate(st: VertexStatus, w: &[[f64; 3]]) -> VertexStatus {
    if st.is_valid()
        && w.iter()
            .flatten()
            .fold(false, |bad, x| bad | !x.is_finite())
    {
        return VertexStatus::Degenerate;
    }
    st
}

/// Forgets the block's halo.
fn end_block(f: &mut Block) {
    for &j in &f.halo {
        f.gslot[j as usize] = u32::MAX;
    }
    f.halo.clear();
    f.halo_at.clear();
    f.halo_status.clear();
}

/// Where halo vertex `j`'s gradient weights start in `f.weights`, and its status, computed on first
/// use.
#[inline(never)]
fn halo_gradient(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    degenerate: &[bool],
    j: usize,
    f: &mut Block,
) -> (usize, VertexStatus) {
    let c = usize::from(averaged);
    let slot = f.gslot[j];
    if slot != u32::MAX {
        let h = slot as usize;
        return (f.halo_at[h] as usize, f.halo_status[h]);
    }
    let at = f.weights.len();
    f.weights.resize(at + topology.valence(j) + c, [0.0; 3]);
    let w = &mut f.weights[at..];
    let mut st = if averaged {
        averaged_row_with(mesh, topology, j, w, |t| degenerate[t])
    } else {
        loop_row_with(mesh, topology, j, w, |t| degenerate[t])
    };
    if st.is_valid() && !w.iter().flatten().all(|x| x.is_finite()) {
        st = VertexStatus::Degenerate;
    }
    f.gslot[j] = f.halo.len() as u32;
    f.halo.push(j as u32);
    f.halo_at.push(at as u32);
    f.halo_status.push(st);
    (at, st)
}

/// Row `i`'s neighbours' gradients, found or computed (halo) into `merge.spans`: `None` when the
/// row can be merged, else the status of its (empty) row, as [`divergence_row`] finds it.
#[inline(always)]
fn gather_neighbours(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    degenerate: &[bool],
    i: usize,
    block: &mut Block,
    spans: &mut Vec<(u32, u32, u32)>,
) -> Option<VertexStatus> {
    if let Some(s) = block.fan[i - block.lo] {
        return Some(s);
    }
    if support_too_large(topology, i) {
        return Some(VertexStatus::SupportTooLarge);
    }
    let n = mesh.vertex_count();
    let c = usize::from(averaged);
    let (offsets, _) = topology.ring_arrays();
    let boundary = topology.boundary_flags();
    let ring = topology.one_ring(i);
    let m = ring.len();
    if spans.len() < m {
        spans.resize(m, (0, 0, 0));
    }
    let (lo, hi, base) = (block.lo, block.hi, block.base);
    for (span, &j) in spans[..m].iter_mut().zip(ring) {
        let j = j as usize;
        if boundary[j] {
            return Some(VertexStatus::NearBoundary);
        }
        debug_assert!(j < n && offsets.len() == n + 1);
        // SAFETY: `j` is a vertex, and the ring offsets have one entry per vertex and one more.
        let (r0, r1) = unsafe { (*offsets.get_unchecked(j), *offsets.get_unchecked(j + 1)) };
        let (at, st) = if (lo..hi).contains(&j) {
            (r0 as usize - base + c * (j - lo), block.status[j - lo])
        } else {
            halo_gradient(mesh, topology, averaged, degenerate, j, block)
        };
        if !st.is_valid() {
            return Some(VertexStatus::Degenerate);
        }
        *span = (at as u32, r0, r1);
    }
    None
}

/// [`divergence_row`] on the block's gradients: row `i` (in the block) merged into the first
/// `merge.acc_len` of `merge.acc_cols`/`merge.acc_vals`, distinct columns in no order; empty unless
/// the row is valid (a non-finite row is [`VertexStatus::Degenerate`]).
fn merged_row(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    degenerate: &[bool],
    i: usize,
    block: &mut Block,
    merge: &mut Merge,
) -> VertexStatus {
    merge.acc_len = 0;
    if let Some(s) = gather_neighbours(
        mesh,
        topology,
        averaged,
        degenerate,
        i,
        block,
        &mut merge.spans,
    ) {
        return s;
    }
    let n = mesh.vertex_count();
    if merge.cslot.len() < n {
        merge.cslot.resize(n, u32::MAX);
    }
    let c = usize::from(averaged);
    let (offsets, rings) = topology.ring_arrays();
    let ring = topology.one_ring(i);
    let m = ring.len();
    // Room for every gradient entry; the merged row is `len` long.
    let most: usize = merge.spans[..m]
        .iter()
        .map(|&(_, r0, r1)| (r1 - r0) as usize + c)
        .sum();
    let r0 = offsets[i] as usize - block.base;
    let normals = &block.normals[r0..r0 + ring.len()];
    let s = 1.0 / block.area2[i - block.lo];
    let weights = &block.weights[..];
    let Merge {
        spans,
        cslot,
        acc_cols,
        acc_vals,
        acc_len,
        ..
    } = merge;
    if acc_cols.len() < most {
        acc_cols.resize(most, 0);
        acc_vals.resize(most, 0.0);
    }
    // Every column is a vertex (`cslot` has one slot per vertex), and the row is never longer than
    // its `most` entries, so the unchecked accesses below stay in bounds.
    debug_assert!(cslot.len() >= n && acc_cols.len() >= most && acc_vals.len() >= most);
    let (cslot, acc_cols, acc_vals) = (&mut cslot[..], &mut acc_cols[..], &mut acc_vals[..]);
    let mut len = 0;
    let mut put = |col: u32, w: [f64; 3], g: &[f64; 3]| {
        let v = w[0] * g[0] + w[1] * g[1] + w[2] * g[2];
        debug_assert!((col as usize) < n && len < most);
        // SAFETY: `col < n ≤ cslot.len()` and `len < most ≤ acc_*.len()` (see above).
        unsafe {
            let sl = cslot.get_unchecked_mut(col as usize);
            if *sl == u32::MAX {
                *sl = len as u32;
                *acc_cols.get_unchecked_mut(len) = col;
                *acc_vals.get_unchecked_mut(len) = v;
                len += 1;
            } else {
                *acc_vals.get_unchecked_mut(*sl as usize) += v;
            }
        }
    };
    let mut prev = normals[m - 1];
    for ((&cur, &(at, r0, r1)), &j) in normals.iter().zip(&spans[..m]).zip(ring) {
        let w = scale(add(prev, cur), s);
        prev = cur;
        let (at, r0, r1) = (at as usize, r0 as usize, r1 as usize);
        debug_assert!(r1 <= rings.len() && at + r1 - r0 + c <= weights.len());
        // SAFETY: `r0..r1` is `j`'s range in the ring array, and `j`'s gradient has one weight per
        // neighbour (then the centre's) at `at` (`begin_block`, `halo_gradient`).
        let (nbrs, gw) = unsafe {
            (
                rings.get_unchecked(r0..r1),
                weights.get_unchecked(at..at + r1 - r0 + c),
            )
        };
        for (&col, g) in nbrs.iter().zip(gw) {
            put(col, w, g);
        }
        if averaged {
            put(j, w, &gw[r1 - r0]);
        }
    }
    // One pass resets the slots and checks the values.
    let mut bad = false;
    for (&col, v) in acc_cols[..len].iter().zip(&acc_vals[..len]) {
        // SAFETY: every merged column is a vertex, below `n ≤ cslot.len()`.
        unsafe { *cslot.get_unchecked_mut(col as usize) = u32::MAX };
        bad |= !v.is_finite();
    }
    if bad {
        return VertexStatus::Degenerate;
    }
    *acc_len = len;
    VertexStatus::Valid
}

/// [`divergence_row`] on the block's gradients and row `i`'s two-ring pattern: each gradient entry
/// is added at its position from `positions` in `out`, row `i`'s values, which arrive zeroed. Same
/// sums in the same order as merging (adding to zero changes no value). Not valid (then `out` is
/// left non-zero) when the row is empty or not finite.
#[allow(clippy::too_many_arguments)]
fn scattered_row<P: Copy>(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    degenerate: &[bool],
    i: usize,
    block: &mut Block,
    spans: &mut Vec<(u32, u32, u32)>,
    positions: &[P],
    out: &mut [f64],
) -> VertexStatus
where
    usize: From<P>,
{
    if let Some(s) = gather_neighbours(mesh, topology, averaged, degenerate, i, block, spans) {
        return s;
    }
    let c = averaged as usize;
    let (offsets, _) = topology.ring_arrays();
    let m = topology.valence(i);
    let r0 = offsets[i] as usize - block.base;
    let normals = &block.normals[r0..r0 + m];
    let s = 1.0 / block.area2[i - block.lo];
    let weights = &block.weights[..];
    let mut prev = normals[m - 1];
    let mut at_position = 0;
    for (&cur, &(at, r0, r1)) in normals.iter().zip(&spans[..m]) {
        let w = scale(add(prev, cur), s);
        prev = cur;
        let (at, valence) = (at as usize, (r1 - r0) as usize);
        debug_assert!(at + valence + c <= weights.len());
        debug_assert!(at_position + valence < positions.len());
        // SAFETY: `j`'s gradient has one weight per neighbour (then the centre's) at `at`
        // (`begin_block`, `halo_gradient`), and the pattern one position per neighbour and one for
        // `j` ([`TwoRing`]).
        let (gw, ps) = unsafe {
            (
                weights.get_unchecked(at..at + valence + c),
                positions.get_unchecked(at_position..at_position + valence + 1),
            )
        };
        at_position += valence + 1;
        for (g, &p) in gw.iter().zip(ps) {
            debug_assert!(usize::from(p) < out.len());
            // SAFETY: a position indexes the row it belongs to.
            unsafe {
                *out.get_unchecked_mut(usize::from(p)) += w[0] * g[0] + w[1] * g[1] + w[2] * g[2]
            };
        }
    }
    if all_finite(out) {
        VertexStatus::Valid
    } else {
        VertexStatus::Degenerate
    }
}
