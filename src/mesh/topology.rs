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
//! then ordered and checked independently, in parallel.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::mesh::TriMesh;

/// Marks "no vertex" (or "no face") in the `u32` arrays: the vertex across a boundary edge, the
/// closing face of an open fan.
pub const NO_VERTEX: u32 = u32::MAX;

/// One-rings, opposite vertices, boundary flags and loops of a [`TriMesh`].
#[derive(Debug, Clone)]
pub struct Topology {
    offsets: Vec<u32>,
    ring: Vec<u32>,
    opposite: Vec<u32>,
    fan_faces: Vec<u32>,
    boundary: Vec<bool>,
    boundary_loops: Vec<Vec<u32>>,
    isolated: Vec<u32>,
}

/// Per-vertex result of ordering the fan, before compaction into the shared arrays.
struct Block {
    lens: Vec<u32>,
    ring: Vec<u32>,
    opposite: Vec<u32>,
    fan_faces: Vec<u32>,
    boundary: Vec<bool>,
    error: Option<(usize, Error)>,
}

impl Topology {
    /// Builds the connectivity of `mesh`.
    ///
    /// # Errors
    /// [`Error::DuplicateFace`], [`Error::NonManifoldEdge`], [`Error::InconsistentOrientation`],
    /// [`Error::NonManifoldVertex`] — the one at the lowest vertex index when there are several.
    /// Isolated vertices are not errors: they get an empty ring and are listed by [`Topology::isolated`].
    pub fn new(mesh: &TriMesh) -> Result<Self> {
        let n = mesh.vertex_count();
        let faces = mesh.faces();
        // Counting sort of corners by vertex: corner (a; b, c, face) for face (a, b, c) and rotations.
        let mut corner_offsets = vec![0u32; n + 1];
        for tri in faces {
            for &v in tri {
                corner_offsets[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            corner_offsets[i + 1] += corner_offsets[i];
        }
        let mut fill = corner_offsets.clone();
        let mut corners = vec![[0u32; 3]; faces.len() * 3];
        for (f, &[a, b, c]) in faces.iter().enumerate() {
            let f = f as u32;
            for (v, next, prev) in [(a, b, c), (b, c, a), (c, a, b)] {
                let slot = &mut fill[v as usize];
                corners[*slot as usize] = [next, prev, f];
                *slot += 1;
            }
        }
        drop(fill);
        let corners_of =
            |v: usize| &corners[corner_offsets[v] as usize..corner_offsets[v + 1] as usize];

        const BLOCK: usize = 4096;
        let blocks: Vec<Block> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let range = b * BLOCK..((b + 1) * BLOCK).min(n);
                let mut block = Block {
                    lens: Vec::with_capacity(range.len()),
                    ring: Vec::new(),
                    opposite: Vec::new(),
                    fan_faces: Vec::new(),
                    boundary: Vec::with_capacity(range.len()),
                    error: None,
                };
                for v in range {
                    match order_fan(v, faces, &corners_of, &mut block) {
                        Ok(()) => {}
                        Err(e) => {
                            block.error = Some((v, e));
                            break;
                        }
                    }
                }
                block
            })
            .collect();

        if let Some((_, e)) = blocks
            .iter()
            .filter_map(|b| b.error.as_ref())
            .min_by_key(|(v, _)| *v)
        {
            return Err(e.clone());
        }
        let total: usize = blocks.iter().map(|b| b.ring.len()).sum();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut ring = Vec::with_capacity(total);
        let mut opposite = Vec::with_capacity(total);
        let mut fan_faces = Vec::with_capacity(total);
        let mut boundary = Vec::with_capacity(n);
        let mut acc = 0u32;
        for b in blocks {
            for len in b.lens {
                acc += len;
                offsets.push(acc);
            }
            ring.extend_from_slice(&b.ring);
            opposite.extend_from_slice(&b.opposite);
            fan_faces.extend_from_slice(&b.fan_faces);
            boundary.extend_from_slice(&b.boundary);
        }
        let isolated = (0..n)
            .filter(|&v| offsets[v] == offsets[v + 1])
            .map(|v| v as u32)
            .collect();
        let mut topology = Self {
            offsets,
            ring,
            opposite,
            fan_faces,
            boundary,
            boundary_loops: Vec::new(),
            isolated,
        };
        topology.boundary_loops = topology.trace_boundary_loops();
        Ok(topology)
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
    pub fn opposite(&self, i: usize) -> &[u32] {
        &self.opposite[self.span(i)]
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

/// Orders the corners around `v` into a fan, checks manifoldness, and appends the results to `block`.
fn order_fan<'a>(
    v: usize,
    faces: &[[u32; 3]],
    corners_of: &impl Fn(usize) -> &'a [[u32; 3]],
    block: &mut Block,
) -> Result<()> {
    let cs = corners_of(v);
    if cs.is_empty() {
        block.lens.push(0);
        block.boundary.push(true);
        return Ok(());
    }
    check_edges(v, faces, cs)?;
    // A fan starts at a corner whose `next` is no corner's `prev`: there the fan is open.
    let open_starts: Vec<usize> = (0..cs.len())
        .filter(|&k| !cs.iter().any(|c| c[1] == cs[k][0]))
        .collect();
    let is_boundary = !open_starts.is_empty();
    let start = open_starts.first().copied().unwrap_or(0);
    let base = block.ring.len();
    let mut used = 0usize;
    let mut k = start;
    loop {
        let [next, prev, face] = cs[k];
        block.ring.push(next);
        block.fan_faces.push(face);
        block.opposite.push(opposite_across(next, prev, corners_of));
        used += 1;
        match cs.iter().position(|c| c[0] == prev) {
            Some(k2) if k2 != start => k = k2,
            Some(_) => break, // closed the cycle
            None => {
                // Open fan: the last neighbour closes it, with no face after it.
                block.ring.push(prev);
                block.fan_faces.push(crate::mesh::NO_VERTEX);
                block.opposite.push(crate::mesh::NO_VERTEX);
                break;
            }
        }
        if used > cs.len() {
            break;
        }
    }
    if used != cs.len() || open_starts.len() > 1 {
        let fans = open_starts.len().max(2);
        return Err(Error::NonManifoldVertex { vertex: v, fans });
    }
    block.lens.push((block.ring.len() - base) as u32);
    block.boundary.push(is_boundary);
    Ok(())
}

/// The vertex across edge `[a, b]` from the fan face `(i, a, b)`: the third vertex of the face
/// that traverses `b → a`, found among `a`'s corners as the one whose `prev` is `b`.
fn opposite_across<'a>(a: u32, b: u32, corners_of: &impl Fn(usize) -> &'a [[u32; 3]]) -> u32 {
    corners_of(a as usize)
        .iter()
        .find(|c| c[1] == b)
        .map_or(crate::mesh::NO_VERTEX, |c| c[0])
}

/// Checks the edges at `v` for duplicates, more than two faces, or faces that disagree in orientation.
fn check_edges(v: usize, faces: &[[u32; 3]], cs: &[[u32; 3]]) -> Result<()> {
    // Duplicates first: a repeated face also puts three faces on its edges, and the duplicate is
    // the more precise diagnosis. Reported once, at the face's smallest vertex.
    for (k, c) in cs.iter().enumerate() {
        let f = c[2] as usize;
        if faces[f].iter().all(|&w| w as usize >= v) {
            let key = sorted3(faces[f]);
            if let Some(first) = cs[..k]
                .iter()
                .map(|d| d[2] as usize)
                .find(|&g| sorted3(faces[g]) == key)
            {
                return Err(Error::DuplicateFace { face: f, first });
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

fn sorted3(mut t: [u32; 3]) -> [u32; 3] {
    t.sort_unstable();
    t
}
