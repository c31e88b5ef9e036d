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
use crate::operator::umbrella::cotangent_scheme;
use crate::operator::{Operator, Scheme};

/// Assembles Δ³.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn desbrun(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    // 3/𝒜 · ½(cot α + cot β), 𝒜 the area of the faces around p_i.
    cotangent_scheme(mesh, topology, Scheme::Desbrun, |_, twice_area| {
        1.5 / (0.5 * twice_area)
    })
}
