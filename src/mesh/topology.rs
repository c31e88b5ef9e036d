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
//! read off the ordered rings on first use (only Δᴰ asks for them), and the two-ring pattern
//! ([`super::two_ring`]) at the second assembly of Δᴬ or Δᴸ.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::OnceLock;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::mesh::two_ring::TwoRing;
use crate::mesh::TriMesh;

/// Fans with at most this many corners are ordered in stack buffers, with their corners compared
/// as whole arrays.
const LANES: usize = 16;

/// Marks "no vertex" (or "no face") in the `u32` arrays: the vertex across a boundary edge, the
/// closing face of an open fan.
pub const NO_VERTEX: u32 = u32::MAX;

/// One-rings, opposite vertices, boundary flags and loops of a [`TriMesh`].
#[derive(Debug, Clone)]
pub struct Topology {
    offsets: Vec<u32>,
    ring: Vec<u32>,
    /// Built on first use by [`Topology::opposite`]: of all the operators only Δᴰ needs it, and
    /// building it with the rest would cost a fifth more.
    opposite: OnceLock<Vec<u32>>,
    /// Built on the second use by [`Topology::two_ring_on_reuse`], for Δᴬ and Δᴸ only; `used`
    /// records the first.
    two_ring: OnceLock<Option<TwoRing>>,
    two_ring_used: OnceLock<()>,
    fan_faces: Vec<u32>,
    boundary: Vec<bool>,
    boundary_loops: Vec<Vec<u32>>,
    isolated: Vec<u32>,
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
        // Per part and vertex: `[count, turn]`, side by side so one cache line serves both.
        let mut counts: Vec<Vec<[u32; 2]>> = faces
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
            .collect();
        // The ring offsets, whether each fan looks open, and each part's first slot per vertex in
        // place of its count. A vertex's corners are scattered into the first slots of its own span
        // of `fan_faces` (the ring is at least as long), and ordering a fan reads them out before
        // writing the span: no separate corner array to allocate and fault in.
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut boundary = vec![false; n];
        let mut acc = 0u32;
        for (v, open) in boundary.iter_mut().enumerate() {
            let mut turn = 0u32;
            let mut slot = acc;
            for count in &mut counts {
                let [c, t] = &mut count[v];
                slot += std::mem::replace(c, slot);
                turn = turn.wrapping_add(*t);
            }
            *open = turn != 0;
            acc = slot + u32::from(*open);
            offsets.push(acc);
        }
        let total = acc as usize;
        let mut ring = vec![0u32; total];
        crate::memory::advise_huge_pages(&ring);
        let mut fan_faces = vec![0u32; total];
        crate::memory::advise_huge_pages(&fan_faces);
        {
            // SAFETY: `AtomicU32` has the size, alignment and bit validity of `u32`, and
            // `fan_faces` is borrowed uniquely for the lifetime of the view. The parts write
            // disjoint slots.
            let slots: &[AtomicU32] =
                unsafe { &*(fan_faces.as_mut_slice() as *mut [u32] as *const [AtomicU32]) };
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
        drop(counts);

        const BLOCK: usize = 4096;
        let mut pieces = Vec::with_capacity(n.div_ceil(BLOCK));
        {
            let (mut r_rest, mut f_rest, mut b_rest) =
                (&mut ring[..], &mut fan_faces[..], &mut boundary[..]);
            for lo in (0..n).step_by(BLOCK) {
                let hi = (lo + BLOCK).min(n);
                let len = (offsets[hi] - offsets[lo]) as usize;
                let (r, rr) = std::mem::take(&mut r_rest).split_at_mut(len);
                let (f, fr) = std::mem::take(&mut f_rest).split_at_mut(len);
                let (bd, br) = std::mem::take(&mut b_rest).split_at_mut(hi - lo);
                (r_rest, f_rest, b_rest) = (rr, fr, br);
                pieces.push((lo, hi, r, f, bd));
            }
        }
        let first_error = pieces
            .into_par_iter()
            .filter_map(|(lo, hi, r, f, bd)| {
                let base = offsets[lo] as usize;
                let mut heap = Vec::new();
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
                        Err(e) => return Some((v, e)),
                    }
                }
                None
            })
            .min_by_key(|(v, _)| *v);
        if let Some((_, e)) = first_error {
            return Err(e);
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
            two_ring: OnceLock::new(),
            two_ring_used: OnceLock::new(),
            fan_faces,
            boundary,
            boundary_loops: Vec::new(),
            isolated,
        };
        if topology.boundary.par_iter().any(|&b| b) {
            topology.boundary_loops = topology.trace_boundary_loops();
        }
        Ok(topology)
    }

    /// Memory held, in bytes, including what was built on first use ([`Topology::opposite`], and
    /// the two-ring pattern Δᴬ and Δᴸ build at their second assembly on this topology, about
    /// 160 bytes a vertex on common meshes).
    pub fn heap_bytes(&self) -> usize {
        let u32s = self.offsets.len()
            + self.ring.len()
            + self.fan_faces.len()
            + self.isolated.len()
            + self.boundary_loops.iter().map(Vec::len).sum::<usize>()
            + self.opposite.get().map_or(0, Vec::len);
        u32s * 4
            + self.boundary.len()
            + self
                .two_ring
                .get()
                .and_then(Option::as_ref)
                .map_or(0, TwoRing::heap_bytes)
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

    /// Every vertex's two-ring pattern ([`TwoRing`]) from the second call on, which builds it (in
    /// parallel); `None` on the first call, and when some two-ring ball is too large for it.
    ///
    /// Building it costs about two thirds of a first assembly of Δᴬ and saves over a quarter of
    /// every later one, so a topology assembled on once never pays for it.
    pub(crate) fn two_ring_on_reuse(&self) -> Option<&TwoRing> {
        if self.two_ring.get().is_none() && self.two_ring_used.set(()).is_ok() {
            return None;
        }
        self.two_ring.get_or_init(|| TwoRing::new(self)).as_ref()
    }

    /// The vertex across each ring edge, for all vertices. Face `(i, a, b)` is `(a, b, i)` in
    /// `a`'s fan, so `b` is followed by `i` in `a`'s ring; the face on the other side of `[a, b]`
    /// is `(a, p', b)`, so `p'` is the neighbour before `b` there (none when `b` opens `a`'s fan).
    fn opposite_vertices(&self) -> Vec<u32> {
        let mut opposite = vec![0u32; self.ring.len()];
        crate::memory::advise_huge_pages(&opposite);
        let mut rest = &mut opposite[..];
        let mut pieces = Vec::new();
        const BLOCK: usize = 4096;
        for lo in (0..self.vertex_count()).step_by(BLOCK) {
            let hi = (lo + BLOCK).min(self.vertex_count());
            let len = (self.offsets[hi] - self.offsets[lo]) as usize;
            let (piece, r) = std::mem::take(&mut rest).split_at_mut(len);
            rest = r;
            pieces.push((lo, hi, piece));
        }
        pieces.into_par_iter().for_each(|(lo, hi, piece)| {
            let base = self.offsets[lo] as usize;
            for i in lo..hi {
                let (ring, faces) = (self.one_ring(i), self.fan_faces(i));
                let out = &mut piece[self.offsets[i] as usize - base..][..ring.len()];
                for k in 0..ring.len() {
                    out[k] = if faces[k] == NO_VERTEX {
                        NO_VERTEX
                    } else {
                        let (a, b) = (ring[k] as usize, ring[(k + 1) % ring.len()]);
                        let ring_a = self.one_ring(a);
                        match ring_a.iter().position(|&x| x == b) {
                            Some(0) if self.boundary[a] => NO_VERTEX,
                            Some(0) => ring_a[ring_a.len() - 1],
                            Some(m) => ring_a[m - 1],
                            None => unreachable!("a manifold fan holds its faces' vertices"),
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

/// Orders the corners `cids` (ids `3f + l`) around `v` into a fan written to `(ring, fan_faces)`
/// (exactly the ring's length; [`NO_VERTEX`] as the face after an open fan's last neighbour),
/// checking manifoldness; returns whether the fan is open.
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
