//! Δ⁴, Meyer et al.'s discretization (2002) — the paper's Section 2, item 4:
//!
//! `Δ⁴f(p_i) = 1/𝒜_M(p_i) Σ_j ½(cot α_ij + cot β_ij) (f(p_j) − f(p_i))`,
//!
//! with `𝒜_M(p_i)` the mixed area: the Voronoi region of `p_i` in each non-obtuse face, and for an
//! obtuse face half its area when the obtuse angle is at `p_i`, a quarter otherwise
//! ([`crate::geometry::mixed_area_at`]).
//!
//! Convention: the crate's (Δ = div ∇; `L·1 = 0`). Equal to libigl's `M⁻¹ L` with
//! `L = cotmatrix`, `M = massmatrix(VORONOI)`. Converges at valence-6 vertices meeting Theorem 2.1's
//! condition. Boundary vertices: [`VertexStatus::Boundary`], zero row. Non-manifold vertices: the natural row, the sum over every incident face of its share (as libigl assembles it), status `valid` (see [`crate::operator::umbrella`]). Cost: O(valence) per vertex (one square root and one division per fan face), no allocation.

use crate::error::Result;
use crate::geometry::mixed_area_at;
use crate::mesh::{Topology, TriMesh};
use crate::operator::umbrella::cotangent_scheme;
use crate::operator::{Operator, Scheme};

/// Assembles Δ⁴.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn meyer(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    // 1/𝒜_M · ½(cot α + cot β).
    cotangent_scheme(mesh, topology, Scheme::Meyer, |mixed_area, _| {
        0.5 / mixed_area
    })
}

/// Meyer et al.'s mixed area `𝒜_M(p_i)` of interior vertex `i` with cyclic one-ring `ring`.
pub fn mixed_area(positions: &[[f64; 3]], i: usize, ring: &[u32]) -> f64 {
    let m = ring.len();
    let p = positions[i];
    (0..m)
        .map(|k| {
            mixed_area_at(
                p,
                positions[ring[k] as usize],
                positions[ring[(k + 1) % m] as usize],
            )
        })
        .sum()
}
