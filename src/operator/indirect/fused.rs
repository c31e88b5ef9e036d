//! The fused assembly of Δᴬ and Δᴸ: each block of rows computes the gradients it needs once and
//! writes its rows straight from them, merged and sorted, or on the caller's two-ring pattern.
// Fans are cyclic (k and k + 1 index the ring together), and `!(x > t)` is the comparison that
// also rejects NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use std::cell::RefCell;
use std::sync::Arc;

use rayon::prelude::*;

use super::degenerate_faces;
use super::pattern::{Positions, TwoRing};
use crate::error::Result;
use crate::geometry::{add, scale};
use crate::mesh::{Topology, TriMesh};
use crate::operator::gradient::{
    averaged_fan, gradient_row_with, loop_row_and_normals, ring_status_with, GradientRule,
};
use crate::operator::support::support_too_large;
use crate::operator::{Operator, Scheme, VertexStatus};
use crate::sparse::{all_finite, BoundedRows, Ranker, RowSlots, Slots};

/// What every step of [`compose_fused`] reads: the mesh, its topology, which gradient (∇ᴬ when
/// `averaged`, else ∇ᴸ) and each face's degeneracy.
#[derive(Clone, Copy)]
struct Input<'a> {
    mesh: &'a TriMesh,
    topology: &'a Topology,
    averaged: bool,
    degenerate: &'a [bool],
}

/// Per-thread state of [`compose_fused`]: the block's gradients and the row being merged.
#[derive(Default)]
struct Fused {
    block: Block,
    merge: Merge,
}

/// The gradients of a block's vertices `lo..hi`, with the edge normals and doubled area of their
/// fans, and the gradients of halo vertices (outside the block, neighbours of its rows), computed on
/// first use.
#[derive(Default)]
struct Block {
    lo: usize,
    hi: usize,
    /// `ring_offsets[lo]`: block vertex `j`'s gradient weights start at
    /// `ring_offsets[j] − base + (j − lo)` for ∇ᴬ (one per neighbour, then the centre) and at
    /// `ring_offsets[j] − base` for ∇ᴸ; its edge normals at `ring_offsets[j] − base`.
    base: usize,
    /// Gradient status and doubled fan area of each block vertex, and why its own row is empty
    /// ([`ring_status_with`]; `None` when it is not known to be).
    status: Vec<VertexStatus>,
    fan: Vec<Option<VertexStatus>>,
    area2: Vec<f64>,
    normals: Vec<[f64; 3]>,
    /// The block's gradient weights, then the halo's.
    weights: Vec<[f64; 3]>,
    /// Halo vertex → index into `halo`/`halo_at`/`halo_status` (`u32::MAX` when not cached;
    /// reset after each block).
    gslot: Vec<u32>,
    halo: Vec<u32>,
    halo_at: Vec<u32>,
    halo_status: Vec<VertexStatus>,
}

impl Block {
    /// The edge normals of block vertex `i`'s fan (its `m` neighbours, from `ring_start` in the
    /// ring array) and the reciprocal of its doubled area.
    #[inline(always)]
    fn fan_normals(&self, ring_start: usize, m: usize, i: usize) -> (&[[f64; 3]], f64) {
        let r0 = ring_start - self.base;
        (&self.normals[r0..r0 + m], 1.0 / self.area2[i - self.lo])
    }
}

/// The row being merged.
#[derive(Default)]
struct Merge {
    /// Per neighbour of the row: where its weights start in `Block::weights`, and its one-ring's
    /// range in the topology's ring array.
    spans: Vec<(u32, u32, u32)>,
    /// Column → slot in `acc_cols`/`acc_vals` (`u32::MAX` when absent; reset after each row).
    cslot: Vec<u32>,
    /// Columns and values, the first `acc_len` of them (the arrays only grow).
    acc_cols: Vec<u32>,
    acc_vals: Vec<f64>,
    acc_len: usize,
    /// Sorts the merged row into place.
    ranker: Ranker,
}

thread_local! {
    static FUSED: RefCell<Fused> = RefCell::new(Fused::default());
}

