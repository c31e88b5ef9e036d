//! Explicit, reported repairs of a triangle soup: consistent orientation, one vertex copy per fan at
//! non-manifold vertices, and merging of exactly coincident vertices.
//!
//! None of them is needed for a computation ([`Topology::new`] accepts any soup), but each makes
//! more vertices valid: a fan broken by a flipped face, or a vertex shared by two surfaces, is
//! flagged by the fan-based operators, and a soup whose triangles share no vertices (STL style) has
//! no one-rings at all. Every function returns what it did, and the maps from new to old vertices,
//! so results can be written back to the input's vertices.

use rayon::prelude::*;

use crate::error::Result;
use crate::mesh::{edge_key, equal_runs, Topology, TriMesh};

/// What [`orient`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct OrientReport {
    /// Connected components (faces joined across edges with exactly two faces).
    pub components: usize,
    /// Components with no boundary edge, whose orientation was chosen by the sign of their volume.
    pub closed_components: usize,
    /// The faces whose orientation was reversed, in increasing order.
    pub flipped_faces: Vec<usize>,
    /// For each component that cannot be oriented (a Möbius strip), its lowest face; such a
    /// component is left as it was.
    pub non_orientable: Vec<usize>,
}

/// Orients each connected component consistently.
///
/// Components are the classes of faces joined across *manifold* edges (exactly two faces); a walk
/// breadth-first from each component's lowest face makes each neighbour traverse the shared edge
/// opposite to its predecessor. A component without boundary edges is then turned outward, by the
/// sign of its enclosed volume; an open one (or one with a non-manifold edge) keeps the orientation most of its faces had. A component
/// where the walk meets itself with the wrong orientation is not orientable: it is reported and left
/// as it was.
///
/// # Cost
/// O(F log F): the edges are sorted once.
pub fn orient(mesh: &TriMesh) -> (TriMesh, OrientReport) {
    let faces = mesh.faces();
    let f_count = faces.len();
    let (adjacency, on_boundary) = manifold_adjacency(faces);
    let mut walk = OrientationWalk {
        adjacency,
        on_boundary,
        flip: vec![false; f_count],
        component: vec![u32::MAX; f_count],
        queue: std::collections::VecDeque::new(),
        members: Vec::new(),
    };
    let mut report = OrientReport::default();
    for start in 0..f_count {
        if walk.component[start] != u32::MAX {
            continue;
        }
        let id = report.components as u32;
        report.components += 1;
        let (orientable, closed) = walk.visit_component(start, id);
        if !orientable {
            report.non_orientable.push(start);
            for &f in &walk.members {
                walk.flip[f] = false;
            }
            continue;
        }
        let turn_all = if closed {
            report.closed_components += 1;
            signed_volume(mesh, &walk.members, &walk.flip) < 0.0
        } else {
            2 * walk.members.iter().filter(|&&f| walk.flip[f]).count() > walk.members.len()
        };
        if turn_all {
            for &f in &walk.members {
                walk.flip[f] = !walk.flip[f];
            }
        }
    }
    let flip = walk.flip;
    let new_faces: Vec<[u32; 3]> = faces
        .iter()
        .zip(&flip)
        .map(|(&[a, b, c], &t)| if t { [a, c, b] } else { [a, b, c] })
        .collect();
    report.flipped_faces = (0..f_count).filter(|&f| flip[f]).collect();
    let oriented = TriMesh::new(mesh.positions().to_vec(), new_faces)
        .expect("reordering a face's corners keeps a valid mesh");
    (oriented, report)
}

