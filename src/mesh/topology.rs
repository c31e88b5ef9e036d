//! Connectivity shared by every operator: each vertex's one-ring in the paper's order, the vertex
//! across each one-ring edge, boundary flags and boundary loops.
//!
//! # Order
//! For vertex `i` with neighbours `j_1 … j_n` (the paper's `i_1 … i_n`), the faces `(i, j_k, j_{k+1})`
//! are faces of the mesh with that orientation, so `j_{k+1}` is the paper's `j_+` of `j_k`. At an
//! interior vertex the ring is cyclic (`n` faces); at a boundary vertex it is an open fan
//! `j_1 … j_n` with `n − 1` faces, where `i → j_1` and `j_n → i` are the two boundary edges.
//!
//! # Cost
//! Built once in O(F) by a counting sort of face corners per vertex (no hashing); each vertex's fan is
//! then ordered and checked independently, in parallel. The vertices across the ring edges are
//! read off the ordered rings on first use (only Δᴰ asks for them).

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::OnceLock;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::mesh::TriMesh;
use crate::sparse::{carve, carve_by_offsets, row_blocks};

/// Fans with at most this many corners are ordered in stack buffers, with their corners compared
/// as whole arrays.
const LANES: usize = 16;

/// Marks "no vertex" (or "no face") in the `u32` arrays: the vertex across a boundary edge, the
/// closing face of an open fan.
pub const NO_VERTEX: u32 = u32::MAX;

/// The serial of the next topology built.
static NEXT_SERIAL: AtomicU64 = AtomicU64::new(0);

/// One-rings, opposite vertices, boundary flags and loops of a [`TriMesh`].
#[derive(Debug, Clone)]
pub struct Topology {
    offsets: Vec<u32>,
    ring: Vec<u32>,
    /// Built on first use by [`Topology::opposite`]: of all the operators only Δᴰ needs it, so
    /// the others do not pay for it.
    opposite: OnceLock<Vec<u32>>,
    /// Tells this topology (and its clones, which have the same connectivity) from every other
    /// one built in the process, so that a symbolic pattern built from it can check it is used on it.
    serial: u64,
    /// [`TriMesh::connectivity_fingerprint`] of the mesh this was built from.
    mesh_fingerprint: u64,
    fan_faces: Vec<u32>,
    boundary: Vec<bool>,
    boundary_loops: Vec<Vec<u32>>,
    isolated: Vec<u32>,
    /// The vertices whose faces are not one consistently oriented fan, sorted by vertex, with
    /// their fans; empty on a manifold, consistently oriented mesh (then every query is one branch).
    non_manifold: Vec<NonManifoldVertex>,
    /// Every defect found, in vertex order of the vertex that reported it.
    defects: Vec<Defect>,
}

/// One fan around a vertex, in the order of the module docs: the faces `(i, j_k, j_{k+1})`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fan {
    /// The neighbours `j_1 … j_m` (`m` faces when closed, `m − 1` when open).
    pub ring: Vec<u32>,
    /// The faces `(i, j_k, j_{k+1})`, in order.
    pub faces: Vec<u32>,
    /// Whether the fan goes all the way round (its last face shares an edge with its first).
    pub closed: bool,
}

/// A vertex whose faces are not one consistently oriented fan.
#[derive(Debug, Clone, PartialEq, Eq)]
struct NonManifoldVertex {
    vertex: u32,
    fans: Vec<Fan>,
    /// Whether some edge at the vertex has exactly one face (a true boundary edge).
    on_boundary: bool,
}

/// A connectivity defect found while building a [`Topology`]. None of them stops the build: each
/// is confined to the vertices it touches, which get [`crate::VertexStatus::NonManifold`] from the
/// fan-based operators (see each operator's docs for its rule).
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Defect {
    /// The faces around `vertex` form `fans` fans, or one fan broken at a bad edge.
    NonManifoldVertex {
        /// The vertex.
        vertex: usize,
        /// How many fans its faces form.
        fans: usize,
    },
    /// Edge `(a, b)` (`a < b`) has `faces` ≥ 3 faces.
    NonManifoldEdge {
        /// The lower end.
        a: usize,
        /// The higher end.
        b: usize,
        /// How many faces use it.
        faces: usize,
    },
    /// Edge `(a, b)` (`a < b`) has two faces that traverse it in the same direction.
    InconsistentEdge {
        /// The lower end.
        a: usize,
        /// The higher end.
        b: usize,
        /// The two faces, lower index first.
        faces: [usize; 2],
    },
    /// Face `face` has the same vertices in the same cyclic order as the earlier face `first`;
    /// it is left out of every fan (dropped).
    DuplicateFace {
        /// The dropped face.
        face: usize,
        /// The face it repeats, which is kept.
        first: usize,
    },
    /// Face `face` repeats the earlier face `first` with the opposite orientation; both are kept,
    /// and their vertices are non-manifold.
    OppositeFace {
        /// The later face.
        face: usize,
        /// The earlier one.
        first: usize,
    },
}

