//! What a flow step needs beyond the shared measures of [`crate::mesh::measure`]: the normal
//! component of the mean curvature normal, and the Willmore energy.

pub use crate::mesh::measure::{
    area, mean_edge_length, vertex_areas, vertex_normals as unit_normals, volume, volume_gradient,
};

use crate::geometry::dot;
use crate::operator::Operator;

/// The normal mean curvature `H_i = −½⟨(Δx)_i, n_i⟩` at vertices with a valid row (0 elsewhere),
/// from the operator's `Δx` and unit vertex normals. A flow moves along it: the projection (rather
/// than [`crate::curvature::mean_curvature`]'s `±‖Δx‖/2`, the magnitude of the operator's own
/// curvature) keeps `H` smooth where it changes sign.
pub fn normal_mean_curvature(dx: &[[f64; 3]], normals: &[[f64; 3]], op: &Operator) -> Vec<f64> {
    dx.iter()
        .zip(normals)
        .zip(op.status())
        .map(|((d, n), s)| {
            if s.is_valid() {
                -0.5 * dot(*d, *n)
            } else {
                0.0
            }
        })
        .collect()
}

/// Willmore energy `∫H² dA ≈ Σ_i H_i² A_i` over vertices with a valid row (barycentric areas).
pub fn willmore_energy(h: &[f64], areas: &[f64], op: &Operator) -> f64 {
    h.iter()
        .zip(areas)
        .zip(op.status())
        .filter(|(_, s)| s.is_valid())
        .map(|((h, a), _)| h * h * a)
        .sum()
}