/// Δᴬ (`averaged`) or Δᴸ without the gradient matrix: each block of rows first computes the
/// gradients of its own vertices, with their fans' edge normals (for ∇ᴬ in the same pass over the
/// faces), then writes its two-ring rows, computing the gradients of halo neighbours outside the
/// block on first use (adjacent blocks compute them again). The arithmetic is the same as composing
/// with the assembled gradient, entry for entry and in the same order, so the result equals
/// `divergence_of(gradient)`, which would write and re-read a `3N × N` matrix larger than the
/// result.
///
/// Without a pattern each row is merged and sorted ([`compose_merged`]); on the caller's two-ring
/// pattern each weighted gradient is only added at the position it gives ([`compose_on_pattern`]).
pub(super) fn compose_fused(
    mesh: &TriMesh,
    topology: &Topology,
    averaged: bool,
    scheme: Scheme,
    pattern: Option<&TwoRing>,
) -> Result<Operator> {
    let degenerate = degenerate_faces(mesh);
    let input = Input {
        mesh,
        topology,
        averaged,
        degenerate: &degenerate,
    };
    match pattern {
        Some(pattern) => compose_on_pattern(input, scheme, pattern),
        None => {
            let tight = |i: usize| two_ball_bound(topology, i);
            match compose_merged(input, scheme, tight)? {
                Some(op) => Ok(op),
                // Every gradient entry of every neighbour: a bound no merged row exceeds.
                None => {
                    let c = usize::from(averaged);
                    let safe = |i: usize| {
                        let ring = topology.one_ring(i);
                        ring.iter()
                            .map(|&j| topology.valence(j as usize) + c)
                            .sum::<usize>()
                    };
                    let op = compose_merged(input, scheme, safe)?;
                    Ok(op.expect("no merged row is longer than its neighbours' gradients"))
                }
            }
        }
    }
}

/// [`compose_fused`] row by row: each row merged, then sorted into place. Rows go straight into
/// the final arrays, at offsets from `bound`; shorter rows are moved up afterwards. `None` when a
/// row is longer than its bound ([`two_ball_bound`] is exact on common meshes, and too small only
/// on tiny closed meshes such as the octahedron).
fn compose_merged<B>(input: Input<'_>, scheme: Scheme, bound: B) -> Result<Option<Operator>>
where
    B: Fn(usize) -> usize + Sync,
{
    const BLOCK: usize = 8192;
    let n = input.mesh.vertex_count();
    let mut rows = BoundedRows::with_bounds(n, bound)?;
    let (starts, blocks) = rows.blocks(BLOCK);
    let (exact, overflow) = blocks
        .into_par_iter()
        .map(|slots| {
            FUSED.with(|cell| {
                let Fused { block, merge } = &mut *cell.borrow_mut();
                begin_block(input, slots.lo, slots.hi, block);
                let (mut exact, mut overflow) = (true, false);
                for i in slots.lo..slots.hi {
                    let s = merged_row(input, i, block, merge);
                    let span = slots.span(starts, i);
                    let len = merge.acc_len;
                    let len = if len > span.len() {
                        overflow = true;
                        0
                    } else {
                        let to = span.start..span.start + len;
                        let placed = merge.ranker.place(
                            &merge.acc_cols[..len],
                            &merge.acc_vals[..len],
                            Slots::new(&mut slots.cols[to.clone()], &mut slots.vals[to]),
                        );
                        debug_assert!(placed, "merged columns are distinct");
                        len
                    };
                    exact &= len == span.len();
                    (slots.status[i - slots.lo], slots.lens[i - slots.lo]) = (s, len as u32);
                }
                end_block(block);
                (exact, overflow)
            })
        })
        .reduce(|| (true, false), |a, b| (a.0 && b.0, a.1 || b.1));
    if overflow {
        return Ok(None);
    }
    let (matrix, status) = rows.finish(exact, n);
    Ok(Some(Operator::new(scheme, matrix, status)))
}

/// [`compose_fused`] on the two-ring pattern: the matrix shares the pattern's rows and only its
/// values are computed. Should a row turn out empty (degenerate), the rows are copied and closed up.
fn compose_on_pattern(input: Input<'_>, scheme: Scheme, pattern: &TwoRing) -> Result<Operator> {
    let n = input.mesh.vertex_count();
    let mut rows = BoundedRows::on_structure(Arc::clone(pattern.structure()));
    let (starts, blocks) = rows.blocks(TwoRing::BLOCK);
    let full = blocks
        .into_par_iter()
        .zip(pattern.blocks())
        .map(|(mut slots, part)| {
            FUSED.with(|cell| {
                let Fused { block, merge } = &mut *cell.borrow_mut();
                begin_block(input, slots.lo, slots.hi, block);
                let rows = PatternRows {
                    starts,
                    offsets: &part.scatter_offsets,
                };
                let full = match &part.scatter {
                    Positions::Narrow(p) => rows.fill(input, block, merge, p, &mut slots),
                    Positions::Wide(p) => rows.fill(input, block, merge, p, &mut slots),
                };
                end_block(block);
                full
            })
        })
        .reduce(|| true, |a, b| a && b);
    let (matrix, status) = rows.finish(full, n);
    Ok(Operator::new(scheme, matrix, status))
}

/// A block's rows on the two-ring pattern: row `i`'s values at `starts[i] − starts[lo]..` of the
/// block's, its positions at `offsets[i − lo]..offsets[i − lo + 1]`.
struct PatternRows<'a> {
    starts: &'a [u32],
    offsets: &'a [usize],
}