impl Defect {
    /// A short lowercase name of the kind of defect (for `beltrami info` and the C ABI).
    pub fn kind(&self) -> &'static str {
        match self {
            Defect::NonManifoldVertex { .. } => "non-manifold vertex",
            Defect::NonManifoldEdge { .. } => "non-manifold edge",
            Defect::InconsistentEdge { .. } => "inconsistently oriented edge",
            Defect::DuplicateFace { .. } => "duplicate face (dropped)",
            Defect::OppositeFace { .. } => "oppositely oriented duplicate face",
        }
    }

    /// The kind as a small integer, stable across the C ABI: 1 non-manifold vertex, 2 non-manifold
    /// edge, 3 inconsistent edge, 4 duplicate face, 5 oppositely oriented duplicate.
    pub fn code(&self) -> u8 {
        match self {
            Defect::NonManifoldVertex { .. } => 1,
            Defect::NonManifoldEdge { .. } => 2,
            Defect::InconsistentEdge { .. } => 3,
            Defect::DuplicateFace { .. } => 4,
            Defect::OppositeFace { .. } => 5,
        }
    }

    /// The elements it names, as `(first, second, count)`: vertex and fans; edge ends and faces
    /// (2 for an inconsistent edge); face and the face it repeats (count 2).
    pub fn elements(&self) -> (usize, usize, usize) {
        match *self {
            Defect::NonManifoldVertex { vertex, fans } => (vertex, fans, fans),
            Defect::NonManifoldEdge { a, b, faces } => (a, b, faces),
            Defect::InconsistentEdge { a, b, .. } => (a, b, 2),
            Defect::DuplicateFace { face, first } | Defect::OppositeFace { face, first } => {
                (face, first, 2)
            }
        }
    }

    /// The strict error equivalent to this defect (what [`Topology::strict`] refuses with).
    pub fn to_error(&self) -> Error {
        match *self {
            Defect::NonManifoldVertex { vertex, fans } => Error::NonManifoldVertex {
                vertex,
                fans: fans.max(2),
            },
            Defect::NonManifoldEdge { a, b, .. } => Error::NonManifoldEdge { a, b },
            Defect::InconsistentEdge { a, b, faces } => Error::InconsistentOrientation {
                a,
                b,
                other: faces[0],
                face: faces[1],
            },
            Defect::DuplicateFace { face, first } | Defect::OppositeFace { face, first } => {
                Error::DuplicateFace { face, first }
            }
        }
    }
}

impl std::fmt::Display for Defect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Defect::NonManifoldVertex { vertex, fans } => {
                write!(f, "vertex {vertex} is non-manifold ({fans} fans)")
            }
            Defect::NonManifoldEdge { a, b, faces } => {
                write!(f, "edge ({a}, {b}) has {faces} faces")
            }
            Defect::InconsistentEdge { a, b, faces } => write!(
                f,
                "faces {} and {} traverse edge ({a}, {b}) the same way",
                faces[0], faces[1]
            ),
            Defect::DuplicateFace { face, first } => {
                write!(f, "face {face} duplicates face {first} (dropped)")
            }
            Defect::OppositeFace { face, first } => write!(
                f,
                "face {face} repeats face {first} with the opposite orientation"
            ),
        }
    }
}

impl Topology {
    /// Builds the connectivity of any triangle soup ([`TriMesh`] has checked its indices and
    /// coordinates). Defects are confined to the vertices they touch and listed by
    /// [`Topology::defects`]:
    /// - exact duplicate faces are left out of every fan ([`Defect::DuplicateFace`]);
    /// - a vertex whose faces form several fans, or meet an edge with three or more faces or with two
    ///   faces that disagree in orientation, is *non-manifold* ([`Topology::is_non_manifold`]): its
    ///   fans, each ordered on its own and broken at such edges, are in [`Topology::fans`], its
    ///   [`Topology::one_ring`] holds its distinct neighbours with no faces
    ///   ([`Topology::fan_faces`] all [`NO_VERTEX`]), and it counts as a boundary vertex.
    ///
    /// Isolated vertices get an empty ring and are listed by [`Topology::isolated`].
    ///
    /// # Errors
    /// None today; the `Result` is kept for the callers of the strict version.
    ///
    /// # Cost
    /// O(F) on a manifold mesh; only the defective vertices take a slower path, and the arrays are
    /// laid out a second time when there are any.
    pub fn new(mesh: &TriMesh) -> Result<Self> {
        Self::build(mesh, false)
    }

    /// Builds the connectivity of `mesh`, refusing any defect (the checks of earlier versions).
    ///
    /// # Errors
    /// [`Error::DuplicateFace`], [`Error::NonManifoldEdge`], [`Error::InconsistentOrientation`],
    /// [`Error::NonManifoldVertex`] — the one at the lowest vertex index when there are several.
    /// Isolated vertices are not errors.
    pub fn strict(mesh: &TriMesh) -> Result<Self> {
        Self::build(mesh, true)
    }

    fn build(mesh: &TriMesh, strict: bool) -> Result<Self> {
        let n = mesh.vertex_count();
        let faces = mesh.faces();
        let (mut offsets, mut boundary, mut ring, mut fan_faces) = corners_by_vertex(faces, n);
        let outcomes = order_fans(
            faces,
            &offsets,
            &mut ring,
            &mut fan_faces,
            &mut boundary,
            strict,
        );
        if let Some((_, e)) = outcomes
            .iter()
            .filter_map(|(e, _)| e.clone())
            .min_by_key(|(v, _)| *v)
        {
            return Err(e);
        }
        let slow: Vec<u32> = outcomes.into_iter().flat_map(|(_, s)| s).collect();
        let (mut non_manifold, mut defects) = (Vec::new(), Vec::new());
        if !slow.is_empty() {
            (offsets, ring, fan_faces) = relayout(
                mesh,
                &slow,
                offsets,
                ring,
                fan_faces,
                &mut boundary,
                &mut non_manifold,
                &mut defects,
            );
        }
        let isolated = (0..n)
            .into_par_iter()
            .filter(|&v| offsets[v] == offsets[v + 1])
            .map(|v| v as u32)
            .collect();
        let mut topology = Self {
            offsets,
            ring,
            opposite: OnceLock::new(),
            serial: NEXT_SERIAL.fetch_add(1, Ordering::Relaxed),
            mesh_fingerprint: mesh.connectivity_fingerprint(),
            fan_faces,
            boundary,
            boundary_loops: Vec::new(),
            isolated,
            non_manifold,
            defects,
        };
        if topology.boundary.par_iter().any(|&b| b) {
            topology.boundary_loops = if topology.non_manifold.is_empty() {
                topology.trace_boundary_loops()
            } else {
                topology.trace_boundary_loops_general(mesh)
            };
        }
        Ok(topology)
    }

    /// Every defect found, ordered by the vertex that found it (the lower end of an edge, the
    /// lowest vertex of a face). Empty on a manifold, consistently oriented mesh without duplicates.
    pub fn defects(&self) -> &[Defect] {
        &self.defects
    }

