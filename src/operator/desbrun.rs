//! Δ³, Desbrun et al.'s discretization (1999, 2000) — the paper's (2.10):
//!
//! `Δ³f(p_i) = 3/𝒜(p_i) Σ_j ½(cot α_ij + cot β_ij) (f(p_j) − f(p_i))`,
//!
//! with `𝒜(p_i)` the total area of the faces around `p_i` (so `𝒜/3` is the barycentric vertex area)
//! and `α_ij`, `β_ij` the angles opposite edge `[p_i p_j]`.
//!
//! Convention: the crate's (Δ = div ∇; `L·1 = 0`; negative semi-definite up to the diagonal area
//! scaling). Converges at valence-6 vertices meeting Theorem 2.1's condition (three-directional grids).
//! Boundary vertices: [`VertexStatus::Boundary`], zero row. Cost: O(valence) per vertex.

use crate::error::Result;
use crate::geometry::triangle_area;
use crate::mesh::{Topology, TriMesh};
use crate::operator::umbrella::cotangent_sums;
use crate::operator::{assemble_rows, one_ring_status, Operator, Scheme, VertexStatus};

/// Assembles Δ³.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
pub fn desbrun(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    let pos = mesh.positions();
    let (matrix, status) = assemble_rows(n, n, 1, |i, row| {
        if let Some(s) = one_ring_status(mesh, topology, i) {
            return s;
        }
        let ring = topology.one_ring(i);
        let m = ring.len();
        let p = pos[i];
        let area: f64 = (0..m)
            .map(|k| triangle_area(p, pos[ring[k] as usize], pos[ring[(k + 1) % m] as usize]))
            .sum();
        let mut cots = Vec::with_capacity(m);
        cotangent_sums(pos, i, ring, &mut cots);
        let scale = 1.5 / area;
        let mut diagonal = 0.0;
        for (k, &j) in ring.iter().enumerate() {
            let w = cots[k] * scale;
            row.push(j, w);
            diagonal -= w;
        }
        row.push(i as u32, diagonal);
        VertexStatus::Valid
    });
    Ok(Operator::new(Scheme::Desbrun, matrix, status))
}
