//! Assembly engines: how rows computed in parallel become one [`SparseMatrix`].
//!
//! Two engines, because there are two kinds of rows:
//! - **Rows with known bounds** ([`BoundedRows`]): when each row's room is known before any row is
//!   computed (a one-ring and the diagonal, a sum of valences, a symbolic pattern), rows are
//!   written in place into the final arrays, block by block, and the arrays are closed up only if
//!   some row came out shorter. One-ring, bounded and pattern assembly all run on it.
//! - **Rows of unknown length** ([`assemble_rows`]): when a row's support is found while it is
//!   computed (least-squares fits, per-vertex choices), each block collects its rows in buffers of
//!   its own and the blocks are joined ([`join_blocks`]). Bounding such rows beforehand would cost
//!   as much as computing them.

use std::sync::Arc;

use rayon::prelude::*;

use super::blocks::{carve, carve_by_offsets, carve_rows, row_blocks};
use super::csr::{all_finite, check_size, SparseMatrix, Structure};
use super::rank::{Ranker, Slots};
use super::RowStatus;
use crate::error::Result;

/// Output arrays with room for `starts[i + 1] − starts[i]` entries in row `i`, on huge pages, cut
/// into blocks of rows that parallel workers fill in place, then closed up into a matrix. On a
/// fixed pattern ([`BoundedRows::on_structure`]) only the values are written, and the matrix shares
/// the pattern's columns unless some row came out empty.
pub(crate) struct BoundedRows<S> {
    starts: Vec<u32>,
    shared: Option<Arc<Structure>>,
    cols: Vec<u32>,
    vals: Vec<f64>,
    status: Vec<S>,
    lens: Vec<u32>,
}

/// One block's share of [`BoundedRows`]: rows `lo..hi`, whose room begins at `starts[lo] = base`,
/// with each row's status and the number of entries it wrote. `cols` is empty on a fixed pattern.
pub(crate) struct RowSlots<'a, S> {
    pub lo: usize,
    pub hi: usize,
    pub base: usize,
    pub cols: &'a mut [u32],
    pub vals: &'a mut [f64],
    pub status: &'a mut [S],
    pub lens: &'a mut [u32],
}

impl<S> RowSlots<'_, S> {
    /// Row `i`'s room within the block's `cols` and `vals`.
    #[inline]
    pub(crate) fn span(&self, starts: &[u32], i: usize) -> std::ops::Range<usize> {
        starts[i] as usize - self.base..starts[i + 1] as usize - self.base
    }
}

