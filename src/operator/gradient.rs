//! Discrete surface gradients ∇ᴬ (paper (4.1)–(4.2)) and ∇ᴸ (Section 4.2), as `3N × N` operators:
//! rows `3i, 3i+1, 3i+2` hold the x, y, z components of `∇f(p_i)`, so `∇f = G·f`.
//!
//! # ∇ᴬ, the averaged gradient
//! On each triangle `T = (i, j, j₊)` the gradient of the linear interpolant is (4.1)
//! `∇_T f = Σ_{v∈T} f_v ∇φ_v` with `∇φ_v = n_T × e_v / (2A_T)`, `e_v` the edge opposite `v` walked
//! counter-clockwise and `n_T` the unit face normal — the paper's dot-product form, written with a
//! cross product. The vertex gradient is the area average (4.2) `∇ᴬf(p_i) = Σ_T A_T ∇_T f / 𝒜(p_i)`,
//! so each face contributes `½ n_T × e_v` and only the total area is divided by. The centre's weight
//! is minus the sum of the neighbours', since the gradient of a constant is zero.
//!
//! **Boundary:** the area average over an open fan is still well defined, exact for linear `f` on a
//! plane and first-order accurate, so boundary vertices get it with status [`VertexStatus::Valid`].
//! (Theorem 4.1's second-order rate needs the symmetry (4.4), which no boundary fan has; the
//! indirect Δᴬ therefore does not use gradients of boundary vertices, see [`super::indirect`].)
//!
//! # ∇ᴸ, the Loop limit gradient
//! The Loop limit surface's tangents at `p_i` of valence `n` are the cos/sin masks over the one-ring
//! `t̃₁ = (2/n) Σ_k cos(2π(k−1)/n) p_{j_k}`, `t̃₂ = (2/n) Σ_k sin(2π(k−1)/n) p_{j_k}` (the paper's
//! `a₁⁰`, `a⁰_{n−1}`), the partials of `f` likewise, and `∇ᴸf = [t̃₁ t̃₂] G⁻¹ [∂̃₁f ∂̃₂f]ᵀ` with
//! `G = [t̃₁ t̃₂]ᵀ[t̃₁ t̃₂]`. The paper's pair `t̃₁, t̃₂ = cos(2π/n) a₁⁰ + sin(2π/n) a⁰_{n−1}` spans the
//! same plane by a non-singular `S`, so by Lemma 2.1 the gradient is the same. By (4.6) the masks
//! sum to zero: ∇ᴸ depends neither on `p_i` nor on `f(p_i)` (the row has no entry at column `i`).
//!
//! **Boundary:** the masks need a closed ring: boundary vertices get [`VertexStatus::Boundary`] and
//! zero rows. A ring whose tangents are (nearly) parallel, `det G ≤ 10⁻¹² g₁₁g₂₂`, is
//! [`VertexStatus::Degenerate`].
//!
//! # Accuracy
//! Both are exact for linear `f` on planar meshes, `O(h)` in general and `O(h²)` under (4.4)
//! (Theorems 4.1, 4.2). Both are tangent to the mesh (∇ᴬ: to the faces; ∇ᴸ: to the limit tangent
//! plane).
//!
//! # Cost
//! O(valence) per vertex, no allocation per vertex; `3(n+1)` (∇ᴬ) or `3n` (∇ᴸ) entries per vertex.
// Fans are cyclic (k and k + 1 index the ring together), and `!(x > t)` is the comparison that
// also rejects NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use crate::error::Result;
use crate::geometry::{add, cross, dot, norm, scale, sub};
use crate::mesh::{Topology, TriMesh, NO_VERTEX};
use crate::operator::{Operator, Scheme, VertexStatus};
use crate::sparse::{carve, compact_rows, row_blocks};