impl PatternRows<'_> {
    /// Writes the block's values, statuses and row lengths; whether every non-empty row is valid.
    fn fill<P: Copy>(
        &self,
        input: Input<'_>,
        block: &mut Block,
        merge: &mut Merge,
        positions: &[P],
        slots: &mut RowSlots<'_, VertexStatus>,
    ) -> bool
    where
        usize: From<P>,
    {
        let lo = slots.lo;
        let mut full = true;
        for i in lo..slots.hi {
            let r = i - lo;
            let span = slots.span(self.starts, i);
            let s = scattered_row(
                input,
                i,
                block,
                &mut merge.spans,
                &positions[self.offsets[r]..self.offsets[r + 1]],
                &mut slots.vals[span.clone()],
            );
            full &= s.is_valid() || span.is_empty();
            slots.lens[r] = if s.is_valid() { span.len() as u32 } else { 0 };
            slots.status[r] = s;
        }
        full
    }
}

/// An upper bound of the length of vertex `i`'s row: its two-ring ball, counted from valences.
/// Interior neighbour `j_k` adds its neighbours other than `i, j_{k±1}`, `valence − 3` of them; the
/// vertex across `[j_k, j_{k+1}]` is one of those of both `j_k` and `j_{k+1}`, unless either has
/// valence 3 (then it is `j_{k−1}` or `j_{k+2}`), so it is counted once less. Further coincidences
/// only shorten the row. 0 where the row is known to be empty (boundary, a boundary neighbour, or a
/// support too large).
fn two_ball_bound(topology: &Topology, i: usize) -> usize {
    let (offsets, _) = topology.ring_arrays();
    let boundary = topology.boundary_flags();
    let ring = topology.one_ring(i);
    let Some(&first) = ring.first() else {
        return 0;
    };
    let valence = |j: u32| {
        let j = j as usize;
        debug_assert!(j + 1 < offsets.len());
        // SAFETY: `j` is a vertex, and the ring offsets have one entry per vertex and one more.
        unsafe { (*offsets.get_unchecked(j + 1) - *offsets.get_unchecked(j)) as usize }
    };
    let mut near_boundary = boundary[i];
    let mut bound = 1 + ring.len();
    // Walking the ring backwards, `next` is the valence of `j_{k+1}`.
    let mut next = valence(first);
    for &j in ring.iter().rev() {
        near_boundary |= boundary[j as usize];
        let a = valence(j);
        // Added before subtracting: a boundary neighbour's valence can be below 3.
        bound = bound + a.saturating_sub(3) - usize::from(a != 3 && next != 3);
        next = a;
    }
    if near_boundary || support_too_large(topology, i) {
        0
    } else {
        bound
    }
}

