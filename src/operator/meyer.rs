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
//! condition. Boundary vertices: [`VertexStatus::Boundary`], zero row. Cost: O(valence) per vertex (one square root and one division per fan face), no allocation.

use crate::error::Result;
use crate::geometry::mixed_area_at;
use crate::mesh::{Topology, TriMesh};
use crate::operator::sparse::assemble_one_ring;
use crate::operator::umbrella::fan_face;
use crate::operator::{Operator, Scheme, VertexStatus};

/// Assembles Δ⁴.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
pub fn meyer(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let pos = mesh.positions();
    let (matrix, status) = assemble_one_ring(topology, |i, w| meyer_row(pos, topology, i, w));
    Ok(Operator::new(Scheme::Meyer, matrix, status))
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

/// Row `i` of Δ⁴ into `w` (neighbours, then the diagonal), streamed over the fan faces: each face's
/// cotangents go straight into the two weights they belong to, in the order and with the roundings
/// of [`crate::operator::umbrella::cot_sum`], so no per-face buffer is filled.
#[inline]
fn meyer_row(pos: &[[f64; 3]], topology: &Topology, i: usize, w: &mut [f64]) -> VertexStatus {
    let ring = topology.one_ring(i);
    if ring.is_empty() {
        return VertexStatus::Isolated;
    }
    if topology.is_boundary(i) {
        return VertexStatus::Boundary;
    }
    let n = ring.len();
    let p = pos[i];
    let (mut ja, mut a) = (ring[0], pos[ring[0] as usize]);
    let (mut area, mut first_cot_b, mut prev_cot_a) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let jb = ring[if k + 1 == n { 0 } else { k + 1 }];
        let b = pos[jb as usize];
        let Some(face) = fan_face(p, a, b, [i as u32, ja, jb]) else {
            return VertexStatus::Degenerate;
        };
        area += face.mixed;
        if k == 0 {
            first_cot_b = face.cot_b;
        } else {
            w[k] = face.cot_b + prev_cot_a;
        }
        prev_cot_a = face.cot_a;
        (ja, a) = (jb, b);
    }
    w[0] = first_cot_b + prev_cot_a;
    let scale = 0.5 / area;
    let mut diagonal = 0.0;
    for slot in &mut w[..n] {
        *slot *= scale;
        diagonal -= *slot;
    }
    w[n] = diagonal;
    VertexStatus::Valid
}