/// ∇ᴬ, the area-averaged face gradient (4.1)–(4.2), as a `3N × N` operator.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
///
/// # Examples
/// ```
/// use beltrami::{operator::gradient, Topology};
/// let mesh = beltrami::shapes::grid(4, 4);
/// let topology = Topology::new(&mesh)?;
/// let grad = gradient::averaged_gradient(&mesh, &topology)?;
/// let f: Vec<f64> = mesh.positions().iter().map(|p| 2.0 * p[0] - p[1]).collect();
/// let g = grad.apply(&f)?;
/// assert!((g[3 * 12] - 2.0).abs() < 1e-12 && (g[3 * 12 + 1] + 1.0).abs() < 1e-12);
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn averaged_gradient(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    gradient_operator(mesh, topology, Scheme::AveragedGradient, true, |i, w| {
        gradient_row_with(GradientRule::Averaged, mesh, topology, i, w, |f| {
            mesh.is_degenerate(f)
        })
    })
}

/// The `3N × N` operator of `scheme` whose row at vertex `i` is `row(i, w)` (`with_centre`: the
/// row has the centre entry `w[n]`).
fn gradient_operator(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
    with_centre: bool,
    row: impl Fn(usize, &mut [[f64; 3]]) -> VertexStatus + Sync,
) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let (matrix, status) = assemble_gradient(topology, with_centre, row)?;
    Ok(Operator::new(scheme, matrix, status).with_non_manifold(topology, false))
}

/// Which vertex gradient a row is of: ∇ᴬ (the averaged one, with a centre entry) or ∇ᴸ (Loop's).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum GradientRule {
    Averaged,
    Loop,
}

/// The gradient row of `rule` at vertex `i`: `w[k]` (neighbour `k`), and for ∇ᴬ `w[n]` (the
/// centre); face degeneracy from `degenerate(f)` (the fused assemblies evaluate it once per face
/// instead of once per fan holding the face).
pub(crate) fn gradient_row_with(
    rule: GradientRule,
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    w: &mut [[f64; 3]],
    degenerate: impl Fn(usize) -> bool,
) -> VertexStatus {
    match rule {
        GradientRule::Averaged => {
            averaged_fan::<false>(mesh, topology, i, w, &mut [], degenerate).0
        }
        GradientRule::Loop => match ring_status_with(topology, i, degenerate) {
            Some(s) => s,
            None => loop_row_interior(mesh, topology, i, w),
        },
    }
}

/// Of the fan face `(p_i, p_j, p_{j₊})`, given `dj = p_j − p_i` and `dn = p_{j₊} − p_i`: `a = n × dj`
/// and `b = n × dn`, with `n` the unit normal, and the doubled area. ∇ᴬ is made of them
/// (`∇φ_{j₊} = a/(2A)`, `∇φ_j = −b/(2A)` on the face), and so is (3.6)'s outward normal of the
/// edge `[p_j p_{j₊}]`, `n̄ = (dn − dj) × n = a − b`, which Δᴬ and Δᴸ take from here too.
#[inline(always)]
pub(crate) fn fan_face_crosses(dj: [f64; 3], dn: [f64; 3]) -> ([f64; 3], [f64; 3], f64) {
    let nn = cross(dj, dn);
    let l = norm(nn);
    let nt = scale(nn, 1.0 / l);
    (cross(nt, dj), cross(nt, dn), l)
}