/// Computes the gradients of the block's vertices `lo..hi`, and the edge normals and doubled area
/// of their fans (for ∇ᴬ in the same pass over the faces).
fn begin_block(input: Input<'_>, lo: usize, hi: usize, f: &mut Block) {
    let Input {
        mesh,
        topology,
        averaged,
        degenerate,
    } = input;
    let n = mesh.vertex_count();
    if f.gslot.len() < n {
        f.gslot.resize(n, u32::MAX);
    }
    let (offsets, _) = topology.ring_arrays();
    let c = usize::from(averaged);
    let base = offsets[lo] as usize;
    let ring_len = offsets[hi] as usize - base;
    (f.lo, f.hi, f.base) = (lo, hi, base);
    // Every entry of a valid vertex is written before it is read, so the arrays are only grown,
    // never cleared.
    f.weights.resize(ring_len + c * (hi - lo), [0.0; 3]);
    if f.normals.len() < ring_len {
        f.normals.resize(ring_len, [0.0; 3]);
    }
    f.status.clear();
    f.fan.clear();
    f.area2.clear();
    let boundary = topology.boundary_flags();
    for (j, range) in (lo..hi).zip(offsets[lo..=hi].windows(2)) {
        let (r0, r1) = (range[0] as usize - base, range[1] as usize - base);
        let w = &mut f.weights[r0 + c * (j - lo)..r1 + c * (j - lo + 1)];
        let normals = &mut f.normals[r0..r1];
        let (st, fan, area2) = if averaged {
            let (st, area2) =
                averaged_fan::<true>(mesh, topology, j, w, normals, |t| degenerate[t]);
            // `ring_status_with`, from what `averaged_fan` found: it has rejected isolated vertices
            // and degenerate fans (the latter with no area) before anything else.
            let fan = match st {
                VertexStatus::Isolated => Some(st),
                _ if boundary[j] => Some(VertexStatus::Boundary),
                VertexStatus::Degenerate if area2 == 0.0 => Some(st),
                _ => None,
            };
            (st, fan, area2)
        } else {
            match ring_status_with(topology, j, |t| degenerate[t]) {
                Some(st) => (st, Some(st), 0.0),
                // The row at `j` needs its fan's normals even where ∇ᴸ(p_j) is degenerate.
                None => {
                    let (st, area2) = loop_row_and_normals(mesh, topology, j, w, normals);
                    (finite_or_degenerate(st, w), None, area2)
                }
            }
        };
        f.status.push(st);
        f.fan.push(fan);
        f.area2.push(area2);
    }
}

/// As the gradient assembly does: a non-finite gradient is degenerate.
fn finite_or_degenerate(st: VertexStatus, w: &[[f64; 3]]) -> VertexStatus {
    if st.is_valid()
        && w.iter()
            .flatten()
            .fold(false, |bad, x| bad | !x.is_finite())
    {
        return VertexStatus::Degenerate;
    }
    st
}

/// Forgets the block's halo.
fn end_block(f: &mut Block) {
    for &j in &f.halo {
        f.gslot[j as usize] = u32::MAX;
    }
    f.halo.clear();
    f.halo_at.clear();
    f.halo_status.clear();
}

/// Where halo vertex `j`'s gradient weights start in `f.weights`, and its status, computed on first
/// use.
#[inline(never)]
fn halo_gradient(input: Input<'_>, j: usize, f: &mut Block) -> (usize, VertexStatus) {
    let (mesh, topology, degenerate) = (input.mesh, input.topology, input.degenerate);
    let c = usize::from(input.averaged);
    let slot = f.gslot[j];
    if slot != u32::MAX {
        let h = slot as usize;
        return (f.halo_at[h] as usize, f.halo_status[h]);
    }
    let at = f.weights.len();
    f.weights.resize(at + topology.valence(j) + c, [0.0; 3]);
    let w = &mut f.weights[at..];
    let rule = if input.averaged {
        GradientRule::Averaged
    } else {
        GradientRule::Loop
    };
    let mut st = gradient_row_with(rule, mesh, topology, j, w, |t| degenerate[t]);
    if st.is_valid() && !w.iter().flatten().all(|x| x.is_finite()) {
        st = VertexStatus::Degenerate;
    }
    f.gslot[j] = f.halo.len() as u32;
    f.halo.push(j as u32);
    f.halo_at.push(at as u32);
    f.halo_status.push(st);
    (at, st)
}