impl<S: RowStatus> BoundedRows<S> {
    /// Room for `bound(i)` entries in row `i` of `n`. The bounds read the mesh, so they are summed in
    /// parallel: each chunk of rows its own running sum, then shifted by the chunks before it.
    ///
    /// # Errors
    /// [`crate::Error::InvalidOption`] when the bounds add up to more than a `u32` offset holds.
    pub(crate) fn with_bounds<B>(n: usize, bound: B) -> Result<Self>
    where
        B: Fn(usize) -> usize + Sync,
    {
        const CHUNK: usize = 16384;
        let mut starts = vec![0u32; n + 1];
        // Sums past u32::MAX wrap here; the total, kept exact, refuses them below.
        let totals: Vec<usize> = starts[1..]
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(c, out)| {
                let mut sum = 0usize;
                for (i, start) in (c * CHUNK..).zip(out.iter_mut()) {
                    sum += bound(i);
                    *start = sum as u32;
                }
                sum
            })
            .collect();
        check_size(n, n, totals.iter().sum())?;
        let mut before = Vec::with_capacity(totals.len());
        let mut sum = 0u32;
        for t in totals {
            before.push(sum);
            sum += t as u32;
        }
        starts[1..]
            .par_chunks_mut(CHUNK)
            .zip(before)
            .filter(|&(_, b)| b != 0)
            .for_each(|(out, b)| out.iter_mut().for_each(|s| *s += b));
        Ok(Self::from_starts(starts))
    }

    /// Room for row `i` at `starts[i]..starts[i + 1]` (`starts` has one entry per row and one more).
    pub(crate) fn from_starts(starts: Vec<u32>) -> Self {
        let n = starts.len() - 1;
        let cols = vec![0u32; starts[n] as usize];
        crate::memory::advise_huge_pages(&cols);
        let mut rows = Self::values_only(starts, None);
        rows.cols = cols;
        rows
    }

    /// Rows on a fixed pattern: row `i` takes the pattern's row, and only values are written.
    pub(crate) fn on_structure(structure: Arc<Structure>) -> Self {
        Self::values_only(Vec::new(), Some(structure))
    }

    fn values_only(starts: Vec<u32>, shared: Option<Arc<Structure>>) -> Self {
        let offsets = shared.as_ref().map_or(&starts, |s| &s.row_offsets);
        let n = offsets.len() - 1;
        let vals = vec![0.0f64; offsets[n] as usize];
        crate::memory::advise_huge_pages(&vals);
        Self {
            starts,
            shared,
            cols: Vec::new(),
            vals,
            status: vec![S::VALID; n],
            lens: vec![0; n],
        }
    }

    /// The row starts, and the arrays cut into blocks of `block` rows.
    pub(crate) fn blocks(&mut self, block: usize) -> (&[u32], Vec<RowSlots<'_, S>>) {
        let starts = match &self.shared {
            Some(s) => &s.row_offsets[..],
            None => &self.starts[..],
        };
        let ranges: Vec<_> = row_blocks(self.status.len(), block).collect();
        let vals = carve_by_offsets(&mut self.vals, starts, &ranges);
        let cols = if self.shared.is_some() {
            carve(&mut self.cols, ranges.iter().map(|_| 0))
        } else {
            carve_by_offsets(&mut self.cols, starts, &ranges)
        };
        let status = carve_rows(&mut self.status, &ranges);
        let lens = carve_rows(&mut self.lens, &ranges);
        let blocks = ranges
            .iter()
            .zip(cols)
            .zip(vals)
            .zip(status.into_iter().zip(lens))
            .map(|(((&(lo, hi), cols), vals), (status, lens))| RowSlots {
                lo,
                hi,
                base: starts[lo] as usize,
                cols,
                vals,
                status,
                lens,
            })
            .collect();
        (starts, blocks)
    }

    /// The matrix (`ncols` columns) and statuses; `full` when every row filled its room, else the
    /// rows are first moved together.
    pub(crate) fn finish(self, full: bool, ncols: usize) -> (SparseMatrix, Vec<S>) {
        let Self {
            starts,
            shared,
            mut cols,
            mut vals,
            status,
            lens,
        } = self;
        let n = status.len();
        let matrix = match shared {
            Some(structure) if full => {
                SparseMatrix::from_structure_unchecked(ncols, structure, vals)
            }
            Some(structure) => {
                let mut cols = structure.col_indices.clone();
                let offsets =
                    compact_rows(&structure.row_offsets[..n], &lens, &mut cols, &mut vals);
                SparseMatrix::from_parts_unchecked(n, ncols, offsets, cols, vals)
            }
            None if full => SparseMatrix::from_parts_unchecked(n, ncols, starts, cols, vals),
            None => {
                let offsets = compact_rows(&starts[..n], &lens, &mut cols, &mut vals);
                SparseMatrix::from_parts_unchecked(n, ncols, offsets, cols, vals)
            }
        };
        (matrix, status)
    }
}

/// Moves rows written at `starts[i]` with `lens[i]` entries together, in place (rows only move
/// towards the front), and returns their CSR offsets.
pub(crate) fn compact_rows(
    starts: &[u32],
    lens: &[u32],
    cols: &mut Vec<u32>,
    vals: &mut Vec<f64>,
) -> Vec<u32> {
    let mut offsets = Vec::with_capacity(lens.len() + 1);
    offsets.push(0u32);
    let mut write = 0;
    for (&start, &len) in starts.iter().zip(lens) {
        let (start, len) = (start as usize, len as usize);
        cols.copy_within(start..start + len, write);
        vals.copy_within(start..start + len, write);
        write += len;
        offsets.push(write as u32);
    }
    cols.truncate(write);
    vals.truncate(write);
    offsets
}