    /// Whether vertex `i` is non-manifold: its faces are not one fan, or some edge at it has three
    /// or more faces, or two faces that disagree in orientation.
    #[inline]
    pub fn is_non_manifold(&self, i: usize) -> bool {
        !self.non_manifold.is_empty() && self.non_manifold_index(i).is_some()
    }

    fn non_manifold_index(&self, i: usize) -> Option<usize> {
        self.non_manifold
            .binary_search_by_key(&(i as u32), |d| d.vertex)
            .ok()
    }

    /// The non-manifold vertices, in increasing order.
    pub fn non_manifold_vertices(&self) -> impl Iterator<Item = usize> + '_ {
        self.non_manifold.iter().map(|d| d.vertex as usize)
    }

    /// The fans of non-manifold vertex `i` (each ordered as in the module docs, broken at edges
    /// with three or more faces and at edges whose faces disagree in orientation); `None` when `i`
    /// is not non-manifold (its one fan is [`Topology::one_ring`]).
    pub fn fans(&self, i: usize) -> Option<&[Fan]> {
        self.non_manifold_index(i)
            .map(|k| &self.non_manifold[k].fans[..])
    }

    /// Whether non-manifold vertex `i` has an edge with exactly one face (a true boundary edge, as
    /// opposed to a fan broken at a defective edge). `false` for other vertices.
    pub fn non_manifold_on_boundary(&self, i: usize) -> bool {
        self.non_manifold_index(i)
            .is_some_and(|k| self.non_manifold[k].on_boundary)
    }

    /// The faces left out of every fan, as exact duplicates of earlier faces.
    pub fn dropped_faces(&self) -> Vec<usize> {
        self.defects
            .iter()
            .filter_map(|d| match d {
                Defect::DuplicateFace { face, .. } => Some(*face),
                _ => None,
            })
            .collect()
    }

    /// Number of edges (distinct vertex pairs joined by a face).
    pub fn edge_count(&self) -> usize {
        self.ring.len() / 2
    }

    /// Memory held, in bytes, including what was built on first use ([`Topology::opposite`]).
    pub fn heap_bytes(&self) -> usize {
        let u32s = self.offsets.len()
            + self.ring.len()
            + self.fan_faces.len()
            + self.isolated.len()
            + self.boundary_loops.iter().map(Vec::len).sum::<usize>()
            + self.opposite.get().map_or(0, Vec::len)
            + self
                .non_manifold
                .iter()
                .map(|d| {
                    d.fans
                        .iter()
                        .map(|f| f.ring.len() + f.faces.len())
                        .sum::<usize>()
                })
                .sum::<usize>();
        u32s * 4 + self.boundary.len()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.boundary.len()
    }

    fn span(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }

    /// The one-ring `j_1 … j_n` of vertex `i`, in the order described in the module docs.
    pub fn one_ring(&self, i: usize) -> &[u32] {
        &self.ring[self.span(i)]
    }

    /// For each `k`, the vertex `p'_j` across the edge `[j_k, j_{k+1}]` from `i` (the paper's (3.7)),
    /// or [`NO_VERTEX`] when that edge is on the boundary or, for a boundary vertex, `k = n`.
    ///
    /// The first call builds these for every vertex, in parallel.
    pub fn opposite(&self, i: usize) -> &[u32] {
        &self.opposite.get_or_init(|| self.opposite_vertices())[self.span(i)]
    }

    /// Tells this topology and its clones from every other one built in the process.
    /// Whether this topology was built from `mesh`'s connectivity (its vertex count and faces; the
    /// positions may have changed since).
    pub fn belongs_to(&self, mesh: &TriMesh) -> bool {
        self.vertex_count() == mesh.vertex_count()
            && self.mesh_fingerprint == mesh.connectivity_fingerprint()
    }

    /// [`Topology::belongs_to`] as a typed error naming the mismatch.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] for another vertex count, [`Error::InvalidOption`] (`topology`) for
    /// the same count with other faces.
    pub fn check_belongs_to(&self, mesh: &TriMesh) -> Result<()> {
        if mesh.vertex_count() != self.vertex_count() {
            return Err(Error::LengthMismatch {
                what: "topology vertex count",
                expected: mesh.vertex_count(),
                found: self.vertex_count(),
            });
        }
        if !self.belongs_to(mesh) {
            return Err(Error::InvalidOption {
                name: "topology",
                message: format!(
                    "it was built from another mesh: {} vertices as this one, but other faces \
                     ({} here)",
                    mesh.vertex_count(),
                    mesh.face_count()
                ),
            });
        }
        Ok(())
    }

    pub(crate) fn serial(&self) -> u64 {
        self.serial
    }

    /// The vertex across each ring edge, for all vertices. Face `(i, a, b)` is `(a, b, i)` in
    /// `a`'s fan, so `b` is followed by `i` in `a`'s ring; the face on the other side of `[a, b]`
    /// is `(a, p', b)`, so `p'` is the neighbour before `b` there (none when `b` opens `a`'s fan).
    fn opposite_vertices(&self) -> Vec<u32> {
        let mut opposite = vec![0u32; self.ring.len()];
        crate::memory::advise_huge_pages(&opposite);
        const BLOCK: usize = 4096;
        let blocks: Vec<_> = row_blocks(self.vertex_count(), BLOCK).collect();
        let pieces = carve_by_offsets(&mut opposite, &self.offsets, &blocks);
        blocks
            .into_par_iter()
            .zip(pieces)
            .for_each(|((lo, hi), piece)| {
                let base = self.offsets[lo] as usize;
                for i in lo..hi {
                    let (ring, faces) = (self.one_ring(i), self.fan_faces(i));
                    let out = &mut piece[self.offsets[i] as usize - base..][..ring.len()];
                    for k in 0..ring.len() {
                        out[k] = if faces[k] == NO_VERTEX || self.is_non_manifold(ring[k] as usize)
                        {
                            NO_VERTEX
                        } else {
                            let (a, b) = (ring[k] as usize, ring[(k + 1) % ring.len()]);
                            let ring_a = self.one_ring(a);
                            match ring_a.iter().position(|&x| x == b) {
                                Some(0) if self.boundary[a] => NO_VERTEX,
                                Some(0) => ring_a[ring_a.len() - 1],
                                Some(m) => ring_a[m - 1],
                                // A manifold fan holds its faces' vertices; kept total all the same.
                                None => NO_VERTEX,
                            }
                        };
                    }
                }
            });
        opposite
    }

    /// For each `k`, the face `(i, j_k, j_{k+1})`, or [`NO_VERTEX`] for `k = n` at a boundary vertex.
    pub fn fan_faces(&self, i: usize) -> &[u32] {
        &self.fan_faces[self.span(i)]
    }

    /// Number of neighbours of vertex `i`.
    pub fn valence(&self, i: usize) -> usize {
        (self.offsets[i + 1] - self.offsets[i]) as usize
    }

    /// Number of faces around vertex `i` (`n` inside, `n − 1` on the boundary).
    pub fn face_valence(&self, i: usize) -> usize {
        let n = self.valence(i);
        if self.boundary[i] {
            n.saturating_sub(1)
        } else {
            n
        }
    }

    /// Whether vertex `i` lies on the boundary (its fan is open). Isolated vertices count as boundary.
    pub fn is_boundary(&self, i: usize) -> bool {
        self.boundary[i]
    }

    /// Per-vertex boundary flags.
    pub fn boundary_flags(&self) -> &[bool] {
        &self.boundary
    }

    /// Boundary loops, each a closed sequence of vertices walked with the mesh on the left.
    pub fn boundary_loops(&self) -> &[Vec<u32>] {
        &self.boundary_loops
    }

    /// Vertices that no face uses.
    pub fn isolated(&self) -> &[u32] {
        &self.isolated
    }

    /// Whether the mesh has no boundary.
    pub fn is_closed(&self) -> bool {
        self.boundary_loops.is_empty()
    }

    /// The flat arrays `(offsets, ring)`: vertex `i`'s ring is `ring[offsets[i]..offsets[i+1]]`.
    /// This is the layout the C ABI hands out.
    pub fn ring_arrays(&self) -> (&[u32], &[u32]) {
        (&self.offsets, &self.ring)
    }

    /// Vertices within `rings` edges of `i` (excluding `i`), in breadth-first order, ring by ring.
    /// `scratch` must be all `false` and `vertex_count()` long; it is left all `false`.
    pub fn k_ring(&self, i: usize, rings: usize, scratch: &mut [bool], out: &mut Vec<u32>) {
        out.clear();
        scratch[i] = true;
        let mut start = 0;
        out.extend(
            self.one_ring(i)
                .iter()
                .copied()
                .filter(|&j| !std::mem::replace(&mut scratch[j as usize], true)),
        );
        for _ in 1..rings {
            let end = out.len();
            for idx in start..end {
                let v = out[idx] as usize;
                for &j in self.one_ring(v) {
                    if !scratch[j as usize] {
                        scratch[j as usize] = true;
                        out.push(j);
                    }
                }
            }
            start = end;
        }
        scratch[i] = false;
        for &j in out.iter() {
            scratch[j as usize] = false;
        }
    }

    /// Boundary loops when some vertices are non-manifold: walked along the edges with exactly one
    /// face, at a non-manifold vertex leaving by the fan the loop came in by (or, when that fan's
    /// other end is not a boundary edge, by any boundary edge not walked yet).
    fn trace_boundary_loops_general(&self, mesh: &TriMesh) -> Vec<Vec<u32>> {
        let faces = mesh.faces();
        // Outgoing boundary edges `v → j_1` per vertex, with the fan each opens and the neighbour
        // that fan closes with.
        let mut out: std::collections::BTreeMap<u32, Vec<(u32, u32)>> = Default::default();
        let single = |v: u32, j: u32| {
            // Faces on edge (v, j) that the fans of v keep.
            let fans_of = |v: u32| -> Vec<u32> {
                match self.fans(v as usize) {
                    Some(fans) => fans.iter().flat_map(|f| f.faces.iter().copied()).collect(),
                    None => self
                        .fan_faces(v as usize)
                        .iter()
                        .copied()
                        .filter(|&f| f != NO_VERTEX)
                        .collect(),
                }
            };
            fans_of(v)
                .into_iter()
                .filter(|&f| faces[f as usize].contains(&j))
                .count()
                == 1
        };
        for v in 0..self.vertex_count() {
            if !self.boundary[v] || self.valence(v) == 0 {
                continue;
            }
            match self.fans(v) {
                None => out
                    .entry(v as u32)
                    .or_default()
                    .push((self.one_ring(v)[0], *self.one_ring(v).last().unwrap_or(&0))),
                Some(fans) => {
                    for fan in fans.iter().filter(|f| !f.closed) {
                        let (first, last) = (fan.ring[0], fan.ring[fan.ring.len() - 1]);
                        if single(v as u32, first) {
                            out.entry(v as u32).or_default().push((first, last));
                        }
                    }
                }
            }
        }
        let mut used: std::collections::HashSet<(u32, u32)> = Default::default();
        let mut loops = Vec::new();
        let starts: Vec<(u32, u32)> = out
            .iter()
            .flat_map(|(&v, e)| e.iter().map(move |&(j, _)| (v, j)))
            .collect();
        for (v0, j0) in starts {
            if used.contains(&(v0, j0)) {
                continue;
            }
            let mut lp = Vec::new();
            let (mut v, mut j) = (v0, j0);
            while used.insert((v, j)) {
                lp.push(v);
                // At j, leave by the fan whose last neighbour is v, else by any unused edge.
                let Some(edges) = out.get(&j) else { break };
                let next = edges
                    .iter()
                    .find(|&&(_, last)| last == v)
                    .or_else(|| edges.iter().find(|&&(k, _)| !used.contains(&(j, k))));
                match next {
                    Some(&(k, _)) => (v, j) = (j, k),
                    None => break,
                }
            }
            loops.push(lp);
        }
        loops
    }

    fn trace_boundary_loops(&self) -> Vec<Vec<u32>> {
        let n = self.vertex_count();
        let mut visited = vec![false; n];
        let mut loops = Vec::new();
        for start in 0..n {
            if !self.boundary[start] || visited[start] || self.valence(start) == 0 {
                continue;
            }
            let mut lp = Vec::new();
            let mut v = start;
            // Manifoldness guarantees each boundary vertex has one outgoing boundary edge i → j_1.
            while !visited[v] {
                visited[v] = true;
                lp.push(v as u32);
                v = self.one_ring(v)[0] as usize;
            }
            loops.push(lp);
        }
        loops
    }
}