/// Across each manifold edge, for each face: (other face, whether the two traverse it the same
/// way); and which faces have a boundary edge.
fn manifold_adjacency(faces: &[[u32; 3]]) -> (Vec<Vec<(u32, bool)>>, Vec<bool>) {
    let f_count = faces.len();
    // Every edge with its face and direction: key (lo, hi), `forward` when the face goes lo → hi.
    let mut edges: Vec<(u64, u32, bool)> = faces
        .par_iter()
        .enumerate()
        .flat_map_iter(|(f, t)| {
            (0..3).map(move |l| {
                let (a, b) = (t[l], t[(l + 1) % 3]);
                (edge_key(a, b), f as u32, a < b)
            })
        })
        .collect();
    edges.par_sort_unstable_by_key(|e| (e.0, e.1));
    let mut adjacency: Vec<Vec<(u32, bool)>> = vec![Vec::new(); f_count];
    let mut on_boundary = vec![false; f_count];
    for run in equal_runs(&edges, |e| e.0) {
        match edges[run] {
            [(_, f, _)] => on_boundary[f as usize] = true,
            [(_, f, df), (_, g, dg)] if f != g => {
                adjacency[f as usize].push((g, df == dg));
                adjacency[g as usize].push((f, df == dg));
            }
            _ => {}
        }
    }
    (adjacency, on_boundary)
}

/// The breadth-first walk of [`orient`]: per face, its component and whether it turns.
struct OrientationWalk {
    adjacency: Vec<Vec<(u32, bool)>>,
    on_boundary: Vec<bool>,
    flip: Vec<bool>,
    component: Vec<u32>,
    queue: std::collections::VecDeque<usize>,
    /// The faces of the component last visited.
    members: Vec<usize>,
}

impl OrientationWalk {
    /// Walks the component of `start`, labelling it `id` and choosing each face's turn relative to
    /// `start`; returns (orientable, closed).
    fn visit_component(&mut self, start: usize, id: u32) -> (bool, bool) {
        self.component[start] = id;
        self.queue.push_back(start);
        self.members.clear();
        let (mut orientable, mut closed) = (true, true);
        while let Some(f) = self.queue.pop_front() {
            self.members.push(f);
            // Closed: every edge has exactly two faces (none on the boundary, none non-manifold).
            closed &= !self.on_boundary[f] && self.adjacency[f].len() == 3;
            for &(g, same) in &self.adjacency[f] {
                let g = g as usize;
                // Traversing the edge the same way means one of the two must turn.
                let want = self.flip[f] ^ same;
                if self.component[g] == u32::MAX {
                    self.component[g] = id;
                    self.flip[g] = want;
                    self.queue.push_back(g);
                } else if self.flip[g] != want {
                    orientable = false;
                }
            }
        }
        (orientable, closed)
    }
}

/// Six times the volume enclosed by `members`, each face turned where `flip` says.
fn signed_volume(mesh: &TriMesh, members: &[usize], flip: &[bool]) -> f64 {
    let (faces, pos) = (mesh.faces(), mesh.positions());
    members
        .iter()
        .map(|&f| {
            let [a, b, c] = faces[f].map(|v| pos[v as usize]);
            let v = crate::geometry::dot(a, crate::geometry::cross(b, c));
            if flip[f] {
                -v
            } else {
                v
            }
        })
        .sum()
}

/// What [`split_non_manifold`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SplitReport {
    /// The non-manifold vertices that were split.
    pub split_vertices: Vec<usize>,
    /// For each vertex of the new mesh, the vertex of the input it copies (the identity on the
    /// input's vertices, which keep their indices; copies are appended).
    pub copy_of: Vec<u32>,
    /// Exact duplicate faces left out.
    pub dropped_faces: Vec<usize>,
}

