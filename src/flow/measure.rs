//! The per-vertex quantities a flow step needs and the global ones it reports: vertex areas,
//! volume gradients (area-weighted normals), signed mean curvature from `Δx`, Willmore energy.

use crate::geometry::{add, cross, dot, norm, scale, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::Operator;

/// Barycentric vertex areas: a third of the area of the faces around each vertex.
pub fn vertex_areas(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<f64> {
    let mut areas = vec![0.0; positions.len()];
    for &[a, b, c] in faces {
        let (pa, pb, pc) = (
            positions[a as usize],
            positions[b as usize],
            positions[c as usize],
        );
        let third = norm(cross(sub(pb, pa), sub(pc, pa))) / 6.0;
        for v in [a, b, c] {
            areas[v as usize] += third;
        }
    }
    areas
}

/// `∂V/∂x_i` for the enclosed (signed cone) volume `V = Σ_f ⟨a, b × c⟩ / 6`: one third of the
/// area-weighted normal at each vertex. Its direction is the area-weighted vertex normal.
pub fn volume_gradient(positions: &[[f64; 3]], faces: &[[u32; 3]], out: &mut [[f64; 3]]) {
    out.iter_mut().for_each(|g| *g = [0.0; 3]);
    for &[a, b, c] in faces {
        let (pa, pb, pc) = (
            positions[a as usize],
            positions[b as usize],
            positions[c as usize],
        );
        // ∂/∂a of ⟨a, b × c⟩/6 is (b × c)/6; summed over a face's corners this equals the face's
        // area normal /3 up to terms that cancel between faces of a closed surface. The
        // translation-invariant form (b − a) × (c − a) / 6 is used so open meshes behave too.
        let n = scale(cross(sub(pb, pa), sub(pc, pa)), 1.0 / 6.0);
        for v in [a, b, c] {
            out[v as usize] = add(out[v as usize], n);
        }
    }
}

/// Signed cone volume `Σ_f ⟨a, b × c⟩ / 6` (the enclosed volume of a closed outward mesh).
pub fn volume(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    faces
        .iter()
        .map(|&[a, b, c]| {
            dot(
                positions[a as usize],
                cross(positions[b as usize], positions[c as usize]),
            ) / 6.0
        })
        .sum()
}

/// Total area.
pub fn area(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    faces
        .iter()
        .map(|&[a, b, c]| {
            0.5 * norm(cross(
                sub(positions[b as usize], positions[a as usize]),
                sub(positions[c as usize], positions[a as usize]),
            ))
        })
        .sum()
}

/// Signed mean curvature `H_i = −½⟨(Δx)_i, n_i⟩` at vertices with a valid row (0 elsewhere), from the
/// operator's `Δx` and unit vertex normals. The normal projection (rather than `±‖Δx‖/2`) keeps `H`
/// smooth where it changes sign.
pub fn mean_curvature(dx: &[[f64; 3]], normals: &[[f64; 3]], op: &Operator) -> Vec<f64> {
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

/// Unit vertex normals (area-weighted) of `mesh`.
pub fn unit_normals(mesh: &TriMesh) -> Vec<[f64; 3]> {
    crate::curvature::vertex_normals(mesh)
}

/// The mean length of the mesh's edges (each edge once; 0 without edges): the length scale of
/// [`super::implicit_time_step`].
pub fn mean_edge_length(mesh: &TriMesh, topology: &Topology) -> f64 {
    let pos = mesh.positions();
    let (mut sum, mut count) = (0.0, 0usize);
    for i in 0..topology.vertex_count() {
        for &j in topology.one_ring(i) {
            // Each edge once, from its lower end (boundary edges are in both rings as well).
            if (j as usize) > i {
                sum += norm(sub(pos[j as usize], pos[i]));
                count += 1;
            }
        }
    }
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}
