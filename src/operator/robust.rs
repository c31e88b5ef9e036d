//! The `robust` scheme: Sharp and Crane, "A Laplacian for Nonmanifold Triangle Meshes" (SGP 2020),
//! the cotangent Laplacian of the intrinsic Delaunay triangulation of the mesh's *tufted cover*.
//!
//! 1. **Mollification** (the paper's §4.5): with `δ = factor × mean edge length` (default factor
//!    [`DEFAULT_MOLLIFY_FACTOR`]), every edge length grows by the least `ε ≥ 0` that makes every face
//!    satisfy the triangle inequality strictly by `δ`; zero-area and needle faces get finite weights.
//! 2. **Tufted cover** (§4.2): every face is doubled into a front and a back copy of opposite
//!    orientation. Around each edge, the faces are sorted by their angle about it and glued in
//!    pairs, the back of each to the front of the next, cyclically. The result is a closed, oriented,
//!    edge-manifold triangulation whatever the input: non-manifold edges and vertices, boundaries,
//!    inconsistent or no orientation, duplicate faces.
//! 3. **Intrinsic Delaunay flips** on the cover ([`crate::operator::intrinsic_delaunay`]), so every
//!    edge weight is non-negative.
//! 4. `C` and the barycentric lumped `M` of the cover, halved (the cover holds every face twice).
//!
//! This reproduces robust_laplacian's `mesh_laplacian(V, F, mollify_factor)` (same sort, same
//! gluing, same flip tolerance), with the crate's sign: `C` is negative semi-definite, theirs is
//! `L = −C`. One difference: a vertex on no face has an empty row and mass 0 here
//! ([`VertexStatus::Isolated`]); robust_laplacian puts 1 on its diagonal and a small mass.
//!
//! The cover is built from the raw faces (no [`crate::Topology`]): one sort of the `3F` half-edges
//! by vertex pair, and an angular sort only at edges with three or more faces.

use rayon::prelude::*;

use crate::error::Result;
use crate::geometry::{cross, dot, norm, scale, sub};
use crate::mesh::TriMesh;
use crate::operator::intrinsic_delaunay::{face_lengths, mollify, IntrinsicTriangulation};
use crate::operator::mass::{MassKind, MassMatrix};
use crate::operator::sparse::SparseMatrix;
use crate::operator::VertexStatus;

/// robust_laplacian's default: `δ = 1e-5 ×` the mean edge length.
pub const DEFAULT_MOLLIFY_FACTOR: f64 = 1e-5;

/// The cover half-edge of face `f`'s half-edge `k` (from corner `k` to `k + 1`) in the front copy
/// (`3·2f + k`, corners `(a, b, c)`) or the back copy (`3·(2f+1) + 2 − k`, corners `(a, c, b)`, where
/// the same edge runs the other way).
#[inline]
fn cover_halfedge(f: usize, k: usize, back: bool) -> usize {
    if back {
        3 * (2 * f + 1) + 2 - k
    } else {
        6 * f + k
    }
}

/// geometry-central's `Vector3::buildTangentBasis`: a right-handed orthonormal pair
/// perpendicular to `d`, so the angular order about an edge does not depend on its direction.
fn tangent_basis(d: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let n = scale(d, 1.0 / norm(d));
    let test = if n[0].abs() > 0.9 {
        [0.0, 1.0, 0.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let x = cross(test, n);
    let x = scale(x, 1.0 / norm(x));
    let y = cross(n, x);
    let y = scale(y, 1.0 / norm(y));
    (x, y)
}

/// The intrinsic tufted cover of `mesh`, with mollified lengths.
pub(crate) fn tufted_cover(mesh: &TriMesh, mollify_factor: f64) -> IntrinsicTriangulation {
    let faces = mesh.faces();
    let pos = mesh.positions();
    let mut face_len = face_lengths(mesh);
    mollify(&mut face_len, faces, mollify_factor);
    let nf = faces.len();
    let mut tail = vec![0u32; 6 * nf];
    let mut length = vec![0.0; 6 * nf];
    for (f, t) in faces.iter().enumerate() {
        for k in 0..3 {
            let l = face_len[3 * f + k];
            let (front, back) = (cover_halfedge(f, k, false), cover_halfedge(f, k, true));
            tail[front] = t[k];
            tail[back] = t[(k + 1) % 3];
            length[front] = l;
            length[back] = l;
        }
    }
    // Group the original half-edges by unordered vertex pair.
    let mut keys: Vec<(u64, u32)> = (0..3 * nf)
        .into_par_iter()
        .map(|h| {
            let t = faces[h / 3];
            let (a, b) = (t[h % 3], t[(h % 3 + 1) % 3]);
            ((u64::from(a.min(b)) << 32) | u64::from(a.max(b)), h as u32)
        })
        .collect();
    keys.par_sort_unstable();
    let mut twin = vec![0u32; 6 * nf];
    let mut group: Vec<(f64, usize)> = Vec::new();
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j].0 == keys[i].0 {
            j += 1;
        }
        let (u, v) = ((keys[i].0 >> 32) as u32, (keys[i].0 & 0xFFFF_FFFF) as u32);
        group.clear();
        group.extend(keys[i..j].iter().map(|&(_, h)| (0.0, h as usize)));
        if group.len() > 2 {
            // Sort by the angle of the opposite corner about the edge u → v, decreasing.
            let (pu, pv) = (pos[u as usize], pos[v as usize]);
            let (bx, by) = tangent_basis(sub(pv, pu));
            for g in group.iter_mut() {
                let t = faces[g.1 / 3];
                let opposite = pos[t[(g.1 % 3 + 2) % 3] as usize];
                let out = sub(opposite, pu);
                let out = scale(out, 1.0 / norm(out));
                g.0 = dot(by, out).atan2(dot(bx, out));
            }
            group.sort_by(|a, b| b.0.total_cmp(&a.0));
        }
        // The cover half-edges of face g running u → v and v → u.
        let along = |h: usize| -> (usize, usize) {
            let (f, k) = (h / 3, h % 3);
            let forward = faces[f][k] == u;
            let (front, back) = (cover_halfedge(f, k, false), cover_halfedge(f, k, true));
            if forward {
                (front, back)
            } else {
                (back, front)
            }
        };
        let m = group.len();
        for g in 0..m {
            let (forward, _) = along(group[g].1);
            let (_, backward) = along(group[(g + 1) % m].1);
            twin[forward] = backward as u32;
            twin[backward] = forward as u32;
        }
        i = j;
    }
    IntrinsicTriangulation {
        tail,
        twin,
        length,
        vertex_count: mesh.vertex_count(),
    }
}

/// The robust Laplacian's `(C, M)` and one status per vertex ([`VertexStatus::Valid`] on every vertex
/// of a face, [`VertexStatus::Isolated`] elsewhere; [`VertexStatus::Degenerate`] only when
/// `mollify_factor` is 0 and a face has no area). `mass_kind` is taken on the flipped cover; the
/// paper's (and robust_laplacian's) is [`MassKind::Barycentric`].
///
/// # Errors
/// None at present for a [`TriMesh`] (whose indices are valid and coordinates finite); the `Result`
/// leaves room for limits on the mesh size.
pub fn robust_laplacian(
    mesh: &TriMesh,
    mass_kind: MassKind,
    mollify_factor: f64,
) -> Result<(SparseMatrix, MassMatrix, Vec<VertexStatus>)> {
    let mut cover = tufted_cover(mesh, mollify_factor);
    cover.flip_to_delaunay();
    let (c, status) = cover.stiffness(0.5);
    Ok((c, cover.mass(mass_kind, 0.5), status))
}
