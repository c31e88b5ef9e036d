//! Δ¹, the umbrella family of Taubin, Fujiwara and Desbrun et al., and Polthier's cotangent form —
//! the paper's (2.7):
//!
//! `Δ¹f(p_i) = Σ_{j ∈ N₁(i)} w_ij (f(p_j) − f(p_i))`, with `Σ_j w_ij = 1`.
//!
//! Weights: uniform `1/n`; the area of the two faces at edge `ij`; `‖p_i − p_j‖^α` (Fujiwara: α = −1);
//! `cot α_ij + cot β_ij` (Desbrun et al. 1999), each normalised to sum to one; and Polthier's
//! `½(cot α_ij + cot β_ij)`, not normalised.
//!
//! Convention: the crate's (Δ = div ∇, see [`crate::operator`]); `L·1 = 0`. As the paper notes, Δ¹
//! is not an approximation of Δ (its normalised rows make `Δ¹x → 0` as the mesh is refined); only
//! Polthier's, which equals the area-weighted Δ⁴ times the vertex area, scales like Δ.
//!
//! Boundary vertices: [`VertexStatus::Boundary`], zero row. Normalised weights whose sum is not
//! positive (cotangent weights around a very obtuse fan) give [`VertexStatus::Degenerate`].
//! Cost: O(valence) per vertex.

use crate::error::Result;
use crate::geometry::{cot_at, norm, sub, triangle_area};
use crate::mesh::{Topology, TriMesh};
use crate::operator::{assemble_rows, one_ring_status, Operator, RowBuilder, Scheme, VertexStatus};

/// Assembles the Δ¹ operator for one of the umbrella schemes (any other scheme gives uniform weights).
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
pub fn umbrella(mesh: &TriMesh, topology: &Topology, scheme: Scheme) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    let (matrix, status) = assemble_rows(n, n, 1, |i, row| {
        umbrella_row(mesh, topology, scheme, i, row)
    });
    Ok(Operator::new(scheme, matrix, status))
}

/// `cot α_ij + cot β_ij` for each neighbour `j_k` of interior vertex `i`: the angles opposite edge
/// `[p_i p_{j_k}]` in the faces `(i, j_{k−1}, j_k)` and `(i, j_k, j_{k+1})`.
pub fn cotangent_sums(positions: &[[f64; 3]], i: usize, ring: &[u32], out: &mut Vec<f64>) {
    let n = ring.len();
    let p = positions[i];
    out.clear();
    for k in 0..n {
        let pj = positions[ring[k] as usize];
        let prev = positions[ring[(k + n - 1) % n] as usize];
        let next = positions[ring[(k + 1) % n] as usize];
        out.push(cot_at(prev, p, pj) + cot_at(next, p, pj));
    }
}

fn umbrella_row(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
    i: usize,
    row: &mut RowBuilder,
) -> VertexStatus {
    if let Some(status) = one_ring_status(mesh, topology, i) {
        return status;
    }
    let pos = mesh.positions();
    let ring = topology.one_ring(i);
    let n = ring.len();
    let p = pos[i];
    let mut w = Vec::with_capacity(n);
    match scheme {
        Scheme::UmbrellaArea => {
            for k in 0..n {
                let pj = pos[ring[k] as usize];
                let prev = pos[ring[(k + n - 1) % n] as usize];
                let next = pos[ring[(k + 1) % n] as usize];
                w.push(triangle_area(p, prev, pj) + triangle_area(p, pj, next));
            }
        }
        Scheme::UmbrellaEdge { alpha } => {
            w.extend(
                ring.iter()
                    .map(|&j| norm(sub(pos[j as usize], p)).powf(alpha)),
            );
        }
        Scheme::UmbrellaCot | Scheme::Polthier => cotangent_sums(pos, i, ring, &mut w),
        _ => w.resize(n, 1.0),
    }
    let normalise = !matches!(scheme, Scheme::Polthier);
    let scale = if normalise {
        let total: f64 = w.iter().sum();
        if !(total > 0.0) {
            return VertexStatus::Degenerate;
        }
        1.0 / total
    } else {
        0.5
    };
    let mut diagonal = 0.0;
    for (k, &j) in ring.iter().enumerate() {
        let wk = w[k] * scale;
        row.push(j, wk);
        diagonal -= wk;
    }
    row.push(i as u32, diagonal);
    VertexStatus::Valid
}