/// Row `i`'s neighbours' gradients, found or computed (halo) into `merge.spans`: `None` when the
/// row can be merged, else the status of its (empty) row, as [`super::divergence_row`] finds it.
#[inline(always)]
fn gather_neighbours(
    input: Input<'_>,
    i: usize,
    block: &mut Block,
    spans: &mut Vec<(u32, u32, u32)>,
) -> Option<VertexStatus> {
    let (mesh, topology, averaged) = (input.mesh, input.topology, input.averaged);
    if let Some(s) = block.fan[i - block.lo] {
        return Some(s);
    }
    if support_too_large(topology, i) {
        return Some(VertexStatus::SupportTooLarge);
    }
    let n = mesh.vertex_count();
    let c = usize::from(averaged);
    let (offsets, _) = topology.ring_arrays();
    let boundary = topology.boundary_flags();
    let ring = topology.one_ring(i);
    let m = ring.len();
    if spans.len() < m {
        spans.resize(m, (0, 0, 0));
    }
    let (lo, hi, base) = (block.lo, block.hi, block.base);
    for (span, &j) in spans[..m].iter_mut().zip(ring) {
        let j = j as usize;
        if boundary[j] {
            return Some(VertexStatus::NearBoundary);
        }
        debug_assert!(j < n && offsets.len() == n + 1);
        // SAFETY: `j` is a vertex, and the ring offsets have one entry per vertex and one more.
        let (r0, r1) = unsafe { (*offsets.get_unchecked(j), *offsets.get_unchecked(j + 1)) };
        let (at, st) = if (lo..hi).contains(&j) {
            (r0 as usize - base + c * (j - lo), block.status[j - lo])
        } else {
            halo_gradient(input, j, block)
        };
        if !st.is_valid() {
            return Some(VertexStatus::Degenerate);
        }
        *span = (at as u32, r0, r1);
    }
    None
}

/// [`super::divergence_row`] on the block's gradients: row `i` (in the block) merged into the first
/// `merge.acc_len` of `merge.acc_cols`/`merge.acc_vals`, distinct columns in no order; empty unless
/// the row is valid (a non-finite row is [`VertexStatus::Degenerate`]).
// Kept whole: the inner loop of fused Δᴬ/Δᴸ assembly, run once per vertex over one set of borrowed
// block buffers.
fn merged_row(input: Input<'_>, i: usize, block: &mut Block, merge: &mut Merge) -> VertexStatus {
    merge.acc_len = 0;
    if let Some(s) = gather_neighbours(input, i, block, &mut merge.spans) {
        return s;
    }
    let (mesh, topology, averaged) = (input.mesh, input.topology, input.averaged);
    let n = mesh.vertex_count();
    if merge.cslot.len() < n {
        merge.cslot.resize(n, u32::MAX);
    }
    let c = usize::from(averaged);
    let (offsets, rings) = topology.ring_arrays();
    let ring = topology.one_ring(i);
    let m = ring.len();
    // Room for every gradient entry; the merged row is `len` long.
    let most: usize = merge.spans[..m]
        .iter()
        .map(|&(_, r0, r1)| (r1 - r0) as usize + c)
        .sum();
    let (normals, s) = block.fan_normals(offsets[i] as usize, m, i);
    let weights = &block.weights[..];
    let Merge {
        spans,
        cslot,
        acc_cols,
        acc_vals,
        acc_len,
        ..
    } = merge;
    if acc_cols.len() < most {
        acc_cols.resize(most, 0);
        acc_vals.resize(most, 0.0);
    }
    // Every column is a vertex (`cslot` has one slot per vertex), and the row is never longer than
    // its `most` entries, so the unchecked accesses below stay in bounds.
    debug_assert!(cslot.len() >= n && acc_cols.len() >= most && acc_vals.len() >= most);
    let (cslot, acc_cols, acc_vals) = (&mut cslot[..], &mut acc_cols[..], &mut acc_vals[..]);
    let mut len = 0;
    let mut put = |col: u32, w: [f64; 3], g: &[f64; 3]| {
        let v = w[0] * g[0] + w[1] * g[1] + w[2] * g[2];
        debug_assert!((col as usize) < n && len < most);
        // SAFETY: `col < n ≤ cslot.len()` and `len < most ≤ acc_*.len()` (see above).
        unsafe {
            let sl = cslot.get_unchecked_mut(col as usize);
            if *sl == u32::MAX {
                *sl = len as u32;
                *acc_cols.get_unchecked_mut(len) = col;
                *acc_vals.get_unchecked_mut(len) = v;
                len += 1;
            } else {
                *acc_vals.get_unchecked_mut(*sl as usize) += v;
            }
        }
    };
    let mut prev = normals[m - 1];
    for ((&cur, &(at, r0, r1)), &j) in normals.iter().zip(&spans[..m]).zip(ring) {
        let w = scale(add(prev, cur), s);
        prev = cur;
        let (at, r0, r1) = (at as usize, r0 as usize, r1 as usize);
        debug_assert!(r1 <= rings.len() && at + r1 - r0 + c <= weights.len());
        // SAFETY: `r0..r1` is `j`'s range in the ring array, and `j`'s gradient has one weight per
        // neighbour (then the centre's) at `at` (`begin_block`, `halo_gradient`).
        let (nbrs, gw) = unsafe {
            (
                rings.get_unchecked(r0..r1),
                weights.get_unchecked(at..at + r1 - r0 + c),
            )
        };
        for (&col, g) in nbrs.iter().zip(gw) {
            put(col, w, g);
        }
        if averaged {
            put(j, w, &gw[r1 - r0]);
        }
    }
    // One pass resets the slots and checks the values.
    let mut bad = false;
    for (&col, v) in acc_cols[..len].iter().zip(&acc_vals[..len]) {
        // SAFETY: every merged column is a vertex, below `n ≤ cslot.len()`.
        unsafe { *cslot.get_unchecked_mut(col as usize) = u32::MAX };
        bad |= !v.is_finite();
    }
    if bad {
        return VertexStatus::Degenerate;
    }
    *acc_len = len;
    VertexStatus::Valid
}

