//! Δ², Mayer's discretization (2001) — the paper's (2.8):
//!
//! `Δ²f(p_i) = 1/𝒜(p_i) Σ_j ½(‖p_{j−} − p_j‖ + ‖p_{j+} − p_j‖) (f(p_j) − f(p_i)) / ‖p_j − p_i‖`,
//!
//! with `𝒜(p_i)` the total area of the faces around `p_i`.
//!
//! Convention: the crate's (Δ = div ∇; `L·1 = 0`). It does not converge (the paper's Tables 5.1–5.3:
//! a constant error on regular grids, growing like h⁻¹ on refined irregular ones).
//! Boundary vertices: [`VertexStatus::Boundary`], zero row. Cost: O(valence) per vertex.

use crate::error::Result;
use crate::geometry::{norm, sub, triangle_area};
use crate::mesh::{Topology, TriMesh};
use crate::operator::{assemble_rows, one_ring_status, Operator, Scheme, VertexStatus};

/// Assembles Δ².
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
pub fn mayer(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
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
        let mut diagonal = 0.0;
        for k in 0..m {
            let pj = pos[ring[k] as usize];
            let prev = pos[ring[(k + m - 1) % m] as usize];
            let next = pos[ring[(k + 1) % m] as usize];
            let w = 0.5 * (norm(sub(prev, pj)) + norm(sub(next, pj))) / norm(sub(pj, p)) / area;
            row.push(ring[k], w);
            diagonal -= w;
        }
        row.push(i as u32, diagonal);
        VertexStatus::Valid
    });
    Ok(Operator::new(Scheme::Mayer, matrix, status))
}
