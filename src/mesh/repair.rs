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
use crate::mesh::{Topology, TriMesh};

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
    // Every edge with its face and direction: key (lo, hi), `forward` when the face goes lo → hi.
    let mut edges: Vec<(u64, u32, bool)> = faces
        .par_iter()
        .enumerate()
        .flat_map_iter(|(f, t)| {
            (0..3).map(move |l| {
                let (a, b) = (t[l], t[(l + 1) % 3]);
                let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
                (key, f as u32, a < b)
            })
        })
        .collect();
    edges.par_sort_unstable_by_key(|e| (e.0, e.1));
    // Across each manifold edge: (face, other face, whether they traverse it the same way).
    let mut adjacency: Vec<Vec<(u32, bool)>> = vec![Vec::new(); f_count];
    let mut on_boundary = vec![false; f_count];
    let mut k = 0;
    while k < edges.len() {
        let mut e = k + 1;
        while e < edges.len() && edges[e].0 == edges[k].0 {
            e += 1;
        }
        match e - k {
            1 => on_boundary[edges[k].1 as usize] = true,
            2 => {
                let ((_, f, df), (_, g, dg)) = (edges[k], edges[k + 1]);
                if f != g {
                    adjacency[f as usize].push((g, df == dg));
                    adjacency[g as usize].push((f, df == dg));
                }
            }
            _ => {}
        }
        k = e;
    }
    let mut report = OrientReport::default();
    let mut flip = vec![false; f_count];
    let mut component = vec![u32::MAX; f_count];
    let mut queue = std::collections::VecDeque::new();
    let mut members = Vec::new();
    for start in 0..f_count {
        if component[start] != u32::MAX {
            continue;
        }
        let id = report.components as u32;
        report.components += 1;
        component[start] = id;
        queue.push_back(start);
        members.clear();
        let (mut orientable, mut closed) = (true, true);
        while let Some(f) = queue.pop_front() {
            members.push(f);
            // Closed: every edge has exactly two faces (none on the boundary, none non-manifold).
            closed &= !on_boundary[f] && adjacency[f].len() == 3;
            for &(g, same) in &adjacency[f] {
                let g = g as usize;
                // Traversing the edge the same way means one of the two must turn.
                let want = flip[f] ^ same;
                if component[g] == u32::MAX {
                    component[g] = id;
                    flip[g] = want;
                    queue.push_back(g);
                } else if flip[g] != want {
                    orientable = false;
                }
            }
        }
        if !orientable {
            report.non_orientable.push(start);
            for &f in &members {
                flip[f] = false;
            }
            continue;
        }
        let turn_all = if closed {
            report.closed_components += 1;
            let pos = mesh.positions();
            let volume: f64 = members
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
                .sum();
            volume < 0.0
        } else {
            2 * members.iter().filter(|&&f| flip[f]).count() > members.len()
        };
        if turn_all {
            for &f in &members {
                flip[f] = !flip[f];
            }
        }
    }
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
