//! Δᴰ, the direct discretization of the Gauss formula (3.4) — paper (3.5)–(3.9):
//!
//! `Δᴰf(p_i) = 1/𝒜(p_i) Σ_j (f̄_j − f̄'_j) / ‖n̄_j − n̄'_j‖ · ‖p_j − p_{j₊}‖`,
//!
//! where, with `a = ⟨p_i − p_j, p_j − p_{j₊}⟩`, `b = ⟨p_i − p_{j₊}, p_{j₊} − p_j⟩` and `A_j` the area
//! of `(i, j, j₊)`, `n̄_j = −[a(p_{j₊} − p_i) + b(p_j − p_i)]/(2A_j)` (3.6) is the edge normal of
//! `[p_j p_{j₊}]` in that face (outward from `p_i`, length `‖p_j − p_{j₊}‖`) and
//! `f̄_j = −[a(f_{j₊} − f_i) + b(f_j − f_i)]/(2A_j)` (3.8) is `⟨∇_{T_j} f, n̄_j⟩`; the primed
//! quantities (3.7), (3.9) are the same in the face `(p'_j, p_j, p_{j₊})` across the edge, `p'_j` from
//! [`Topology::opposite`]. The quotient is the normal derivative of `f` across the edge, so the sum
//! is the flux of ∇f out of the fan; `𝒜(p_i)` is the total fan area.
//!
//! Convention: the crate's (Δ = div ∇, `L·1 = 0` to rounding by construction, `Δx = −(κ₁+κ₂) n`).
//! Exact (zero) for linear `f` on planar meshes. Converges under Theorem 3.2's condition
//! `q_j + q_{j₊} = q_i + q'_j` (three-directional grids, linearly subdivided domains).
//!
//! **Boundary:** boundary vertices are [`VertexStatus::Boundary`]; a vertex with a boundary edge in
//! its link (some `p'_j` missing) is [`VertexStatus::NearBoundary`]; a degenerate fan or face across,
//! or `n̄'_j ≈ n̄_j`, gives [`VertexStatus::Degenerate`]. Those rows are zero.
//!
//! Cost: O(valence) per vertex; `2n + 1` columns (the one-ring, the `p'_j`, and `p_i`), fewer where
//! consecutive `p'_j` coincide (at a valence-4 neighbour), which share one entry.
// Fans are cyclic (k and k + 1 index the ring together), and `!(x > t)` is the comparison that
// also rejects NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use crate::error::Result;
use crate::mesh::{Topology, TriMesh, NO_VERTEX};
use crate::operator::gradient::ring_status_with;
use crate::operator::{Operator, Scheme, VertexStatus};
use crate::sparse::assemble_bounded;

/// Δᴰ.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn direct(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    use rayon::prelude::*;
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    let pos = mesh.positions();
    // Each face is in three fans: judge it once.
    let degenerate: Vec<bool> = (0..mesh.face_count())
        .into_par_iter()
        .map(|t| mesh.is_degenerate(t))
        .collect();
    let bound = |i: usize| row_bound(topology, i);
    let (matrix, status) = assemble_bounded(n, n, bound, |i, cols, vals| {
        if let Some(s) = ring_status_with(topology, i, |f| degenerate[f]) {
            return s;
        }
        let opp = topology.opposite(i);
        if opp.contains(&NO_VERTEX) {
            return VertexStatus::NearBoundary;
        }
        direct_row(pos, topology.one_ring(i), opp, i, cols, vals)
    })?;
    Ok(Operator::new(Scheme::Direct, matrix, status).with_non_manifold(topology, true))
}

/// Row `i`'s room: the one-ring in slots 0..m, then one slot per run of equal vertices across
/// (cyclically: the two edges at a valence-4 neighbour share theirs), the centre last. Rows that
/// cannot be valid get none.
fn row_bound(topology: &Topology, i: usize) -> usize {
    let m = topology.valence(i);
    if m == 0 || topology.is_boundary(i) {
        return 0;
    }
    let opp = topology.opposite(i);
    if opp.contains(&NO_VERTEX) {
        return 0;
    }
    let (changes, wrap) = across_runs(opp);
    1 + m + changes + 1 - usize::from(wrap)
}