/// ∇ᴬ's weights at vertex `i` into `w` (all written when valid) and the fan's doubled area; with
/// `NORMALS`, also each face's edge normal `n̄_k` ([`fan_face_crosses`]) into `normals[k]`. A
/// non-finite gradient (only on overflow) is [`VertexStatus::Degenerate`].
#[inline(always)]
pub(crate) fn averaged_fan<const NORMALS: bool>(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    w: &mut [[f64; 3]],
    normals: &mut [[f64; 3]],
    degenerate: impl Fn(usize) -> bool,
) -> (VertexStatus, f64) {
    let pos = mesh.positions();
    let ring = topology.one_ring(i);
    let m = ring.len();
    if m == 0 {
        return (VertexStatus::Isolated, 0.0);
    }
    if topology
        .fan_faces(i)
        .iter()
        .any(|&f| f != NO_VERTEX && degenerate(f as usize))
    {
        return (VertexStatus::Degenerate, 0.0);
    }
    let closed = topology.face_valence(i) == m;
    let faces = if closed { m } else { m - 1 };
    let p = pos[i];
    let w = &mut w[..=m];
    // One pass over the faces: each face's weights are summed unscaled and divided by the total
    // area at the end.
    let mut area2 = 0.0;
    // Contribution of the previous face to its j₊ (the current j_k); none before the first face of
    // an open fan.
    let mut carry = [0.0; 3];
    // Each face's j₊ is the next face's j_k: its offset from p carries over.
    let mut dj = sub(pos[ring[0] as usize], p);
    for k in 0..faces {
        let next = ring[if k + 1 == m { 0 } else { k + 1 }];
        let dn = sub(pos[next as usize], p);
        let (a, b, l) = fan_face_crosses(dj, dn);
        area2 += l;
        w[k] = sub(carry, b);
        if NORMALS {
            normals[k] = sub(a, b);
        }
        carry = a;
        dj = dn;
    }
    if closed {
        // The last face's j₊ is j_1.
        w[0] = add(w[0], carry);
    } else {
        w[m - 1] = carry;
    }
    let s = 1.0 / area2;
    // The gradient of a constant is zero: the centre's weight balances the others. It is finite
    // exactly when they all are.
    let mut centre = [0.0; 3];
    for wk in &mut w[..m] {
        *wk = scale(*wk, s);
        centre = sub(centre, *wk);
    }
    w[m] = centre;
    if !centre.iter().all(|x| x.is_finite()) {
        return (VertexStatus::Degenerate, area2);
    }
    (VertexStatus::Valid, area2)
}

/// Assembles a `3N × N` gradient whose three rows at vertex `i` share the pattern `one_ring(i)`
/// (plus `i` itself when `centre`). `row(i, w)` fills `w[k]` with the (x, y, z) weight of neighbour
/// `k` and, with `centre`, `w[n]` with the centre's; `w` arrives zeroed. The pattern is known from
/// the topology, so rows are written in place into the final CSR arrays in parallel blocks; invalid
/// or non-finite vertices (the latter reported [`VertexStatus::Degenerate`]) get empty rows.
fn assemble_gradient<F>(
    topology: &Topology,
    centre: bool,
    row: F,
) -> Result<(crate::SparseMatrix, Vec<VertexStatus>)>
where
    F: Fn(usize, &mut [[f64; 3]]) -> VertexStatus + Sync,
{
    use rayon::prelude::*;
    const BLOCK: usize = 2048;
    let n = topology.vertex_count();
    let (ring_offsets, ring) = topology.ring_arrays();
    let layout = GradientLayout {
        ring_offsets,
        ring,
        centre,
    };
    let total = layout.start(n);
    crate::sparse::check_size(3 * n, n, total)?;
    let mut cols = vec![0u32; total];
    crate::memory::advise_huge_pages(&cols);
    let mut vals = vec![0.0f64; total];
    crate::memory::advise_huge_pages(&vals);
    let mut status = vec![VertexStatus::Valid; n];
    let blocks: Vec<_> = row_blocks(n, BLOCK).collect();
    let sizes = || {
        blocks
            .iter()
            .map(|&(lo, hi)| layout.start(hi) - layout.start(lo))
    };
    let pieces = carve(&mut cols, sizes())
        .into_iter()
        .zip(carve(&mut vals, sizes()))
        .zip(carve(&mut status, blocks.iter().map(|&(lo, hi)| hi - lo)));
    let all_valid = blocks
        .into_par_iter()
        .zip(pieces.collect::<Vec<_>>())
        .map(|((lo, hi), ((cb, vb), sb))| layout.fill_block(lo, hi, &row, cb, vb, sb))
        .reduce(|| true, |a, b| a && b);
    let offsets = if all_valid {
        layout.row_offsets(n)
    } else {
        layout.compact_invalid(&status, &mut cols, &mut vals)
    };
    Ok((
        crate::SparseMatrix::from_parts_unchecked(3 * n, n, offsets, cols, vals),
        status,
    ))
}