/// Lays the arrays out again with the slow path's rings at the vertices in `slow` (sorted), whose
/// ring lengths the counting pass could not know: exact duplicates leave them shorter, several fans
/// longer. Records the non-manifold vertices and the defects.
#[allow(clippy::too_many_arguments)]
fn relayout(
    mesh: &TriMesh,
    slow: &[u32],
    offsets: Vec<u32>,
    ring: Vec<u32>,
    fan_faces: Vec<u32>,
    boundary: &mut [bool],
    non_manifold: &mut Vec<NonManifoldVertex>,
    defects: &mut Vec<Defect>,
) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let faces = mesh.faces();
    // The corners of the slow vertices, in face order (as the counting sort had them).
    let mut corners: std::collections::HashMap<u32, Vec<[u32; 3]>> =
        slow.iter().map(|&v| (v, Vec::new())).collect();
    for (f, tri) in faces.iter().enumerate() {
        for l in 0..3 {
            if let Some(c) = corners.get_mut(&tri[l]) {
                c.push([tri[(l + 1) % 3], tri[(l + 2) % 3], f as u32]);
            }
        }
    }
    let layouts: Vec<SlowVertex> = slow
        .par_iter()
        .map(|&v| analyse_vertex(v, &corners[&v]))
        .collect();
    let n = boundary.len();
    let mut new_offsets = Vec::with_capacity(n + 1);
    new_offsets.push(0u32);
    let (mut new_ring, mut new_faces) = (Vec::with_capacity(ring.len()), Vec::new());
    new_faces.reserve(fan_faces.len());
    let mut next = 0;
    for v in 0..n {
        if next < slow.len() && slow[next] as usize == v {
            let lay = &layouts[next];
            new_ring.extend_from_slice(&lay.ring);
            new_faces.extend_from_slice(&lay.faces);
            boundary[v] = lay.boundary;
            defects.extend_from_slice(&lay.defects);
            if let Some(fans) = &lay.fans {
                non_manifold.push(NonManifoldVertex {
                    vertex: v as u32,
                    fans: fans.clone(),
                    on_boundary: lay.on_boundary,
                });
            }
            next += 1;
        } else {
            let span = offsets[v] as usize..offsets[v + 1] as usize;
            new_ring.extend_from_slice(&ring[span.clone()]);
            new_faces.extend_from_slice(&fan_faces[span]);
        }
        new_offsets.push(new_ring.len() as u32);
    }
    (new_offsets, new_ring, new_faces)
}

