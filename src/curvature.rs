//! Curvature from an assembled operator.
//!
//! # Conventions (the crate's one place for them)
//! - `Δx = −(κ₁ + κ₂) n`, `n` the outward unit normal (faces counter-clockwise seen from outside).
//! - The **mean curvature normal** is `½Δx` (the paper's **H** of (2.6)).
//! - `curvature_sum` is `κ₁ + κ₂`, the quantity of the paper's tables (`‖Δx‖`, signed).
//! - **`H = (κ₁ + κ₂)/2`**, the mean curvature; positive on a sphere with outward normals.
//! - Signs come from the area-weighted vertex normal: `H = sign(−⟨Δx, n⟩)·‖Δx‖/2`, so the magnitude is
//!   exactly the operator's and the normal's own error does not enter it.
//! - Gaussian curvature is the angle defect `2π − Σθ` over Meyer's mixed area.
//!
//! Vertices whose operator row is invalid get 0 in every output; read [`Operator::status`].

use crate::error::Result;
use crate::geometry::{angle_at, dot, norm, scale};
use crate::mesh::{Topology, TriMesh};
use crate::operator::meyer::mixed_area;
use crate::operator::{one_ring_status, Operator};

/// The shared measures, also reachable here where curvature users look for them.
pub use crate::mesh::measure::{enclosed_volume, surface_area, vertex_normals};

/// The mean curvature normal `½Δx` at every vertex.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when the operator belongs to another mesh.
pub fn mean_curvature_normal(mesh: &TriMesh, op: &Operator) -> Result<Vec<[f64; 3]>> {
    let mut out = vec![[0.0; 3]; mesh.vertex_count()];
    mean_curvature_normal_into(mesh, op, &mut out)?;
    Ok(out)
}

/// [`mean_curvature_normal`] into a caller buffer.
///
/// # Errors
/// [`crate::Error::LengthMismatch`].
pub fn mean_curvature_normal_into(
    mesh: &TriMesh,
    op: &Operator,
    out: &mut [[f64; 3]],
) -> Result<()> {
    op.apply_vec3_into(mesh.positions(), out)?;
    for v in out.iter_mut() {
        *v = scale(*v, 0.5);
    }
    Ok(())
}

/// Signed `κ₁ + κ₂` (the paper's tables' quantity) from `Δx`.
///
/// # Errors
/// [`crate::Error::LengthMismatch`].
pub fn curvature_sum(mesh: &TriMesh, op: &Operator) -> Result<Vec<f64>> {
    let dx = op.apply_vec3(mesh.positions())?;
    signed_lengths(mesh, op, &dx)
}

/// Signed mean curvature `H = (κ₁ + κ₂)/2`.
///
/// # Errors
/// [`crate::Error::LengthMismatch`].
pub fn mean_curvature(mesh: &TriMesh, topology: &Topology, op: &Operator) -> Result<Vec<f64>> {
    crate::operator::check_topology(mesh, topology)?;
    signed_mean_curvature(mesh, op, &mean_curvature_normal(mesh, op)?)
}

/// Signed `H` from an already computed mean curvature normal `½Δx` (saves a second product when
/// both are wanted).
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `mean_curvature_normal` has the wrong length.
pub fn signed_mean_curvature(
    mesh: &TriMesh,
    op: &Operator,
    mean_curvature_normal: &[[f64; 3]],
) -> Result<Vec<f64>> {
    signed_lengths(mesh, op, mean_curvature_normal)
}

/// `±‖v_i‖`, negative where `v_i` points along the outward vertex normal (`Δx` points inward on convex
/// parts); zero at invalid rows.
fn signed_lengths(mesh: &TriMesh, op: &Operator, v: &[[f64; 3]]) -> Result<Vec<f64>> {
    if v.len() != mesh.vertex_count() || op.status().len() != mesh.vertex_count() {
        return Err(crate::Error::LengthMismatch {
            what: "per-vertex vectors",
            expected: mesh.vertex_count(),
            found: v.len().min(op.status().len()),
        });
    }
    let normals = vertex_normals(mesh);
    Ok(v.iter()
        .zip(&normals)
        .zip(op.status())
        .map(|((d, n), s)| {
            if !s.is_valid() {
                0.0
            } else if dot(*d, *n) > 0.0 {
                -norm(*d)
            } else {
                norm(*d)
            }
        })
        .collect())
}

/// Gaussian curvature by the angle defect `(2π − Σθ) / 𝒜_M` at interior vertices; 0 (and flagged by
/// the second vector) at boundary, isolated and degenerate vertices.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s, for a topology of another mesh.
pub fn gaussian_curvature(mesh: &TriMesh, topology: &Topology) -> Result<(Vec<f64>, Vec<bool>)> {
    topology.check_belongs_to(mesh)?;
    let pos = mesh.positions();
    let n = mesh.vertex_count();
    let mut k = vec![0.0; n];
    let mut valid = vec![false; n];
    for i in 0..n {
        if one_ring_status(mesh, topology, i).is_some() {
            continue;
        }
        let ring = topology.one_ring(i);
        let m = ring.len();
        let angles: f64 = (0..m)
            .map(|t| {
                angle_at(
                    pos[i],
                    pos[ring[t] as usize],
                    pos[ring[(t + 1) % m] as usize],
                )
            })
            .sum();
        let area = mixed_area(pos, i, ring);
        if area > 0.0 {
            k[i] = (2.0 * std::f64::consts::PI - angles) / area;
            valid[i] = k[i].is_finite();
            if !valid[i] {
                k[i] = 0.0;
            }
        }
    }
    Ok((k, valid))
}
