//! The intrinsic Delaunay cotangent Laplacian of Bobenko and Springborn, "A discrete Laplace–Beltrami
//! operator for simplicial surfaces" (Discrete Comput. Geom. 38, 2007): the edge lengths of the mesh
//! define a flat metric with cone points at the vertices; edges are flipped intrinsically (only their
//! lengths change, the vertices stay) until every edge is locally Delaunay, `cot α + cot β ≥ 0`, and
//! the cotangent stiffness matrix `C` and a mass matrix `M` are assembled on that triangulation.
//!
//! Convention: the crate's. `C` is symmetric negative semi-definite with `C·1 = 0`, its
//! off-diagonal entries are `½ Σ (cot α + cot β)` over the intrinsic edges joining the two vertices,
//! and `Δ = M⁻¹C`. Every interior edge weight is non-negative (the discrete maximum principle);
//! a boundary edge cannot be flipped, so its weight `½ cot α` is negative when the one angle facing it
//! is obtuse. The [`crate::operator::robust`] scheme glues the mesh to its mirror image along the
//! boundary (the tufted cover) and so flips there too: on a closed mesh the two agree.
//!
//! Written by hand (no Rust library offers intrinsic triangulations): a flat half-edge array where
//! half-edge `h` belongs to face `h / 3`, so a flip only rewrites the six slots of its two faces.

use std::collections::VecDeque;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::geometry::{norm, sub};
use crate::mesh::{edge_key, equal_runs, TriMesh};
use crate::operator::mass::{MassKind, MassMatrix};
use crate::operator::VertexStatus;
use crate::sparse::SparseMatrix;

/// No twin: a boundary half-edge.
pub(crate) const NO_TWIN: u32 = u32::MAX;

/// An edge is flipped when its cotangent weight `½(cot α + cot β)` is below `−DELAUNAY_EPS`: the
/// tolerance of geometry-central's `flipToDelaunay`, which `robust` must reproduce.
pub const DELAUNAY_EPS: f64 = 1e-6;

/// A triangulation known only by its connectivity and edge lengths.
#[derive(Debug, Clone)]
pub(crate) struct IntrinsicTriangulation {
    /// Tail vertex of each half-edge; half-edge `3f + k` runs from corner `k` to corner `k + 1`.
    pub tail: Vec<u32>,
    /// The opposite half-edge, or [`NO_TWIN`].
    pub twin: Vec<u32>,
    /// Length of each half-edge's edge (the same in both halves).
    pub length: Vec<f64>,
    /// The edge of each half-edge. Edges are numbered as geometry-central numbers them (by first
    /// appearance, then in order of creation), which fixes the order of the flips: with the flip
    /// tolerance, near-cocircular configurations keep whichever diagonal the order leaves, and the
    /// barycentric mass depends on it.
    pub edge: Vec<u32>,
    /// The half-edge slot that represents each edge (geometry-central's `e.halfedge()`).
    pub canonical: Vec<u32>,
    /// Number of vertices.
    pub vertex_count: usize,
}

#[inline]
fn next(h: usize) -> usize {
    if h % 3 == 2 {
        h - 2
    } else {
        h + 1
    }
}

#[inline]
fn prev(h: usize) -> usize {
    if h % 3 == 0 {
        h + 2
    } else {
        h - 1
    }
}

/// Heron's formula in the form geometry-central uses (clamped at zero), so both sides round alike.
#[inline]
pub(crate) fn heron(a: f64, b: f64, c: f64) -> f64 {
    let s = 0.5 * (a + b + c);
    (s * (s - a) * (s - b) * (s - c)).max(0.0).sqrt()
}

/// The third corner `C` of triangle `(A, B, C)` with `|BC| = l_bc`, `|CA| = l_ca`, on the side that
/// winds counter-clockwise.
fn layout_triangle_vertex(pa: [f64; 2], pb: [f64; 2], l_bc: f64, l_ca: f64) -> [f64; 2] {
    let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
    let l_ab = (dx * dx + dy * dy).sqrt();
    let height = 2.0 * heron(l_ab, l_bc, l_ca) / l_ab;
    let width = (l_ab * l_ab - l_bc * l_bc + l_ca * l_ca) / (2.0 * l_ab);
    let (ux, uy) = (dx / l_ab, dy / l_ab);
    [
        pa[0] + width * ux - height * uy,
        pa[1] + width * uy + height * ux,
    ]
}

