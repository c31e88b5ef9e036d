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
//! Cost: O(valence) per vertex, `2n + 1` columns (the one-ring, the `p'_j`, and `p_i`).
// Fans are cyclic (k and k + 1 index the ring together), and `!(x > t)` is the comparison that
// also rejects NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use crate::error::Result;
use crate::geometry::{cross, dot, norm, sub};
use crate::mesh::{Topology, TriMesh, NO_VERTEX};
use crate::operator::gradient::ring_status_with;
use crate::operator::{assemble_rows, Operator, Scheme, VertexStatus};

/// Δᴰ.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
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
    let (matrix, status) = assemble_rows(n, n, 1, |i, row| {
        if let Some(s) = ring_status_with(topology, i, |f| degenerate[f]) {
            return s;
        }
        let ring = topology.one_ring(i);
        let opp = topology.opposite(i);
        if opp.contains(&NO_VERTEX) {
            return VertexStatus::NearBoundary;
        }
        let m = ring.len();
        let pi = pos[i];
        // Entries are pushed without the 1/𝒜 factor, known only once the whole fan is seen.
        let first = row.len();
        let mut twice_area = 0.0;
        let mut centre = 0.0;
        for k in 0..m {
            let (j, jn, jo) = (ring[k], ring[(k + 1) % m], opp[k]);
            let (pj, pn, po) = (pos[j as usize], pos[jn as usize], pos[jo as usize]);
            let (u, uo) = (edge_terms(pi, pj, pn), edge_terms(po, pj, pn));
            let longest = dot(sub(pj, po), sub(pj, po))
                .max(dot(sub(pn, po), sub(pn, po)))
                .max(dot(sub(pn, pj), sub(pn, pj)));
            if !(uo.twice_area > 1e-14 * longest) {
                return VertexStatus::Degenerate;
            }
            twice_area += u.twice_area;
            let dn = sub(u.normal, uo.normal);
            let len = norm(dn);
            let edge = norm(sub(pj, pn));
            if !(len > 1e-8 * edge) {
                return VertexStatus::Degenerate;
            }
            let rho = edge / len;
            // ρ (f̄_j − f̄'_j), f̄ = a' f_{j₊} + b' f_j − (a' + b') f_apex in the scaled coefficients.
            row.push(jn, rho * (u.a - uo.a));
            row.push(j, rho * (u.b - uo.b));
            row.push(jo, rho * (uo.a + uo.b));
            centre -= rho * (u.a + u.b);
        }
        row.push(i as u32, centre);
        row.scale_from(first, 2.0 / twice_area);
        VertexStatus::Valid
    });
    Ok(Operator::new(Scheme::Direct, matrix, status))
}

/// (3.6)/(3.8) for the face `(apex, j, j₊)`: `f̄ = a·f_{j₊} + b·f_j − (a + b)·f_apex` and the edge
/// normal `n̄ = a·p_{j₊} + b·p_j − (a + b)·p_apex`, with the paper's `−1/(2A)` folded into `a`, `b`;
/// and the face's doubled area `2A`.
struct EdgeTerms {
    a: f64,
    b: f64,
    normal: [f64; 3],
    twice_area: f64,
}

#[inline]
fn edge_terms(apex: [f64; 3], pj: [f64; 3], pn: [f64; 3]) -> EdgeTerms {
    let twice_area = norm(cross(sub(pj, apex), sub(pn, apex)));
    let s = -1.0 / twice_area;
    let a = s * dot(sub(apex, pj), sub(pj, pn));
    let b = s * dot(sub(apex, pn), sub(pn, pj));
    let normal = [
        a * (pn[0] - apex[0]) + b * (pj[0] - apex[0]),
        a * (pn[1] - apex[1]) + b * (pj[1] - apex[1]),
        a * (pn[2] - apex[2]) + b * (pj[2] - apex[2]),
    ];
    EdgeTerms {
        a,
        b,
        normal,
        twice_area,
    }
}