/// What ordering a block of fans gave: the first error (strict), and the vertices left to the slow
/// path (lenient).
type BlockOutcome = (Option<(usize, Error)>, Vec<u32>);

/// What the slow path found at one vertex.
struct SlowVertex {
    ring: Vec<u32>,
    faces: Vec<u32>,
    boundary: bool,
    /// The fans, when the vertex is non-manifold.
    fans: Option<Vec<Fan>>,
    on_boundary: bool,
    defects: Vec<Defect>,
}

/// Orders every vertex's fan into its span of `ring`/`fan_faces` (its corners scattered there
/// first), in parallel blocks of vertices: per block, the first error (strict), or the vertices
/// that need the slow path.
fn order_fans(
    faces: &[[u32; 3]],
    offsets: &[u32],
    ring: &mut [u32],
    fan_faces: &mut [u32],
    boundary: &mut [bool],
    strict: bool,
) -> Vec<BlockOutcome> {
    let n = boundary.len();
    const BLOCK: usize = 4096;
    let blocks: Vec<_> = row_blocks(n, BLOCK).collect();
    let pieces = carve_by_offsets(ring, offsets, &blocks)
        .into_iter()
        .zip(carve_by_offsets(fan_faces, offsets, &blocks))
        .zip(carve(boundary, blocks.iter().map(|&(lo, hi)| hi - lo)));
    // Per block: the first error (strict), or the vertices that need the slow path.
    blocks
        .into_par_iter()
        .zip(pieces.collect::<Vec<_>>())
        .map(|((lo, hi), ((r, f), bd))| {
            let base = offsets[lo] as usize;
            let mut heap = Vec::new();
            let mut slow = Vec::new();
            for v in lo..hi {
                let span = offsets[v] as usize - base..offsets[v + 1] as usize - base;
                let corners = span.len() - usize::from(bd[v - lo]);
                let mut stack = [0u32; LANES];
                let cids: &[u32] = if corners <= LANES {
                    stack[..corners].copy_from_slice(&f[span.start..][..corners]);
                    &stack[..corners]
                } else {
                    heap.clear();
                    heap.extend_from_slice(&f[span.start..][..corners]);
                    &heap
                };
                let out = (&mut r[span.clone()], &mut f[span]);
                match order_fan(v, cids, faces, out) {
                    Ok(is_boundary) => bd[v - lo] = is_boundary,
                    Err(e) if strict => return (Some((v, e)), slow),
                    Err(_) => slow.push(v as u32),
                }
            }
            (None, slow)
        })
        .collect()
}