impl IntrinsicTriangulation {
    /// Number of faces.
    pub fn face_count(&self) -> usize {
        self.tail.len() / 3
    }

    /// Area of the face holding half-edge `h`.
    #[inline]
    fn face_area(&self, h: usize) -> f64 {
        let f = h / 3 * 3;
        heron(self.length[f], self.length[f + 1], self.length[f + 2])
    }

    /// `½ cot` of the angle facing half-edge `h` in its face.
    #[inline]
    pub fn half_cot(&self, h: usize) -> f64 {
        let (lij, ljk, lki) = (self.length[h], self.length[next(h)], self.length[prev(h)]);
        (-lij * lij + ljk * ljk + lki * lki) / (8.0 * self.face_area(h))
    }

    /// The edge weight `½(cot α + cot β)` of half-edge `h`'s edge (one term on the boundary).
    #[inline]
    pub fn edge_weight(&self, h: usize) -> f64 {
        let t = self.twin[h];
        let w = self.half_cot(h);
        if t == NO_TWIN {
            w
        } else {
            w + self.half_cot(t as usize)
        }
    }

    /// Length of the other diagonal of the quadrilateral formed by the two faces at half-edge `h`,
    /// from laying both triangles out in the plane the way geometry-central does (so both round
    /// alike): `d` at the origin, `b` on the x-axis, then `a`, then `c`.
    fn flipped_length(&self, h: usize) -> f64 {
        let t = self.twin[h] as usize;
        // h runs a → b in (a, b, c); t runs b → a in (b, a, d).
        let l_ab = self.length[h];
        let (l_bc, l_ca) = (self.length[next(h)], self.length[prev(h)]);
        let (l_ad, l_db) = (self.length[next(t)], self.length[prev(t)]);
        let d = [0.0, 0.0];
        let b = [l_db, 0.0];
        let a = layout_triangle_vertex(d, b, l_ab, l_ad);
        let c = layout_triangle_vertex(a, b, l_bc, l_ca);
        (c[0] - d[0]).hypot(c[1] - d[1])
    }

    /// Flips the edge of half-edge `h` (interior, with its twin in another face). The two faces
    /// `(a, b, c)` and `(b, a, d)` become `(c, d, b)` and `(d, c, a)`.
    fn flip(&mut self, h: usize, new_length: f64) {
        let t = self.twin[h] as usize;
        let (a1, a2, b1, b2) = (next(h), prev(h), next(t), prev(t));
        // Old slot → new slot of the four outer half-edges.
        let moved = [(a1, prev(h)), (a2, next(t)), (b1, prev(t)), (b2, next(h))];
        let old: Vec<(u32, u32, f64, u32)> = moved
            .iter()
            .map(|&(s, _)| (self.tail[s], self.twin[s], self.length[s], self.edge[s]))
            .collect();
        let was_canonical: Vec<bool> = moved
            .iter()
            .map(|&(s, _)| self.canonical[self.edge[s] as usize] == s as u32)
            .collect();
        let relocate = |x: u32| -> u32 {
            moved
                .iter()
                .find(|&&(s, _)| s as u32 == x)
                .map_or(x, |&(_, d)| d as u32)
        };
        let (c, d) = (self.tail[a2], self.tail[b2]);
        for (k, (&(_, dst), &(tail, twin, length, edge))) in moved.iter().zip(&old).enumerate() {
            let twin = if twin == NO_TWIN {
                NO_TWIN
            } else {
                relocate(twin)
            };
            self.tail[dst] = tail;
            self.twin[dst] = twin;
            self.length[dst] = length;
            self.edge[dst] = edge;
            if twin != NO_TWIN {
                self.twin[twin as usize] = dst as u32;
            }
            if was_canonical[k] {
                self.canonical[edge as usize] = dst as u32;
            }
        }
        self.tail[h] = c;
        self.tail[t] = d;
        self.length[h] = new_length;
        self.length[t] = new_length;
    }