/// Splits every non-manifold vertex into one vertex per fan: its first fan keeps the vertex, each
/// other fan gets a copy appended at the end. Exact duplicate faces are left out. Faces keep their
/// order, so every manifold vertex keeps its one-ring exactly.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s, for a topology of another mesh; the new mesh goes through
/// [`TriMesh::new`]'s checks.
pub fn split_non_manifold(mesh: &TriMesh, topology: &Topology) -> Result<(TriMesh, SplitReport)> {
    topology.check_belongs_to(mesh)?;
    let mut positions = mesh.positions().to_vec();
    let mut faces = mesh.faces().to_vec();
    let mut report = SplitReport {
        copy_of: (0..mesh.vertex_count() as u32).collect(),
        dropped_faces: topology.dropped_faces(),
        ..Default::default()
    };
    for v in topology.non_manifold_vertices() {
        report.split_vertices.push(v);
        for fan in topology.fans(v).unwrap_or_default().iter().skip(1) {
            let copy = positions.len() as u32;
            positions.push(positions[v]);
            report.copy_of.push(v as u32);
            for &f in &fan.faces {
                for corner in &mut faces[f as usize] {
                    if *corner == v as u32 {
                        *corner = copy;
                    }
                }
            }
        }
    }
    if !report.dropped_faces.is_empty() {
        let mut keep = vec![true; faces.len()];
        for &f in &report.dropped_faces {
            keep[f] = false;
        }
        faces = faces
            .into_iter()
            .zip(keep)
            .filter_map(|(t, k)| k.then_some(t))
            .collect();
    }
    Ok((TriMesh::new(positions, faces)?, report))
}

/// What [`merge_coincident_vertices`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MergeReport {
    /// For each vertex of the input, its vertex in the new mesh.
    pub new_index: Vec<u32>,
    /// How many vertices were merged into an earlier one.
    pub merged: usize,
    /// Faces left out because two of their corners became one vertex.
    pub collapsed_faces: Vec<usize>,
}

/// Merges vertices with exactly equal coordinates (bit for bit, with −0 equal to +0), keeping the
/// first of each class in input order; faces that lose a corner are left out.
///
/// # Errors
/// [`crate::Error::EmptyMesh`] when every face collapses.
pub fn merge_coincident_vertices(mesh: &TriMesh) -> Result<(TriMesh, MergeReport)> {
    let key = |p: &[f64; 3]| p.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
    let mut first: std::collections::HashMap<[u64; 3], u32> = Default::default();
    let mut positions = Vec::new();
    let mut report = MergeReport::default();
    for p in mesh.positions() {
        let next = positions.len() as u32;
        let id = *first.entry(key(p)).or_insert(next);
        if id == next {
            positions.push(*p);
        } else {
            report.merged += 1;
        }
        report.new_index.push(id);
    }
    let mut faces = Vec::with_capacity(mesh.face_count());
    for (f, t) in mesh.faces().iter().enumerate() {
        let [a, b, c] = t.map(|v| report.new_index[v as usize]);
        if a == b || b == c || a == c {
            report.collapsed_faces.push(f);
        } else {
            faces.push([a, b, c]);
        }
    }
    Ok((TriMesh::new(positions, faces)?, report))
}

/// Leaves out every face that repeats an earlier one with the same cyclic order of vertices
/// (what [`Topology::new`] leaves out of its fans); returns the new mesh and the faces left out.
/// Faces repeating another with the opposite orientation are kept.
///
/// # Errors
/// None in practice (the first of each class is kept).
pub fn drop_duplicate_faces(mesh: &TriMesh) -> Result<(TriMesh, Vec<usize>)> {
    let canonical = |[a, b, c]: [u32; 3]| {
        if a < b && a < c {
            [a, b, c]
        } else if b < c {
            [b, c, a]
        } else {
            [c, a, b]
        }
    };
    let mut seen: std::collections::HashSet<[u32; 3]> = Default::default();
    let mut dropped = Vec::new();
    let mut faces = Vec::with_capacity(mesh.face_count());
    for (f, &t) in mesh.faces().iter().enumerate() {
        if seen.insert(canonical(t)) {
            faces.push(t);
        } else {
            dropped.push(f);
        }
    }
    if dropped.is_empty() {
        return Ok((mesh.clone(), dropped));
    }
    Ok((TriMesh::new(mesh.positions().to_vec(), faces)?, dropped))
}