/// Where [`assemble_gradient`] puts each vertex's rows: the three rows of vertex `i` start at
/// `start(i)` and are `len(i)` long (its one-ring, and itself when `centre`).
struct GradientLayout<'a> {
    ring_offsets: &'a [u32],
    ring: &'a [u32],
    centre: bool,
}

impl GradientLayout<'_> {
    fn start(&self, i: usize) -> usize {
        3 * (self.ring_offsets[i] as usize + usize::from(self.centre) * i)
    }

    fn len(&self, i: usize) -> usize {
        (self.ring_offsets[i + 1] - self.ring_offsets[i]) as usize + usize::from(self.centre)
    }

    /// Writes the rows of vertices `lo..hi` into their block's columns `cb`, values `vb` and
    /// statuses `sb`; returns whether all are valid.
    fn fill_block(
        &self,
        lo: usize,
        hi: usize,
        row: &impl Fn(usize, &mut [[f64; 3]]) -> VertexStatus,
        cb: &mut [u32],
        vb: &mut [f64],
        sb: &mut [VertexStatus],
    ) -> bool {
        let ro = self.ring_offsets;
        let mut w: Vec<[f64; 3]> = Vec::new();
        let mut order: Vec<(u32, u32)> = Vec::new();
        let mut all_valid = true;
        let base = self.start(lo);
        for i in lo..hi {
            let nbrs = &self.ring[ro[i] as usize..ro[i + 1] as usize];
            let l = self.len(i);
            w.clear();
            w.resize(l, [0.0; 3]);
            let mut st = row(i, &mut w);
            if st.is_valid() && !w.iter().flatten().all(|x| x.is_finite()) {
                st = VertexStatus::Degenerate;
            }
            if !st.is_valid() {
                all_valid = false;
            }
            sb[i - lo] = st;
            // The pattern sorted by column, with each entry's slot in `w`.
            order.clear();
            order.extend(nbrs.iter().enumerate().map(|(k, &j)| (j, k as u32)));
            if self.centre {
                order.push((i as u32, nbrs.len() as u32));
            }
            order.sort_unstable();
            let at = self.start(i) - base;
            for r in 0..3 {
                for (t, &(col, k)) in order.iter().enumerate() {
                    cb[at + r * l + t] = col;
                    vb[at + r * l + t] = w[k as usize][r];
                }
            }
        }
        all_valid
    }

    /// The row offsets of the `3n` rows when every vertex is valid.
    fn row_offsets(&self, n: usize) -> Vec<u32> {
        let mut offsets = Vec::with_capacity(3 * n + 1);
        offsets.push(0u32);
        for i in 0..n {
            for r in 1..=3 {
                offsets.push((self.start(i) + r * self.len(i)) as u32);
            }
        }
        offsets
    }

    /// Drops the invalid vertices' entries from `cols` and `vals`; returns the row offsets.
    fn compact_invalid(
        &self,
        status: &[VertexStatus],
        cols: &mut Vec<u32>,
        vals: &mut Vec<f64>,
    ) -> Vec<u32> {
        let n = status.len();
        let starts: Vec<u32> = (0..n)
            .flat_map(|i| (0..3).map(move |r| (self.start(i) + r * self.len(i)) as u32))
            .collect();
        let lens: Vec<u32> = (0..n)
            .flat_map(|i| {
                let l = if status[i].is_valid() { self.len(i) } else { 0 };
                [l as u32; 3]
            })
            .collect();
        compact_rows(&starts, &lens, cols, vals)
    }
}

/// ∇ᴸ, the Loop limit gradient (Section 4.2), as a `3N × N` operator.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn loop_gradient(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    gradient_operator(mesh, topology, Scheme::LoopGradient, false, |i, w| {
        gradient_row_with(GradientRule::Loop, mesh, topology, i, w, |f| {
            mesh.is_degenerate(f)
        })
    })
}

