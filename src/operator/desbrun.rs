//! Δ³, Desbrun et al.'s discretization (1999, 2000) — the paper's (2.10):
//!
//! `Δ³f(p_i) = 3/𝒜(p_i) Σ_j ½(cot α_ij + cot β_ij) (f(p_j) − f(p_i))`,
//!
//! with `𝒜(p_i)` the total area of the faces around `p_i` (so `𝒜/3` is the barycentric vertex area)
//! and `α_ij`, `β_ij` the angles opposite edge `[p_i p_j]`.
//!
//! Convention: the crate's (Δ = div ∇; `L·1 = 0`; negative semi-definite up to the diagonal area
//! scaling). Converges at valence-6 vertices meeting Theorem 2.1's condition (three-directional grids).
//! Boundary vertices: [`VertexStatus::Boundary`], zero row. Non-manifold vertices: the natural row, the sum over every incident face of its share (as libigl assembles it), status `valid` (see [`crate::operator::umbrella`]). Cost: O(valence) per vertex, no allocation.

use crate::error::Result;
use crate::mesh::{Topology, TriMesh};
use crate::operator::assemble_one_ring;
use crate::operator::umbrella::{cot_weights, natural_row, scale_row};
use crate::operator::{Operator, Scheme, VertexStatus};

/// Assembles Δ³.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn desbrun(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let pos = mesh.positions();
    let (matrix, status) =
        assemble_one_ring(topology, |i, w| match cot_weights(pos, topology, i, w) {
            Ok((_, twice_area)) => {
                // 3/𝒜 · ½(cot α + cot β).
                scale_row(w, 1.5 / (0.5 * twice_area));
                VertexStatus::Valid
            }
            Err(VertexStatus::NonManifold) => natural_row(pos, topology, i, Scheme::Desbrun, w),
            Err(status) => status,
        })?;
    Ok(Operator::new(Scheme::Desbrun, matrix, status))
}
