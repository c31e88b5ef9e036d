//! Δ², Mayer's discretization (2001) — the paper's (2.8):
//!
//! `Δ²f(p_i) = 1/𝒜(p_i) Σ_j ½(‖p_{j−} − p_j‖ + ‖p_{j+} − p_j‖) (f(p_j) − f(p_i)) / ‖p_j − p_i‖`,
//!
//! with `𝒜(p_i)` the total area of the faces around `p_i`.
//!
//! Convention: the crate's (Δ = div ∇; `L·1 = 0`). It does not converge (the paper's Tables 5.1–5.3:
//! a constant error on regular grids, growing like h⁻¹ on refined irregular ones).
//! Boundary vertices: [`VertexStatus::Boundary`], zero row. Non-manifold vertices: the natural row, the sum over every incident face of its share (as libigl assembles it), status `valid` (see [`crate::operator::umbrella`]). Cost: O(valence) per vertex, no allocation.

use crate::error::Result;
use crate::mesh::{Topology, TriMesh};
use crate::operator::assemble_one_ring;
use crate::operator::umbrella::{interior_fan, natural_row, write_row};
use crate::operator::{Operator, Scheme, VertexStatus};

/// Assembles Δ².
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn mayer(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let pos = mesh.positions();
    let (matrix, status) = assemble_one_ring(topology, |i, w| {
        interior_fan(pos, topology, i, |fan| {
            let n = fan.len();
            let area: f64 = 0.5 * fan.iter().map(|f| f.twice_area).sum::<f64>();
            // Face k−1 is (i, j_{k−1}, j_k) and face k is (i, j_k, j_{k+1}): their far edges are
            // [j_{k−1}, j_k] and [j_k, j_{k+1}].
            write_row(w, 0.5 / area, |k| {
                let prev = if k == 0 { n - 1 } else { k - 1 };
                (fan[prev].len2_ab.sqrt() + fan[k].len2_ab.sqrt()) / fan[k].len2_ia.sqrt()
            });
            VertexStatus::Valid
        })
        .unwrap_or_else(|s| match s {
            VertexStatus::NonManifold => natural_row(pos, topology, i, Scheme::Mayer, w),
            s => s,
        })
    })?;
    Ok(Operator::new(Scheme::Mayer, matrix, status))
}