/// [`super::divergence_row`] on the block's gradients and row `i`'s two-ring pattern: each gradient entry
/// is added at its position from `positions` in `out`, row `i`'s values, which arrive zeroed. Same
/// sums in the same order as merging (adding to zero changes no value). Not valid (then `out` is
/// left non-zero) when the row is empty or not finite.
fn scattered_row<P: Copy>(
    input: Input<'_>,
    i: usize,
    block: &mut Block,
    spans: &mut Vec<(u32, u32, u32)>,
    positions: &[P],
    out: &mut [f64],
) -> VertexStatus
where
    usize: From<P>,
{
    if let Some(s) = gather_neighbours(input, i, block, spans) {
        return s;
    }
    let (topology, averaged) = (input.topology, input.averaged);
    let c = averaged as usize;
    let (offsets, _) = topology.ring_arrays();
    let m = topology.valence(i);
    let (normals, s) = block.fan_normals(offsets[i] as usize, m, i);
    let weights = &block.weights[..];
    let mut prev = normals[m - 1];
    let mut at_position = 0;
    for (&cur, &(at, r0, r1)) in normals.iter().zip(&spans[..m]) {
        let w = scale(add(prev, cur), s);
        prev = cur;
        let (at, valence) = (at as usize, (r1 - r0) as usize);
        debug_assert!(at + valence + c <= weights.len());
        debug_assert!(at_position + valence < positions.len());
        // SAFETY: `j`'s gradient has one weight per neighbour (then the centre's) at `at`
        // (`begin_block`, `halo_gradient`), and the pattern one position per neighbour and one for
        // `j` ([`TwoRing`]).
        let (gw, ps) = unsafe {
            (
                weights.get_unchecked(at..at + valence + c),
                positions.get_unchecked(at_position..at_position + valence + 1),
            )
        };
        at_position += valence + 1;
        for (g, &p) in gw.iter().zip(ps) {
            debug_assert!(usize::from(p) < out.len());
            // SAFETY: a position indexes the row it belongs to.
            unsafe {
                *out.get_unchecked_mut(usize::from(p)) += w[0] * g[0] + w[1] * g[1] + w[2] * g[2]
            };
        }
    }
    if all_finite(out) {
        VertexStatus::Valid
    } else {
        VertexStatus::Degenerate
    }
}