/// Assembles an `N × N` matrix whose row `i` holds `i` and its neighbours
/// `neighbours[offsets[i]..offsets[i + 1]]` (distinct, none of them `i`). `row(i, w)` fills `w[k]`
/// with the weight of the `k`-th neighbour and `w[n]` with the diagonal (`n` neighbours); `w`
/// arrives zeroed.
///
/// The room is known from the neighbours, so every row is written in place and sorted there by a
/// short insertion sort: no triplets, no merge, no per-row allocation. Rows whose status is invalid,
/// or that hold a non-finite value (then reported as degenerate), are left empty.
///
/// # Errors
/// [`crate::Error::InvalidOption`] when the matrix would have more entries than a `u32` offset holds.
pub(crate) fn assemble_adjacency<S, F>(
    offsets: &[u32],
    neighbours: &[u32],
    row: F,
) -> Result<(SparseMatrix, Vec<S>)>
where
    S: RowStatus,
    F: Fn(usize, &mut [f64]) -> S + Sync,
{
    const BLOCK: usize = 4096;
    let n = offsets.len() - 1;
    check_size(n, n, neighbours.len() + n)?;
    let starts = (0..=n).map(|i| offsets[i] + i as u32).collect();
    let mut rows = BoundedRows::from_starts(starts);
    let (starts, blocks) = rows.blocks(BLOCK);
    let full = blocks
        .into_par_iter()
        .map(|slots| {
            let mut full = true;
            for i in slots.lo..slots.hi {
                let span = slots.span(starts, i);
                let (rc, rv) = (&mut slots.cols[span.clone()], &mut slots.vals[span]);
                let mut st = row(i, rv);
                if st.is_valid() && !all_finite(rv) {
                    st = S::DEGENERATE;
                }
                let m = rc.len();
                if st.is_valid() {
                    rc[..m - 1]
                        .copy_from_slice(&neighbours[offsets[i] as usize..offsets[i + 1] as usize]);
                    rc[m - 1] = i as u32;
                    sort_row(rc, rv);
                    slots.lens[i - slots.lo] = m as u32;
                } else {
                    full = false;
                }
                slots.status[i - slots.lo] = st;
            }
            full
        })
        .reduce(|| true, |a, b| a && b);
    Ok(rows.finish(full, n))
}

/// Assembles an `n × ncols` matrix whose row `i` has at most `bound(i)` entries. `row(i, cols, vals)`
/// writes exactly `bound(i)` entries, in any order, columns possibly repeated (repeats are summed).
///
/// Each row is written to scratch and placed into its room sorted by column ([`Ranker`]; repeated
/// columns are summed by a general sort instead). Nothing is copied unless some row comes out
/// shorter (repeated columns, an invalid or non-finite row, which is left empty and in the latter
/// case reported as degenerate); then the rows are moved up.
///
/// # Errors
/// [`crate::Error::InvalidOption`] when the bounds add up to more than a `u32` offset holds.
pub(crate) fn assemble_bounded<S, B, F>(
    n: usize,
    ncols: usize,
    bound: B,
    row: F,
) -> Result<(SparseMatrix, Vec<S>)>
where
    S: RowStatus,
    B: Fn(usize) -> usize + Sync,
    F: Fn(usize, &mut [u32], &mut [f64]) -> S + Sync,
{
    const BLOCK: usize = 4096;
    check_size(n, ncols, 0)?;
    let mut rows = BoundedRows::with_bounds(n, bound)?;
    let (starts, blocks) = rows.blocks(BLOCK);
    let all_full = blocks
        .into_par_iter()
        .map(|slots| {
            let mut keys = Vec::new();
            let mut values = Vec::new();
            let mut ranker = Ranker::default();
            let (mut in_cols, mut in_vals) = (Vec::new(), Vec::new());
            let mut all_full = true;
            for i in slots.lo..slots.hi {
                let span = slots.span(starts, i);
                let (rc, rv) = (&mut slots.cols[span.clone()], &mut slots.vals[span]);
                // The row is written to scratch and placed into its span sorted.
                in_cols.resize(rc.len(), 0);
                in_vals.resize(rc.len(), 0.0);
                let (ic, iv) = (&mut in_cols[..rc.len()], &mut in_vals[..rc.len()]);
                let mut s = row(i, ic, iv);
                if s.is_valid() && !all_finite(iv) {
                    s = S::DEGENERATE;
                }
                let len = if s.is_valid() {
                    // Distinct columns are placed by rank; repeats are summed by the general path.
                    if ranker.place(ic, iv, Slots::new(rc, rv)) {
                        rc.len()
                    } else {
                        rc.copy_from_slice(ic);
                        rv.copy_from_slice(iv);
                        sort_and_merge(rc, rv, &mut keys, &mut values)
                    }
                } else {
                    0
                };
                all_full &= len == rc.len();
                (slots.status[i - slots.lo], slots.lens[i - slots.lo]) = (s, len as u32);
            }
            all_full
        })
        .reduce(|| true, |a, b| a && b);
    Ok(rows.finish(all_full, ncols))
}