    /// Flips edges until every one is locally Delaunay, in geometry-central's order: a queue of all
    /// edges by number, each tried from its representing half-edge, and the four outer edges of each
    /// flipped quadrilateral queued again. Returns the number of flips.
    pub fn flip_to_delaunay(&mut self) -> usize {
        let ne = self.canonical.len();
        let mut queued = vec![true; ne];
        let mut queue: VecDeque<u32> = (0..ne as u32).collect();
        let mut flips = 0usize;
        // Each flip lowers the Dirichlet energy; the cap only guards against rounding cycles.
        let cap = 64 * self.tail.len() + 1024;
        while let Some(e) = queue.pop_front() {
            queued[e as usize] = false;
            let h = self.canonical[e as usize] as usize;
            let t = self.twin[h];
            if t == NO_TWIN || t as usize / 3 == h / 3 {
                continue;
            }
            let t = t as usize;
            if !(self.edge_weight(h) < -DELAUNAY_EPS) {
                continue;
            }
            let new_length = self.flipped_length(h);
            if !new_length.is_finite() {
                continue;
            }
            // A vertex of degree one (its only edge is this one) cannot be flipped away.
            if next(h) == t || next(t) == h {
                continue;
            }
            self.flip(h, new_length);
            flips += 1;
            if flips > cap {
                break;
            }
            for s in [next(h), prev(h), next(t), prev(t)] {
                let edge = self.edge[s];
                if !queued[edge as usize] {
                    queued[edge as usize] = true;
                    queue.push_back(edge);
                }
            }
        }
        flips
    }

    /// The stiffness matrix `C` (scaled by `scale`) and the statuses: a vertex on no face is
    /// [`VertexStatus::Isolated`] with an empty row; a face whose area is not positive, or whose
    /// weights are not finite, adds nothing and makes its vertices [`VertexStatus::Degenerate`].
    ///
    /// # Errors
    /// [`Error::InvalidOption`] when `C` would have more entries than a `u32` offset holds.
    pub fn stiffness(&self, scale: f64) -> Result<(SparseMatrix, Vec<VertexStatus>)> {
        let nv = self.vertex_count;
        // Each face's three `½ cot`, or `None` for a face that adds nothing.
        let weights: Vec<Option<[f64; 3]>> = (0..self.face_count())
            .into_par_iter()
            .with_min_len(4096)
            .map(|f| {
                let w = [0, 1, 2].map(|k| self.half_cot(3 * f + k));
                (self.face_area(3 * f) > 0.0 && w.iter().all(|x| x.is_finite())).then_some(w)
            })
            .collect();
        let mut status = vec![VertexStatus::Isolated; nv];
        for (f, w) in weights.iter().enumerate() {
            for &v in &self.tail[3 * f..3 * f + 3] {
                let s = &mut status[v as usize];
                if w.is_none() {
                    *s = VertexStatus::Degenerate;
                } else if *s == VertexStatus::Isolated {
                    *s = VertexStatus::Valid;
                }
            }
        }
        let term = |h: usize| weights[h / 3].map(|w| w[h % 3]);
        // One term per edge, both of its half-edges' angles summed.
        let edges: Vec<(u32, u32, f64)> = self
            .canonical
            .par_iter()
            .with_min_len(4096)
            .filter_map(|&h| {
                let h = h as usize;
                let (i, j) = (self.tail[h], self.tail[next(h)]);
                let t = self.twin[h];
                let across = if t == NO_TWIN { None } else { term(t as usize) };
                let w = match (term(h), across) {
                    (None, None) => return None,
                    (a, b) => a.unwrap_or(0.0) + b.unwrap_or(0.0),
                };
                (i != j).then_some((i, j, scale * w))
            })
            .collect();
        Ok((laplacian_from_edges(nv, &edges)?, status))
    }

    /// A mass matrix of `kind` on this triangulation, scaled by `scale`.
    pub fn mass(&self, kind: MassKind, scale: f64) -> MassMatrix {
        let faces = (0..self.face_count()).map(|f| {
            let h = 3 * f;
            let corners = [self.tail[h], self.tail[h + 1], self.tail[h + 2]];
            // Length opposite corner k: the half-edge from corner k+1.
            let lengths = [self.length[h + 1], self.length[h + 2], self.length[h]];
            (corners, lengths)
        });
        crate::operator::mass::mass_from_lengths(self.vertex_count, faces, kind).scaled(scale)
    }
}