/// Row `i` of Δᴰ, with one-ring `ring` and the vertices `opp` across its edges (none missing), into
/// the room [`row_bound`] gave: `Valid`, or `Degenerate` when a face across is.
#[inline(always)]
fn direct_row(
    pos: &[[f64; 3]],
    ring: &[u32],
    opp: &[u32],
    i: usize,
    cols: &mut [u32],
    vals: &mut [f64],
) -> VertexStatus {
    let m = ring.len();
    let pi = pos[i];
    vals.fill(0.0);
    // The weights gather without the 1/𝒜 factor, known only once the whole fan is seen.
    let (around, rest) = vals.split_at_mut(m);
    let (across, centre) = rest.split_at_mut(rest.len() - 1);
    let (ring_cols, rest) = cols.split_at_mut(m);
    let (across_cols, centre_col) = rest.split_at_mut(rest.len() - 1);
    ring_cols.copy_from_slice(ring);
    centre_col[0] = i as u32;
    let (changes, wrap) = across_runs(opp);
    let mut run = 0;
    let mut twice_area = 0.0;
    // Edges two at a time, one per SIMD lane (an odd last edge pairs with itself).
    let at = |v: u32| pos[v as usize];
    let next = |k: usize| if k + 1 == m { 0 } else { k + 1 };
    let mut k = 0;
    while k < m {
        let second = if k + 1 < m { k + 1 } else { k };
        let Some(flux) = edge_flux_pair(
            pi,
            [at(ring[k]), at(ring[second])],
            [at(ring[next(k)]), at(ring[next(second)])],
            [at(opp[k]), at(opp[second])],
        ) else {
            return VertexStatus::Degenerate;
        };
        for (lane, k) in [k, second].into_iter().enumerate().take(1 + second - k) {
            around[next(k)] += flux.to_next[lane];
            around[k] += flux.to_this[lane];
            if k > 0 && opp[k] != opp[k - 1] {
                run += 1;
            }
            let slot = if wrap && run == changes { 0 } else { run };
            across[slot] += flux.to_across[lane];
            across_cols[slot] = opp[k];
            centre[0] += flux.to_centre[lane];
            twice_area += flux.twice_area[lane];
        }
        k += 2;
    }
    let scale = 2.0 / twice_area;
    for v in vals.iter_mut() {
        *v *= scale;
    }
    VertexStatus::Valid
}

/// The runs of equal vertices in the cyclic sequence `opp`: run `r` of `k` counts the changes of
/// vertex up to `k`, except that the last run is run 0 again when it holds the first run's vertex
/// (`wrap`). Returns `(changes, wrap)`; there are `changes + 1 − wrap` runs.
fn across_runs(opp: &[u32]) -> (usize, bool) {
    let changes = opp.windows(2).filter(|w| w[0] != w[1]).count();
    (changes, changes > 0 && opp[0] == opp[opp.len() - 1])
}

/// Each edge's terms of the row, unscaled by 1/𝒜: the weights of `f_{j₊}`, `f_j`, `f_{p'}` and
/// `f_i` in `ρ (f̄_j − f̄'_j)`, and the doubled area of the face `(i, j, j₊)`; lane `l` for edge `l`.
struct EdgeFlux {
    to_next: [f64; 2],
    to_this: [f64; 2],
    to_across: [f64; 2],
    to_centre: [f64; 2],
    twice_area: [f64; 2],
}

/// [`EdgeFlux`] of two edges `[j, j₊]` of the fan of `p_i`, with `p'` across each, in the two lanes of
/// `f64x2` (four square roots and three divisions per edge bound this operator). `None` if either
/// face across is degenerate or its edge normal nearly equals the fan's (`n̄'_j ≈ n̄_j`).
// Inlined by hand: outlined, its ten-lane result goes through memory (docs/performance.md).
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[inline(always)]
fn edge_flux_pair(
    pi: [f64; 3],
    pj: [[f64; 3]; 2],
    pn: [[f64; 3]; 2],
    po: [[f64; 3]; 2],
) -> Option<EdgeFlux> {
    use wide::{f64x2, CmpGt};
    type V = [f64x2; 3];
    let lanes = |q: [[f64; 3]; 2]| [0, 1, 2].map(|c| f64x2::new([q[0][c], q[1][c]]));
    let sub = |u: V, v: V| [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
    let dot = |u: V, v: V| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let norm = |u: V| dot(u, u).sqrt();
    let (pi, pj, pn, po) = (pi.map(f64x2::splat), lanes(pj), lanes(pn), lanes(po));
    // (3.6)/(3.8) for the face (apex, j, j₊): f̄ = a·f_{j₊} + b·f_j − (a + b)·f_apex and the edge
    // normal n̄ = a·(p_{j₊} − p_apex) + b·(p_j − p_apex), with the paper's −1/(2A) folded into a, b.
    let edge_terms = |apex: V| {
        let (u, v) = (sub(pj, apex), sub(pn, apex));
        let cross = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let twice_area = norm(cross);
        let s = -f64x2::ONE / twice_area;
        let a = s * dot(sub(apex, pj), sub(pj, pn));
        let b = s * dot(sub(apex, pn), sub(pn, pj));
        let normal = [0, 1, 2].map(|c| a * v[c] + b * u[c]);
        (a, b, normal, twice_area)
    };
    let (ua, ub, un, twice_area) = edge_terms(pi);
    let (oa, ob, on, twice_area_across) = edge_terms(po);
    let (jo, no, nj) = (sub(pj, po), sub(pn, po), sub(pn, pj));
    let shared = dot(nj, nj);
    let longest_across = dot(jo, jo).max(dot(no, no)).max(shared);
    let len = norm(sub(un, on));
    let edge = shared.sqrt();
    // NaN compares false: degenerate too.
    let sound = twice_area_across.cmp_gt(f64x2::splat(1e-14) * longest_across)
        & len.cmp_gt(f64x2::splat(1e-8) * edge);
    if sound.move_mask() != 0b11 {
        return None;
    }
    let rho = edge / len;
    Some(EdgeFlux {
        to_next: (rho * (ua - oa)).to_array(),
        to_this: (rho * (ub - ob)).to_array(),
        to_across: (rho * (oa + ob)).to_array(),
        to_centre: (-(rho * (ua + ub))).to_array(),
        twice_area: twice_area.to_array(),
    })
}