/// Each vertex's corners (ids `3f + l`) in face order in `fan_faces`, unordered around the
/// vertex yet, with the ring offsets, the boundary flags (from the counts) and room for the
/// ring.
fn corners_by_vertex(faces: &[[u32; 3]], n: usize) -> (Vec<u32>, Vec<bool>, Vec<u32>, Vec<u32>) {
    // Corners are named by id `3f + l` (corner `l` of face `f`), so a vertex's corners cost
    // four bytes each and their two other vertices are read from the face itself.
    //
    // Counting sort of corners by vertex. Each of a few parts takes a run of faces, counts its
    // corners per vertex, and later scatters them to its own slots of each vertex (after the
    // earlier parts'), so every face is read once per pass and face order within a vertex is
    // kept. The counting pass also sums `next − prev` over each vertex's corners: in a manifold
    // fan the neighbours are distinct, so the sum is zero exactly when the fan closes (open: it is
    // j_1 − j_n ≠ 0, also modulo 2³²), which gives the ring length (one more than the corners
    // when open) before any fan is ordered. A non-manifold vertex may be misjudged here; the
    // ordering pass rejects it.
    let parts = rayon::current_num_threads().clamp(1, 8);
    let run = faces.len().div_ceil(parts).max(1);
    let mut counts = count_corners(faces, n, run);
    let (offsets, boundary) = ring_offsets(&mut counts, n);
    let total = offsets[n] as usize;
    let ring = vec![0u32; total];
    crate::memory::advise_huge_pages(&ring);
    let mut fan_faces: Vec<u32> = vec![0u32; total];
    crate::memory::advise_huge_pages(&fan_faces);
    scatter_corners(faces, run, &mut counts, &mut fan_faces);
    drop(counts);
    (offsets, boundary, ring, fan_faces)
}

/// Per part of `run` faces and per vertex: `[count, turn]`, the vertex's corners in the part and
/// their `next − prev` summed (see [`corners_by_vertex`]).
fn count_corners(faces: &[[u32; 3]], n: usize, run: usize) -> Vec<Vec<[u32; 2]>> {
    // Per part and vertex: `[count, turn]`, side by side so one cache line serves both.
    faces
        .par_chunks(run)
        .map(|run| {
            let mut count = vec![[0u32; 2]; n];
            crate::memory::advise_huge_pages(&count);
            for &[a, b, c] in run {
                for (v, next, prev) in [(a, b, c), (b, c, a), (c, a, b)] {
                    let [c, t] = &mut count[v as usize];
                    *c += 1;
                    *t = t.wrapping_add(next).wrapping_sub(prev);
                }
            }
            count
        })
        .collect()
}

/// The ring offsets and whether each fan looks open, from the parts' counts; each part's count
/// is replaced by its first slot per vertex.
fn ring_offsets(counts: &mut [Vec<[u32; 2]>], n: usize) -> (Vec<u32>, Vec<bool>) {
    // A vertex's corners are scattered into the first slots of its own span of `fan_faces` (the ring is at least as long), and ordering a fan reads them out before
    // writing the span: no separate corner array to allocate and fault in.
    let mut offsets: Vec<u32> = Vec::with_capacity(n + 1);
    offsets.push(0u32);
    let mut boundary = vec![false; n];
    let mut acc = 0u32;
    for (v, open) in boundary.iter_mut().enumerate() {
        let mut turn = 0u32;
        let mut slot = acc;
        for count in counts.iter_mut() {
            let [c, t] = &mut count[v];
            slot += std::mem::replace(c, slot);
            turn = turn.wrapping_add(*t);
        }
        *open = turn != 0;
        acc = slot + u32::from(*open);
        offsets.push(acc);
    }
    (offsets, boundary)
}

/// Writes each corner id `3f + l` into its vertex's next slot of `fan_faces`, advancing the
/// parts' slots in `counts`.
fn scatter_corners(
    faces: &[[u32; 3]],
    run: usize,
    counts: &mut [Vec<[u32; 2]>],
    fan_faces: &mut [u32],
) {
    // SAFETY: `AtomicU32` has the size, alignment and bit validity of `u32`, and
    // `fan_faces` is borrowed uniquely for the lifetime of the view. The parts write
    // disjoint slots.
    let slots: &[AtomicU32] = unsafe { &*(fan_faces as *mut [u32] as *const [AtomicU32]) };
    faces
        .par_chunks(run)
        .zip(counts.par_iter_mut())
        .enumerate()
        .for_each(|(p, (run_faces, fill))| {
            let first_face = p * run;
            for (f, tri) in run_faces.iter().enumerate() {
                for (l, &v) in tri.iter().enumerate() {
                    let slot = &mut fill[v as usize][0];
                    slots[*slot as usize]
                        .store((3 * (first_face + f) + l) as u32, Ordering::Relaxed);
                    *slot += 1;
                }
            }
        });
}

/// The slow path at vertex `v` with corners `cs` (`[next, prev, face]`, in face order): drops
/// exact duplicates, links each corner to the next across consistent edges only, and orders the
/// fans. Edges are reported from their lower end, faces from their lowest vertex, so each defect is
/// listed once.
fn analyse_vertex(v: u32, cs: &[[u32; 3]]) -> SlowVertex {
    let mut defects = Vec::new();
    let kept = distinct_corners(v, cs, &mut defects);
    let (neighbours, bad_edges, on_boundary) = classify_edges(v, &kept, &mut defects);
    let mut fans = corner_fans(&kept);
    if bad_edges == 0 && fans.len() == 1 {
        // Manifold once the duplicates are gone: the usual layout.
        let fan = fans.pop().expect("one fan");
        let mut faces = fan.faces;
        if !fan.closed {
            faces.push(NO_VERTEX);
        }
        return SlowVertex {
            boundary: !fan.closed,
            ring: fan.ring,
            faces,
            fans: None,
            on_boundary: false,
            defects,
        };
    }
    if kept.is_empty() {
        return SlowVertex {
            ring: Vec::new(),
            faces: Vec::new(),
            boundary: true,
            fans: None,
            on_boundary: false,
            defects,
        };
    }
    defects.insert(
        0,
        Defect::NonManifoldVertex {
            vertex: v as usize,
            fans: fans.len(),
        },
    );
    // Distinct neighbours in fan order, with no faces: operators that walk fans see none here.
    let mut ring = Vec::with_capacity(neighbours.len());
    for fan in &fans {
        for &j in &fan.ring {
            if !ring.contains(&j) {
                ring.push(j);
            }
        }
    }
    SlowVertex {
        faces: vec![NO_VERTEX; ring.len()],
        ring,
        boundary: true,
        fans: Some(fans),
        on_boundary,
        defects,
    }
}