/// The symmetric Laplacian with off-diagonal `C_ij = Σ w` over the listed edges `(i, j, w)` (each
/// edge once, in either direction) and diagonal `C_ii = −Σ_j C_ij`: CSR with sorted columns, a
/// diagonal entry in every row that has an edge. Both rows of an edge sum its terms in the order of
/// `edges`, so `C` is exactly symmetric.
///
/// # Errors
/// [`Error::InvalidOption`] when the matrix would have more entries than a `u32` offset holds.
pub(crate) fn laplacian_from_edges(n: usize, edges: &[(u32, u32, f64)]) -> Result<SparseMatrix> {
    use std::sync::atomic::{AtomicU32, AtomicU64, Ordering::Relaxed};
    // Each row's terms, in the order of `edges`, by a counting sort: each of a few runs of edges
    // counts its terms per row, then writes them after the earlier runs' in every row.
    let parts = rayon::current_num_threads().clamp(1, 8);
    let run = edges.len().div_ceil(parts).max(1);
    let counts: Vec<Vec<u32>> = edges
        .par_chunks(run)
        .map(|run| {
            let mut count = vec![0u32; n];
            for &(i, j, _) in run {
                count[i as usize] += 1;
                count[j as usize] += 1;
            }
            count
        })
        .collect();
    let mut starts = vec![0usize; n + 1];
    let mut slots: Vec<Vec<usize>> = vec![vec![0; n]; counts.len()];
    for r in 0..n {
        let mut at = starts[r];
        for (count, slot) in counts.iter().zip(&mut slots) {
            slot[r] = at;
            at += count[r] as usize;
        }
        starts[r + 1] = at;
    }
    drop(counts);
    let cols: Vec<AtomicU32> = (0..starts[n]).map(|_| AtomicU32::new(0)).collect();
    let vals: Vec<AtomicU64> = (0..starts[n]).map(|_| AtomicU64::new(0)).collect();
    edges
        .par_chunks(run)
        .zip(slots.par_iter_mut())
        .for_each(|(run, slot)| {
            for &(i, j, w) in run {
                for (r, c) in [(i, j), (j, i)] {
                    let at = &mut slot[r as usize];
                    cols[*at].store(c, Relaxed);
                    vals[*at].store(w.to_bits(), Relaxed);
                    *at += 1;
                }
            }
        });
    drop(slots);
    let len = |r: usize| starts[r + 1] - starts[r];
    let bound = |r: usize| if len(r) == 0 { 0 } else { len(r) + 1 };
    let (matrix, _) = crate::sparse::assemble_bounded(n, n, bound, |r, row_cols, row_vals| {
        let mut diagonal = 0.0;
        let terms = starts[r]..starts[r + 1];
        for (k, t) in terms.enumerate() {
            let w = f64::from_bits(vals[t].load(Relaxed));
            (row_cols[k], row_vals[k]) = (cols[t].load(Relaxed), w);
            diagonal -= w;
        }
        if let (Some(c), Some(v)) = (row_cols.last_mut(), row_vals.last_mut()) {
            (*c, *v) = (r as u32, diagonal);
        }
        VertexStatus::Valid
    })?;
    Ok(matrix)
}

/// The Euclidean edge lengths of each face's half-edges (`3f + k` from corner `k` to `k + 1`).
pub(crate) fn face_lengths(mesh: &TriMesh) -> Vec<f64> {
    let p = mesh.positions();
    let mut lengths = vec![0.0; 3 * mesh.face_count()];
    lengths
        .par_chunks_mut(3)
        .zip(mesh.faces().par_iter())
        .with_min_len(4096)
        .for_each(|(l, f)| {
            for k in 0..3 {
                l[k] = norm(sub(p[f[(k + 1) % 3] as usize], p[f[k] as usize]));
            }
        });
    lengths
}

/// Geometry-central's intrinsic mollification: with `δ = factor × mean edge length` (each distinct
/// vertex pair counted once), every length grows by `ε = max(0, max over corners of l_c − l_a − l_b + δ)`,
/// so every triangle satisfies the strict triangle inequality by at least `δ`.
pub(crate) fn mollify(lengths: &mut [f64], groups: &[EdgeGroup], factor: f64) {
    if !(factor > 0.0) || lengths.is_empty() {
        return;
    }
    // One length per edge, summed in order of first appearance as geometry-central sums them (the
    // last bits of δ can decide a flip at the tolerance): the groups are in that order.
    let sum: f64 = groups
        .iter()
        .map(|&(h, _, _)| lengths[h as usize])
        .fold(0.0, |a, l| a + l);
    let delta = sum / groups.len() as f64 * factor;
    let eps = lengths
        .par_chunks_exact(3)
        .with_min_len(4096)
        .map(|f| {
            (0..3)
                .map(|k| f[k] - f[(k + 1) % 3] - f[(k + 2) % 3] + delta)
                .fold(0.0f64, f64::max)
        })
        .reduce(|| 0.0, f64::max);
    if eps > 0.0 {
        lengths.par_iter_mut().for_each(|l| *l += eps);
    }
}