/// ∇ᴸ's weights at a vertex that passed [`ring_status_with`]: `w[k]` for neighbour `k`.
pub(crate) fn loop_row_interior(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    w: &mut [[f64; 3]],
) -> VertexStatus {
    let n = topology.valence(i);
    with_trig(n, |trig| match loop_frame_trig(mesh, topology, i, trig) {
        Ok((t1, t2)) => loop_weights(t1, t2, trig, w),
        Err(s) => s,
    })
}

/// [`loop_row_interior`], and the edge normals `n̄_k` ([`fan_face_crosses`]) and doubled area of the
/// vertex's fan, in one pass over the ring.
pub(crate) fn loop_row_and_normals(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    w: &mut [[f64; 3]],
    normals: &mut [[f64; 3]],
) -> (VertexStatus, f64) {
    let pos = mesh.positions();
    let ring = topology.one_ring(i);
    let n = ring.len();
    let p = pos[i];
    with_trig(n, |trig| {
        let (mut t1, mut t2) = ([0.0; 3], [0.0; 3]);
        let mut area2 = 0.0;
        let first = sub(pos[ring[0] as usize], p);
        let mut dj = first;
        for (k, (normal, &(s, c))) in normals[..n].iter_mut().zip(trig).enumerate() {
            t1 = add(t1, scale(dj, c));
            t2 = add(t2, scale(dj, s));
            let dn = if k + 1 == n {
                first
            } else {
                sub(pos[ring[k + 1] as usize], p)
            };
            let (a, b, l) = fan_face_crosses(dj, dn);
            *normal = sub(a, b);
            area2 += l;
            dj = dn;
        }
        let st = match loop_frame_finish(t1, t2, n) {
            Ok((t1, t2)) => loop_weights(t1, t2, trig, w),
            Err(s) => s,
        };
        (st, area2)
    })
}

/// ∇ᴸ's weights from the limit tangents: `[t̃₁ t̃₂] G⁻¹` precomputed as two vectors `a, b`, so the
/// weight of `f_{j_k}` is `a·V1_k + b·V2_k`.
#[inline(always)]
fn loop_weights(
    t1: [f64; 3],
    t2: [f64; 3],
    trig: &[(f64, f64)],
    w: &mut [[f64; 3]],
) -> VertexStatus {
    let (g11, g12, g22) = (dot(t1, t1), dot(t1, t2), dot(t2, t2));
    let det = g11 * g22 - g12 * g12;
    let a = scale(sub(scale(t1, g22), scale(t2, g12)), 1.0 / det);
    let b = scale(sub(scale(t2, g11), scale(t1, g12)), 1.0 / det);
    let c = 2.0 / trig.len() as f64;
    for (wk, &(s, co)) in w.iter_mut().zip(trig) {
        *wk = add(scale(a, c * co), scale(b, c * s));
    }
    VertexStatus::Valid
}

/// [`crate::operator::one_ring_status`] with face degeneracy from `degenerate(f)`.
#[inline]
pub(crate) fn ring_status_with(
    topology: &Topology,
    i: usize,
    degenerate: impl Fn(usize) -> bool,
) -> Option<VertexStatus> {
    if topology.valence(i) == 0 {
        return Some(VertexStatus::Isolated);
    }
    if topology.is_boundary(i) {
        return Some(if topology.is_non_manifold(i) {
            VertexStatus::NonManifold
        } else {
            VertexStatus::Boundary
        });
    }
    if topology
        .fan_faces(i)
        .iter()
        .any(|&f| degenerate(f as usize))
    {
        return Some(VertexStatus::Degenerate);
    }
    None
}