/// Sorts a row by column and sums repeated columns, in place; returns the merged length. Packed
/// `(column, slot)` integers sort by single comparisons, where pairs need two.
fn sort_and_merge(
    cols: &mut [u32],
    vals: &mut [f64],
    keys: &mut Vec<u64>,
    values: &mut Vec<f64>,
) -> usize {
    keys.clear();
    keys.extend(
        cols.iter()
            .enumerate()
            .map(|(k, &c)| (u64::from(c) << 32) | k as u64),
    );
    keys.sort_unstable();
    values.clear();
    values.extend_from_slice(vals);
    let mut len = 0;
    for &key in keys.iter() {
        let (c, v) = ((key >> 32) as u32, values[key as u32 as usize]);
        if len > 0 && cols[len - 1] == c {
            vals[len - 1] += v;
        } else {
            (cols[len], vals[len]) = (c, v);
            len += 1;
        }
    }
    len
}

/// Sorts a short row by column, moving values along (insertion sort: a one-ring row is short and
/// almost sorted).
#[inline]
fn sort_row(cols: &mut [u32], vals: &mut [f64]) {
    for k in 1..cols.len() {
        let (c, v) = (cols[k], vals[k]);
        let mut j = k;
        while j > 0 && cols[j - 1] > c {
            cols[j] = cols[j - 1];
            vals[j] = vals[j - 1];
            j -= 1;
        }
        cols[j] = c;
        vals[j] = v;
    }
}

/// A row (or, for gradients, a block of rows) under construction: unsorted `(row, column, value)`
/// entries that [`assemble_rows`] sorts and merges. Reused across vertices, so assembly allocates
/// per block, not per vertex.
#[derive(Debug, Default)]
pub(crate) struct RowBuilder {
    entries: Vec<(u8, u32, f64)>,
}

impl RowBuilder {
    /// Adds `value` at column `col` of row 0.
    #[inline]
    pub(crate) fn push(&mut self, col: u32, value: f64) {
        self.entries.push((0, col, value));
    }

    /// Drops everything added so far (for a vertex whose row turns out invalid).
    pub(crate) fn clear(&mut self) {
        self.entries.clear();
    }

    /// Whether any entry is non-finite.
    pub(crate) fn has_non_finite(&self) -> bool {
        self.entries.iter().any(|e| !e.2.is_finite())
    }
}