/// The corners `cs` of vertex `v` without exact duplicates, reporting duplicate and opposite
/// faces (from the face's lowest vertex).
fn distinct_corners(v: u32, cs: &[[u32; 3]], defects: &mut Vec<Defect>) -> Vec<[u32; 3]> {
    let lowest = |c: &[u32; 3]| v < c[0] && v < c[1];
    let mut kept: Vec<[u32; 3]> = Vec::with_capacity(cs.len());
    for c in cs {
        if let Some(d) = kept.iter().find(|d| d[0] == c[0] && d[1] == c[1]) {
            if lowest(c) {
                defects.push(Defect::DuplicateFace {
                    face: c[2] as usize,
                    first: d[2] as usize,
                });
            }
            continue;
        }
        if let Some(d) = kept.iter().find(|d| d[0] == c[1] && d[1] == c[0]) {
            if lowest(c) {
                defects.push(Defect::OppositeFace {
                    face: c[2] as usize,
                    first: d[2] as usize,
                });
            }
        }
        kept.push(*c);
    }
    kept
}

/// Uses of neighbour `x` as `next` and as `prev` among the corners `kept`: the edge to `x` is
/// consistent when it has one of each.
fn corner_uses(kept: &[[u32; 3]], x: u32) -> (usize, usize) {
    let as_next = kept.iter().filter(|d| d[0] == x).count();
    let as_prev = kept.iter().filter(|d| d[1] == x).count();
    (as_next, as_prev)
}

/// The distinct neighbours of `v` (sorted), how many of its edges are non-manifold or inconsistent
/// (each reported from its lower end), and whether one of its edges is a boundary edge.
fn classify_edges(v: u32, kept: &[[u32; 3]], defects: &mut Vec<Defect>) -> (Vec<u32>, usize, bool) {
    let mut neighbours: Vec<u32> = kept.iter().flat_map(|c| [c[0], c[1]]).collect();
    neighbours.sort_unstable();
    neighbours.dedup();
    let (mut bad_edges, mut on_boundary) = (0usize, false);
    for &x in &neighbours {
        let (a, b) = corner_uses(kept, x);
        if a + b == 1 {
            on_boundary = true;
        } else if a + b >= 3 {
            bad_edges += 1;
            if v < x {
                defects.push(Defect::NonManifoldEdge {
                    a: v as usize,
                    b: x as usize,
                    faces: a + b,
                });
            }
        } else if (a, b) != (1, 1) {
            bad_edges += 1;
            if v < x {
                let mut two = kept
                    .iter()
                    .filter(|d| d[0] == x || d[1] == x)
                    .map(|d| d[2] as usize);
                let (f, g) = (two.next().unwrap_or(0), two.next().unwrap_or(0));
                defects.push(Defect::InconsistentEdge {
                    a: v as usize,
                    b: x as usize,
                    faces: [f.min(g), f.max(g)],
                });
            }
        }
    }
    (neighbours, bad_edges, on_boundary)
}

/// The corners `kept` linked into fans across consistent edges: first the open fans (from the
/// corners nothing precedes), then the closed ones.
fn corner_fans(kept: &[[u32; 3]]) -> Vec<Fan> {
    // Corner k = face (v, next, prev) is followed by the corner whose `next` is its `prev`.
    let m = kept.len();
    let succ: Vec<Option<usize>> = (0..m)
        .map(|k| {
            let x = kept[k][1];
            if corner_uses(kept, x) == (1, 1) {
                kept.iter().position(|d| d[0] == x)
            } else {
                None
            }
        })
        .collect();
    let mut has_pred = vec![false; m];
    for s in succ.iter().flatten() {
        has_pred[*s] = true;
    }
    let mut seen = vec![false; m];
    let mut fans = Vec::new();
    let walk = |start: usize, seen: &mut Vec<bool>| {
        let mut fan = Fan {
            ring: Vec::new(),
            faces: Vec::new(),
            closed: false,
        };
        let mut k = start;
        loop {
            seen[k] = true;
            fan.ring.push(kept[k][0]);
            fan.faces.push(kept[k][2]);
            match succ[k] {
                Some(s) if s == start => {
                    fan.closed = true;
                    break;
                }
                Some(s) if !seen[s] => k = s,
                _ => {
                    fan.ring.push(kept[k][1]);
                    break;
                }
            }
        }
        fan
    };
    for start in 0..m {
        if !has_pred[start] && !seen[start] {
            fans.push(walk(start, &mut seen));
        }
    }
    for start in 0..m {
        if !seen[start] {
            fans.push(walk(start, &mut seen));
        }
    }
    fans
}