/// The intrinsic Delaunay `(C, M)` of a manifold, consistently oriented mesh, and one status per
/// vertex. `mollify_factor` (0 for none) is the intrinsic mollification of [`crate::operator::robust`],
/// for meshes with near-degenerate faces.
///
/// # Errors
/// [`Error::NonManifoldEdge`] for an edge with three or more faces, [`Error::InconsistentOrientation`]
/// for two faces that run an edge the same way.
pub fn intrinsic_delaunay(
    mesh: &TriMesh,
    mass_kind: MassKind,
    mollify_factor: f64,
) -> Result<(SparseMatrix, MassMatrix, Vec<VertexStatus>)> {
    let faces = mesh.faces();
    let (keys, groups) = edge_groups(faces);
    let mut length = face_lengths(mesh);
    mollify(&mut length, &groups, mollify_factor);
    let tail: Vec<u32> = faces.iter().flat_map(|f| *f).collect();
    let twin = manifold_twins(&tail, &keys)?;
    // Edges numbered by first appearance, each represented by its first half-edge.
    let mut edge = vec![0u32; tail.len()];
    let mut canonical = Vec::with_capacity(groups.len());
    for (id, &(h, start, end)) in groups.iter().enumerate() {
        canonical.push(h);
        for &(_, g) in &keys[start as usize..end as usize] {
            edge[g as usize] = id as u32;
        }
    }
    let mut tri = IntrinsicTriangulation {
        tail,
        twin,
        length,
        edge,
        canonical,
        vertex_count: mesh.vertex_count(),
    };
    tri.flip_to_delaunay();
    let (c, status) = tri.stiffness(1.0)?;
    Ok((c, tri.mass(mass_kind, 1.0), status))
}

/// The twin of each half-edge ([`NO_TWIN`] on the boundary), from the half-edges sorted by vertex
/// pair; the first pair in that order with three or more half-edges, or two running the same way,
/// is the error.
fn manifold_twins(tail: &[u32], keys: &[PairKey]) -> Result<Vec<u32>> {
    let mut twin = vec![NO_TWIN; tail.len()];
    for run in equal_runs(keys, |k| k.0) {
        let key = keys[run.start].0;
        let (a, b) = ((key >> 32) as usize, (key & 0xFFFF_FFFF) as usize);
        match keys[run] {
            [_] => {}
            [(_, h), (_, g)] => {
                let (h, g) = (h as usize, g as usize);
                if tail[h] == tail[g] {
                    return Err(Error::InconsistentOrientation {
                        a,
                        b,
                        face: h / 3,
                        other: g / 3,
                    });
                }
                twin[h] = g as u32;
                twin[g] = h as u32;
            }
            _ => return Err(Error::NonManifoldEdge { a, b }),
        }
    }
    Ok(twin)
}

/// An original half-edge keyed by its unordered vertex pair: `(pair, half-edge)`.
pub(crate) type PairKey = (u64, u32);

/// A group of half-edges on one vertex pair: `(first half-edge, start, end)` in the sorted keys.
pub(crate) type EdgeGroup = (u32, u32, u32);

/// The half-edges (`3f + k`, from corner `k` to `k + 1`) grouped by unordered vertex pair: the keys
/// sorted (within a group, the half-edges in order of appearance), and the groups numbered as
/// geometry-central numbers edges, by first appearance.
pub(crate) fn edge_groups(faces: &[[u32; 3]]) -> (Vec<PairKey>, Vec<EdgeGroup>) {
    let mut keys: Vec<PairKey> = (0..3 * faces.len())
        .into_par_iter()
        .map(|h| {
            let t = faces[h / 3];
            (edge_key(t[h % 3], t[(h % 3 + 1) % 3]), h as u32)
        })
        .collect();
    keys.par_sort_unstable();
    let mut groups: Vec<EdgeGroup> = equal_runs(&keys, |k| k.0)
        .map(|run| (keys[run.start].1, run.start as u32, run.end as u32))
        .collect();
    groups.par_sort_unstable();
    (keys, groups)
}
