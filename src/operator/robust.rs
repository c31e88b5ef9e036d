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

use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

use rayon::prelude::*;

use crate::error::Result;
use crate::geometry::{cross, dot, norm, scale, sub};
use crate::mesh::TriMesh;
use crate::operator::intrinsic_delaunay::{
    edge_groups, face_lengths, mollify, IntrinsicTriangulation, PairKey,
};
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

/// The intrinsic tufted cover of `mesh`, with mollified lengths.
pub(crate) fn tufted_cover(mesh: &TriMesh, mollify_factor: f64) -> IntrinsicTriangulation {
    let faces = mesh.faces();
    let (keys, groups) = edge_groups(faces);
    let mut face_len = face_lengths(mesh);
    mollify(&mut face_len, &groups, mollify_factor);
    let (tail, length) = doubled_faces(faces, &face_len);
    let nf = faces.len();
    // An edge of m faces splits off m − 1 new edges as it is glued, numbered after every original
    // edge in the order of the edges: known in advance, so the edges are glued in parallel.
    let mut first_new = Vec::with_capacity(groups.len());
    let mut next_id = groups.len() as u32;
    for &(_, start, end) in &groups {
        first_new.push(next_id);
        next_id += (end - start).saturating_sub(1);
    }
    let atomic = |len: usize| (0..len).map(|_| AtomicU32::new(0)).collect::<Vec<_>>();
    let gluing = Gluing {
        faces,
        pos: mesh.positions(),
        twin: atomic(6 * nf),
        edge: atomic(6 * nf),
        canonical: atomic(next_id as usize),
    };
    groups
        .par_iter()
        .enumerate()
        .with_min_len(1024)
        .for_each_init(Scratch::default, |scratch, (id, &(h1, start, end))| {
            let members = &keys[start as usize..end as usize];
            gluing.glue_edge(scratch, (id, first_new[id]), h1 as usize, members);
        });
    let plain = |v: Vec<AtomicU32>| v.into_iter().map(AtomicU32::into_inner).collect();
    IntrinsicTriangulation {
        tail,
        twin: plain(gluing.twin),
        length,
        edge: plain(gluing.edge),
        canonical: plain(gluing.canonical),
        vertex_count: mesh.vertex_count(),
    }
}

/// The front and back copy of every face: each cover half-edge's tail and length.
fn doubled_faces(faces: &[[u32; 3]], face_len: &[f64]) -> (Vec<u32>, Vec<f64>) {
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
    (tail, length)
}

/// The front cover half-edge of original half-edge `h`.
#[inline]
fn front(h: usize) -> usize {
    cover_halfedge(h / 3, h % 3, false)
}

/// The back cover half-edge of original half-edge `h`.
#[inline]
fn back(h: usize) -> usize {
    cover_halfedge(h / 3, h % 3, true)
}

/// The cover's twins and edges, built one original edge at a time, edges in parallel: each writes
/// the entries of its own cover half-edges and edge ids only.
struct Gluing<'a> {
    faces: &'a [[u32; 3]],
    pos: &'a [[f64; 3]],
    twin: Vec<AtomicU32>,
    edge: Vec<AtomicU32>,
    canonical: Vec<AtomicU32>,
}

/// A thread's scratch for gluing one edge.
#[derive(Default)]
struct Scratch {
    /// The original half-edges about the edge being glued, with their angle.
    order: Vec<(f64, usize)>,
    /// geometry-central's sibling cycle of the edge being glued.
    cycle: Vec<usize>,
}

impl Gluing<'_> {
    /// Glues the cover half-edges of edge `id`, whose original half-edges are `members` (the first
    /// to appear being `h1`): the back of each face to the front of the next about the edge. The
    /// edges split off get the ids from `first_new` on.
    fn glue_edge(
        &self,
        scratch: &mut Scratch,
        (id, first_new): (usize, u32),
        h1: usize,
        members: &[PairKey],
    ) {
        let faces = self.faces;
        let m = members.len();
        scratch.start_cycle(h1, members);
        let t1 = faces[h1 / 3];
        let (tail_v, tip_v) = (t1[h1 % 3], t1[(h1 % 3 + 1) % 3]);
        if m > 1 {
            self.sort_about_edge(&mut scratch.order, tail_v, tip_v);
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
        let mut current = sides(scratch.order[0].1).0;
        let mut new_id = first_new;
        for g in 0..m {
            let following = sides(scratch.order[(g + 1) % m].1);
            let (a, b) = (current, following.1);
            self.twin[a].store(b as u32, Relaxed);
            self.twin[b].store(a as u32, Relaxed);
            if scratch.cycle.len() <= 2 {
                self.name_edge(id as u32, [a, b], represent);
            } else {
                // geometry-central's `separateToNewEdge`: the glued pair becomes a new edge
                // represented by `a`; the old one by the first other half-edge of its cycle from
                // its present representative.
                self.name_edge(new_id, [a, b], a);
                new_id += 1;
                represent = scratch.separate(a, b, represent);
            }
            current = following.0;
        }
        debug_assert_eq!(new_id, first_new + (m as u32).saturating_sub(1));
    }

    /// Half-edges `pair` form edge `id`, represented by `represent`.
    fn name_edge(&self, id: u32, pair: [usize; 2], represent: usize) {
        for h in pair {
            self.edge[h].store(id, Relaxed);
        }
        self.canonical[id as usize].store(represent as u32, Relaxed);
    }

    /// Sorts `order` by the angle of each half-edge's opposite corner about the edge
    /// `tail_v → tip_v`, decreasing.
    fn sort_about_edge(&self, order: &mut [(f64, usize)], tail_v: u32, tip_v: u32) {
        let (faces, pos) = (self.faces, self.pos);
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
}

impl Scratch {
    /// geometry-central's sibling cycle from the first half-edge `h1`: the others in reverse order
    /// of appearance, each followed by its back copy; and the original half-edges in that order.
    fn start_cycle(&mut self, h1: usize, members: &[PairKey]) {
        self.cycle.clear();
        self.cycle.push(front(h1));
        self.cycle.push(back(h1));
        for &(_, h) in members[1..].iter().rev() {
            self.cycle.push(front(h as usize));
            self.cycle.push(back(h as usize));
        }
        self.order.clear();
        self.order.extend(
            self.cycle
                .iter()
                .step_by(2)
                .map(|&c| (0.0, c / 6 * 3 + c % 3)),
        );
    }

    /// Removes the glued pair `a`, `b` from the cycle; returns the old edge's new representative:
    /// the first other half-edge of its cycle from `represent`.
    fn separate(&mut self, a: usize, b: usize, represent: usize) -> usize {
        let cycle = &mut self.cycle;
        let at = cycle.iter().position(|&c| c == represent).unwrap_or(0);
        let n = cycle.len();
        let represent = (0..n)
            .map(|k| cycle[(at + k) % n])
            .find(|&c| c != a && c != b)
            .unwrap_or(represent);
        cycle.retain(|&c| c != a && c != b);
        represent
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
    let (c, status) = cover.stiffness(0.5)?;
    Ok((c, cover.mass(mass_kind, 0.5), status))
}