/// Orders the corners `cids` (ids `3f + l`) around `v` into a fan written to `(ring, fan_faces)`
/// (exactly the ring's length; [`NO_VERTEX`] as the face after an open fan's last neighbour),
/// checking manifoldness; returns whether the fan is open.
// Kept whole: the hot per-vertex step of `Topology::new`, whose stack lanes and heap fallbacks
// are borrowed across all its passes.
fn order_fan(
    v: usize,
    cids: &[u32],
    faces: &[[u32; 3]],
    (ring, fan_faces): (&mut [u32], &mut [u32]),
) -> Result<bool> {
    if cids.is_empty() {
        return Ok(true);
    }
    // The two other vertices of each corner, `(v; next, prev)`, read once from the faces.
    let n = cids.len();
    let lanes = n <= LANES;
    let (mut next_lanes, mut prev_lanes) = ([0u32; LANES], [0u32; LANES]);
    let (mut next_heap, mut prev_heap) = (Vec::new(), Vec::new());
    if !lanes {
        next_heap.resize(n, 0);
        prev_heap.resize(n, 0);
    }
    {
        let (next, prev) = if lanes {
            (&mut next_lanes[..n], &mut prev_lanes[..n])
        } else {
            (&mut next_heap[..], &mut prev_heap[..])
        };
        for ((nx, pv), &id) in next.iter_mut().zip(prev.iter_mut()).zip(cids) {
            let (f, l) = (id as usize / 3, id as usize % 3);
            let tri = faces[f];
            (*nx, *pv) = (tri[(l + 1) % 3], tri[(l + 2) % 3]);
        }
    }
    let (next, prev): (&[u32], &[u32]) = if lanes {
        (&next_lanes[..n], &prev_lanes[..n])
    } else {
        (&next_heap, &prev_heap)
    };
    let mut succ_lanes = [u32::MAX; LANES];
    let mut succ_heap = Vec::new();
    let succ: &mut [u32] = if lanes {
        &mut succ_lanes[..n]
    } else {
        succ_heap.resize(n, u32::MAX);
        &mut succ_heap
    };
    // A corner's predecessor in the fan is the corner whose `prev` is its `next`. One pass finds
    // them and flags anything unusual; only then does the slower `check_edges` run, to name the
    // fault precisely. Fans that fit the lanes compare all of them at once, as bit masks.
    let mut anomaly = false;
    let mut opens = 0usize;
    let mut start = 0;
    for k in 0..n {
        let b = next[k];
        // Two corners with the same `next` (an edge used twice one way) either claim the same
        // predecessor, caught below, or both lack one, which makes more than one open fan.
        let (unique, pred) = if lanes {
            let preds = lanes_equal(&prev_lanes, b) & ((1u32 << n) - 1);
            let pred = (preds != 0).then(|| preds.trailing_zeros() as usize);
            (preds & preds.wrapping_sub(1) == 0, pred)
        } else {
            let mut preds = (0..n).filter(|&j| prev[j] == b);
            let pred = preds.next();
            (preds.next().is_none(), pred)
        };
        anomaly |= !unique;
        match pred {
            None => {
                if opens == 0 {
                    start = k;
                }
                opens += 1;
            }
            Some(p) => {
                // (v, x, y) and (v, y, x): the same face twice, oppositely oriented.
                anomaly |= next[p] == prev[k] || succ[p] != u32::MAX;
                succ[p] = k as u32;
            }
        }
    }
    if anomaly || opens > 1 {
        let corners: Vec<[u32; 3]> = (0..n).map(|k| [next[k], prev[k], cids[k] / 3]).collect();
        check_edges(v, &corners)?;
    }
    let non_manifold = || Error::NonManifoldVertex {
        vertex: v,
        fans: opens.max(2),
    };
    if opens > 1 {
        return Err(non_manifold());
    }
    let mut at = 0usize;
    let mut k = start;
    loop {
        if at >= ring.len() {
            return Err(non_manifold());
        }
        ring[at] = next[k];
        fan_faces[at] = cids[k] / 3;
        at += 1;
        match succ[k] {
            u32::MAX => {
                // Open fan: the last neighbour closes it, with no face after it.
                if at >= ring.len() {
                    return Err(non_manifold());
                }
                ring[at] = prev[k];
                fan_faces[at] = NO_VERTEX;
                at += 1;
                break;
            }
            k2 if k2 as usize == start => break, // closed the cycle
            k2 => k = k2 as usize,
        }
        if at > n {
            break;
        }
    }
    // Faces used: `at` for a closed fan, `at − 1` for an open one.
    if at - usize::from(opens > 0) != n || at != ring.len() {
        return Err(non_manifold());
    }
    Ok(opens > 0)
}

/// Bit `j` set where `lanes[j] == x`: a comparison the compiler does a vector at a time.
#[inline]
fn lanes_equal(lanes: &[u32; LANES], x: u32) -> u32 {
    lanes
        .iter()
        .enumerate()
        .fold(0, |mask, (j, &y)| mask | (u32::from(y == x) << j))
}

/// Checks the edges at `v` for duplicates, more than two faces, or faces that disagree in orientation.
fn check_edges(v: usize, cs: &[[u32; 3]]) -> Result<()> {
    // Duplicates first: a repeated face also puts three faces on its edges, and the duplicate is
    // the more precise diagnosis. Two corners at `v` with the same other two vertices (in either
    // order) are the same face; reported once, at the face's smallest vertex.
    for (k, c) in cs.iter().enumerate() {
        if c[0] as usize > v && c[1] as usize > v {
            if let Some(d) = cs[..k]
                .iter()
                .find(|d| (d[0] == c[0] && d[1] == c[1]) || (d[0] == c[1] && d[1] == c[0]))
            {
                return Err(Error::DuplicateFace {
                    face: c[2] as usize,
                    first: d[2] as usize,
                });
            }
        }
    }
    for c in cs {
        let f = c[2] as usize;
        let b = c[0];
        let as_next = cs.iter().filter(|d| d[0] == b).count();
        let as_prev = cs.iter().filter(|d| d[1] == b).count();
        if as_next + as_prev > 2 {
            let (a, b) = (v.min(b as usize), v.max(b as usize));
            return Err(Error::NonManifoldEdge { a, b });
        }
        if as_next == 2 {
            let other = cs.iter().find(|d| d[0] == b).map_or(f, |d| d[2] as usize);
            let (first, second) = if other == f {
                let later = cs
                    .iter()
                    .filter(|d| d[0] == b)
                    .map(|d| d[2] as usize)
                    .max()
                    .unwrap_or(f);
                (f.min(later), f.max(later))
            } else {
                (other.min(f), other.max(f))
            };
            return Err(Error::InconsistentOrientation {
                a: v,
                b: b as usize,
                other: first,
                face: second,
            });
        }
    }
    Ok(())
}
