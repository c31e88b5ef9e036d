//! The measures of a mesh that curvature, flows and fairing share: vertex normals and areas, the
//! total area, the enclosed volume and its gradient, and the mean edge length. One definition each.
//!
//! The slice forms (`positions`, `faces`) serve positions that are not (yet) a [`TriMesh`], such as a
//! flow step's candidate positions.

use crate::error::Result;
use crate::geometry::{add, cross, dot, norm, scale, sub, triangle_area};
use crate::mesh::{Topology, TriMesh};

/// Area-weighted unit vertex normals (zero at isolated vertices and where the faces cancel).
pub fn vertex_normals(mesh: &TriMesh) -> Vec<[f64; 3]> {
    let pos = mesh.positions();
    let mut normals = vec![[0.0; 3]; mesh.vertex_count()];
    for &[a, b, c] in mesh.faces() {
        // The cross product's length is twice the area: area weighting for free.
        let n = cross(
            sub(pos[b as usize], pos[a as usize]),
            sub(pos[c as usize], pos[a as usize]),
        );
        for v in [a, b, c] {
            normals[v as usize] = add(normals[v as usize], n);
        }
    }
    for n in normals.iter_mut() {
        let l = norm(*n);
        *n = if l > 0.0 {
            scale(*n, 1.0 / l)
        } else {
            [0.0; 3]
        };
    }
    normals
}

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

/// Signed cone volume `Σ_f ⟨a, b × c⟩ / 6`: the enclosed volume of a closed mesh (divergence
/// theorem), positive for outward orientation.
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

/// Total area. Each face's area is [`triangle_area`]'s, which rescales faces whose edges would
/// under- or overflow when squared, so the total is `s²` times the unscaled one for any scale `s`
/// the doubles hold.
pub fn area(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    faces
        .iter()
        .map(|&[a, b, c]| {
            triangle_area(
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            )
        })
        .sum()
}

/// [`area`] of a mesh.
pub fn surface_area(mesh: &TriMesh) -> f64 {
    area(mesh.positions(), mesh.faces())
}

/// [`volume`] of a mesh.
pub fn enclosed_volume(mesh: &TriMesh) -> f64 {
    volume(mesh.positions(), mesh.faces())
}

/// The mean length of the mesh's edges (each edge once; 0 without edges).
///
/// # Errors
/// [`Topology::check_belongs_to`]'s, for a topology of another mesh.
pub fn mean_edge_length(mesh: &TriMesh, topology: &Topology) -> Result<f64> {
    topology.check_belongs_to(mesh)?;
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
    Ok(if count == 0 { 0.0 } else { sum / count as f64 })
}
