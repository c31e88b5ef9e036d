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
use crate::operator::VertexStatus;
use crate::sparse::SparseMatrix;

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

/// An original half-edge keyed by its unordered vertex pair: `(pair, half-edge)`.
type PairKey = (u64, u32);

/// A group of half-edges on one vertex pair: `(first half-edge, start, end)` in the sorted keys.
type EdgeGroup = (u32, u32, u32);

/// The original half-edges grouped by unordered vertex pair: the keys sorted, and the groups.
fn edge_groups(faces: &[[u32; 3]]) -> (Vec<PairKey>, Vec<EdgeGroup>) {
    // Group the original half-edges by unordered vertex pair; within a group they are in order of
    // appearance.
    let mut keys: Vec<PairKey> = (0..3 * faces.len())
        .into_par_iter()
        .map(|h| {
            let t = faces[h / 3];
            let (a, b) = (t[h % 3], t[(h % 3 + 1) % 3]);
            ((u64::from(a.min(b)) << 32) | u64::from(a.max(b)), h as u32)
        })
        .collect();
    keys.par_sort_unstable();
    // Groups numbered as geometry-central numbers edges: by first appearance.
    let mut groups: Vec<EdgeGroup> = Vec::new();
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j].0 == keys[i].0 {
            j += 1;
        }
        groups.push((keys[i].1, i as u32, j as u32));
        i = j;
    }
    groups.par_sort_unstable();
    (keys, groups)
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
    let (keys, groups) = edge_groups(faces);
    let front = |h: usize| cover_halfedge(h / 3, h % 3, false);
    let back = |h: usize| cover_halfedge(h / 3, h % 3, true);
    let mut twin = vec![0u32; 6 * nf];
    let mut edge = vec![0u32; 6 * nf];
    let mut canonical = vec![0u32; groups.len()];
    let mut order: Vec<(f64, usize)> = Vec::new();
    let mut cycle: Vec<usize> = Vec::new();
    for (id, &(h1, start, end)) in groups.iter().enumerate() {
        let members = &keys[start as usize..end as usize];
        let h1 = h1 as usize;
        let m = members.len();
        // geometry-central's sibling cycle from the first half-edge: the others in reverse order of
        // appearance, each followed by its back copy.
        cycle.clear();
        cycle.push(front(h1));
        cycle.push(back(h1));
        for &(_, h) in members[1..].iter().rev() {
            cycle.push(front(h as usize));
            cycle.push(back(h as usize));
        }
        order.clear();
        order.extend(cycle.iter().step_by(2).map(|&c| (0.0, c / 6 * 3 + c % 3)));
        // Sort by the angle of the opposite corner about the edge, in the first half-edge's
        // direction, decreasing.
        let t1 = faces[h1 / 3];
        let (tail_v, tip_v) = (t1[h1 % 3], t1[(h1 % 3 + 1) % 3]);
        if m > 1 {
            let (pu, pv) = (pos[tail_v as usize], pos[tip_v as usize]);
            let (bx, by) = tangent_basis(sub(pv, pu));
            for g in order.iter_mut() {
                let t = faces[g.1 / 3];
                let opposite = pos[t[(g.1 % 3 + 2) % 3] as usize];
                let out = sub(opposite, pu);
                let out = scale(out, 1.0 / norm(out));
                g.0 = dot(by, out).atan2(dot(bx, out));
            }
            order.sort_by(|a, b| b.0.total_cmp(&a.0));
        }
        // The cover half-edges of original half-edge h running along the first one and against it.
        let sides = |h: usize| -> (usize, usize) {
            if faces[h / 3][h % 3] == tail_v {
                (front(h), back(h))
            } else {
                (back(h), front(h))
            }
        };
        let mut represent = front(h1);
        let mut current = sides(order[0].1).0;
        for g in 0..m {
            let following = sides(order[(g + 1) % m].1);
            let (a, b) = (current, following.1);
            twin[a] = b as u32;
            twin[b] = a as u32;
            if cycle.len() <= 2 {
                edge[a] = id as u32;
                edge[b] = id as u32;
                canonical[id] = represent as u32;
            } else {
                // separateToNewEdge: a new edge represented by `a`; the old one by the first other
                // half-edge of its cycle from its present representative.
                let new_id = canonical.len();
                canonical.push(a as u32);
                edge[a] = new_id as u32;
                edge[b] = new_id as u32;
                let at = cycle.iter().position(|&c| c == represent).unwrap_or(0);
                let n = cycle.len();
                represent = (0..n)
                    .map(|k| cycle[(at + k) % n])
                    .find(|&c| c != a && c != b)
                    .unwrap_or(represent);
                cycle.retain(|&c| c != a && c != b);
            }
            current = following.0;
        }
    }
    IntrinsicTriangulation {
        tail,
        twin,
        length,
        edge,
        canonical,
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