/// Assembles a matrix with `rows_per_vertex` rows per vertex by calling `row(i, builder)` for every
/// vertex, in parallel blocks. A row whose status is invalid, or that holds a non-finite value, is
/// stored empty (all zero); a non-finite one is reported as degenerate.
///
/// # Errors
/// [`crate::Error::InvalidOption`] when the matrix has more entries than a `u32` offset holds.
pub(crate) fn assemble_rows<S, F>(
    n: usize,
    ncols: usize,
    rows_per_vertex: usize,
    row: F,
) -> Result<(SparseMatrix, Vec<S>)>
where
    S: RowStatus,
    F: Fn(usize, &mut RowBuilder) -> S + Sync,
{
    const BLOCK: usize = 2048;
    check_size(n * rows_per_vertex, ncols, 0)?;
    let blocks: Vec<RowBlock<S>> = (0..n.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let range = b * BLOCK..((b + 1) * BLOCK).min(n);
            let mut part = RowBlock {
                lens: Vec::with_capacity(range.len() * rows_per_vertex),
                cols: Vec::with_capacity(range.len() * 16 * rows_per_vertex),
                vals: Vec::with_capacity(range.len() * 16 * rows_per_vertex),
                status: Vec::with_capacity(range.len()),
            };
            let mut builder = RowBuilder::default();
            // Sort keys: row, column and entry index packed in one integer, for which the standard
            // sort has branch-free networks (tuples have none).
            let mut keys: Vec<u64> = Vec::new();
            for i in range {
                builder.entries.clear();
                let mut status = row(i, &mut builder);
                if status.is_valid() && builder.has_non_finite() {
                    status = S::DEGENERATE;
                }
                if !status.is_valid() {
                    builder.entries.clear();
                }
                if builder.entries.len() < 1 << 24 {
                    keys.clear();
                    keys.extend(builder.entries.iter().enumerate().map(|(k, &(r, c, _))| {
                        (u64::from(r) << 56) | (u64::from(c) << 24) | k as u64
                    }));
                    keys.sort_unstable();
                } else {
                    builder.entries.sort_unstable_by_key(|e| (e.0, e.1));
                    keys.clear();
                    keys.extend(0..builder.entries.len() as u64);
                }
                let mut e = 0;
                for r in 0..rows_per_vertex as u8 {
                    let start = part.cols.len();
                    while e < keys.len() {
                        let k = if builder.entries.len() < 1 << 24 {
                            (keys[e] & 0xFF_FFFF) as usize
                        } else {
                            keys[e] as usize
                        };
                        let (er, c, v) = builder.entries[k];
                        if er != r {
                            break;
                        }
                        if part.cols.len() > start && *part.cols.last().unwrap_or(&u32::MAX) == c {
                            *part.vals.last_mut().expect("non-empty") += v;
                        } else {
                            part.cols.push(c);
                            part.vals.push(v);
                        }
                        e += 1;
                    }
                    part.lens.push(part.cols.len() - start);
                }
                part.status.push(status);
            }
            part
        })
        .collect();
    join_blocks(blocks, n * rows_per_vertex, ncols)
}

/// Rows assembled by one parallel block, before they are joined: each row's length, the rows'
/// columns and values back to back, and the block's vertex statuses.
#[derive(Debug)]
pub(crate) struct RowBlock<S> {
    pub lens: Vec<usize>,
    pub cols: Vec<u32>,
    pub vals: Vec<f64>,
    pub status: Vec<S>,
}

/// Joins blocks (in row order) into one `nrows × ncols` matrix and the statuses; the copy runs in
/// parallel into arrays on huge pages, since at a million faces it moves over 100 MB.
///
/// # Errors
/// [`crate::Error::InvalidOption`] when the blocks hold more entries than a `u32` offset holds.
pub(crate) fn join_blocks<S: RowStatus>(
    blocks: Vec<RowBlock<S>>,
    nrows: usize,
    ncols: usize,
) -> Result<(SparseMatrix, Vec<S>)> {
    let total: usize = blocks.iter().map(|b| b.cols.len()).sum();
    check_size(nrows, ncols, total)?;
    let mut offsets = Vec::with_capacity(nrows + 1);
    offsets.push(0u32);
    let mut acc = 0;
    for blk in &blocks {
        for &l in &blk.lens {
            acc += l as u32;
            offsets.push(acc);
        }
    }
    let statuses: usize = blocks.iter().map(|b| b.status.len()).sum();
    let mut cols = vec![0u32; total];
    crate::memory::advise_huge_pages(&cols);
    let mut vals = vec![0.0f64; total];
    crate::memory::advise_huge_pages(&vals);
    let mut status = vec![S::VALID; statuses];
    let c = carve(&mut cols, blocks.iter().map(|b| b.cols.len()));
    let v = carve(&mut vals, blocks.iter().map(|b| b.vals.len()));
    let s = carve(&mut status, blocks.iter().map(|b| b.status.len()));
    blocks
        .par_iter()
        .zip(c)
        .zip(v)
        .zip(s)
        .for_each(|(((blk, c), v), s)| {
            c.copy_from_slice(&blk.cols);
            v.copy_from_slice(&blk.vals);
            s.copy_from_slice(&blk.status);
        });
    Ok((
        SparseMatrix::from_parts_unchecked(nrows, ncols, offsets, cols, vals),
        status,
    ))
}