thread_local! {
    /// Per thread, by valence `n`: `(sin, cos)` of `2πk/n`, `k < n`, shared by every ring of that
    /// valence: evaluated per vertex, they are a large share of ∇ᴸ's time (docs/performance.md).
    static TRIG: std::cell::RefCell<Vec<Vec<(f64, f64)>>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// Calls `f` with the `(sin, cos)` table of valence `n ≥ 1` (not re-entrant).
fn with_trig<R>(n: usize, f: impl FnOnce(&[(f64, f64)]) -> R) -> R {
    TRIG.with(|cell| {
        let mut tables = cell.borrow_mut();
        if tables.len() <= n {
            tables.resize(n + 1, Vec::new());
        }
        if tables[n].is_empty() {
            let step = std::f64::consts::TAU / n as f64;
            tables[n] = (0..n).map(|k| (step * k as f64).sin_cos()).collect();
        }
        f(&tables[n])
    })
}

/// The Loop limit tangents `(t̃₁, t̃₂)` at interior vertex `i`, from the cos and sin masks
/// `(2/n) Σ_k cos(2π(k−1)/n) p_{j_k}` and `(2/n) Σ_k sin(2π(k−1)/n) p_{j_k}` over the one-ring in
/// [`Topology::one_ring`] order (the paper's `a₁⁰`, `a⁰_{n−1}`). Their cross product points along the
/// mesh orientation's normal.
///
/// `None` at boundary, isolated or out-of-range vertices, a degenerate fan, or (nearly) parallel
/// tangents.
pub fn loop_tangents(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
) -> Option<([f64; 3], [f64; 3])> {
    if i >= mesh.vertex_count() || !topology.belongs_to(mesh) {
        return None;
    }
    loop_frame(mesh, topology, i).ok()
}

fn loop_frame(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
) -> std::result::Result<([f64; 3], [f64; 3]), VertexStatus> {
    if let Some(s) = crate::operator::one_ring_status(mesh, topology, i) {
        return Err(s);
    }
    with_trig(topology.valence(i), |trig| {
        loop_frame_trig(mesh, topology, i, trig)
    })
}

/// The tangents at a vertex that passed the one-ring checks, with `trig` its valence's table.
fn loop_frame_trig(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    trig: &[(f64, f64)],
) -> std::result::Result<([f64; 3], [f64; 3]), VertexStatus> {
    let pos = mesh.positions();
    let p = pos[i];
    let ring = topology.one_ring(i);
    let n = ring.len();
    let (mut t1, mut t2) = ([0.0; 3], [0.0; 3]);
    // Differences p_j − p_i: the masks sum to zero (4.6), and differences keep far-from-origin
    // meshes accurate.
    for (&j, &(s, c)) in ring.iter().zip(trig) {
        let d = sub(pos[j as usize], p);
        t1 = add(t1, scale(d, c));
        t2 = add(t2, scale(d, s));
    }
    loop_frame_finish(t1, t2, n)
}

/// The tangents from the mask sums `Σ_k cos·(p_{j_k} − p)`, `Σ_k sin·(p_{j_k} − p)` at a vertex of
/// valence `n`: scaled by `2/n`, and rejected when (nearly) parallel.
#[inline(always)]
fn loop_frame_finish(
    t1: [f64; 3],
    t2: [f64; 3],
    n: usize,
) -> std::result::Result<([f64; 3], [f64; 3]), VertexStatus> {
    let c = 2.0 / n as f64;
    let (t1, t2) = (scale(t1, c), scale(t2, c));
    let (g11, g12, g22) = (dot(t1, t1), dot(t1, t2), dot(t2, t2));
    let det = g11 * g22 - g12 * g12;
    // `geometry::is_degenerate` on the triangle `(p, p + t1, p + t2)`, from the Gram entries: its
    // doubled area is `√det` (Lagrange's identity) and its third edge `t1 − t2`.
    let longest = g11.max(g22).max(g11 + g22 - 2.0 * g12);
    if !(det > 1e-12 * g11 * g22) || !(det.sqrt() > 1e-14 * longest) {
        return Err(VertexStatus::Degenerate);
    }
    Ok((t1, t2))
}
