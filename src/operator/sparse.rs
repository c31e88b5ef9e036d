//! A compressed-sparse-row matrix: the form every operator is assembled into and applied from.
//!
//! Written by hand because assembly fills rows in place, block by block in parallel, and the
//! C ABI hands these exact arrays to callers; [`SparseMatrix::to_faer`] converts for factorisation.

use std::sync::Arc;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::mesh::Topology;
use crate::operator::VertexStatus;

/// CSR matrix with `u32` column indices; within a row, columns are strictly increasing.
///
/// The row offsets and column indices (the structure) may be shared with other matrices of the
/// same pattern: Δᴬ and Δᴸ take theirs from the topology's two-ring pattern instead of copying it.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseMatrix {
    nrows: usize,
    ncols: usize,
    structure: Arc<Structure>,
    values: Vec<f64>,
}

/// The row offsets and column indices of a [`SparseMatrix`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Structure {
    pub row_offsets: Vec<usize>,
    pub col_indices: Vec<u32>,
}

impl SparseMatrix {
    /// Builds a matrix from CSR arrays, checking their consistency.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] or [`Error::InvalidOption`] when the arrays are not a valid CSR matrix.
    pub fn from_csr(
        nrows: usize,
        ncols: usize,
        row_offsets: Vec<usize>,
        col_indices: Vec<u32>,
        values: Vec<f64>,
    ) -> Result<Self> {
        if row_offsets.len() != nrows + 1 {
            return Err(Error::LengthMismatch {
                what: "row_offsets",
                expected: nrows + 1,
                found: row_offsets.len(),
            });
        }
        if col_indices.len() != values.len()
            || row_offsets[nrows] != values.len()
            || row_offsets[0] != 0
        {
            return Err(Error::LengthMismatch {
                what: "col_indices/values",
                expected: row_offsets[nrows],
                found: values.len(),
            });
        }
        for r in 0..nrows {
            let (s, e) = (row_offsets[r], row_offsets[r + 1]);
            if s > e {
                return Err(Error::InvalidOption {
                    name: "row_offsets",
                    message: format!("row {r} ends before it starts"),
                });
            }
            let cols = &col_indices[s..e];
            if cols.windows(2).any(|w| w[0] >= w[1]) || cols.iter().any(|&c| c as usize >= ncols) {
                return Err(Error::InvalidOption {
                    name: "col_indices",
                    message: format!("row {r} is not sorted or out of range"),
                });
            }
        }
        Ok(Self::from_parts_unchecked(
            nrows,
            ncols,
            row_offsets,
            col_indices,
            values,
        ))
    }

    /// Builds without checks; callers guarantee sorted, in-range columns.
    pub(crate) fn from_parts_unchecked(
        nrows: usize,
        ncols: usize,
        row_offsets: Vec<usize>,
        col_indices: Vec<u32>,
        values: Vec<f64>,
    ) -> Self {
        debug_assert_eq!(row_offsets.len(), nrows + 1);
        debug_assert_eq!(col_indices.len(), values.len());
        Self {
            nrows,
            ncols,
            structure: Arc::new(Structure {
                row_offsets,
                col_indices,
            }),
            values,
        }
    }

    /// Builds on a shared structure without checks; callers guarantee sorted, in-range columns.
    pub(crate) fn from_structure_unchecked(
        ncols: usize,
        structure: Arc<Structure>,
        values: Vec<f64>,
    ) -> Self {
        debug_assert_eq!(structure.col_indices.len(), values.len());
        Self {
            nrows: structure.row_offsets.len() - 1,
            ncols,
            structure,
            values,
        }
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }

    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// Row offsets (`nrows + 1` entries).
    pub fn row_offsets(&self) -> &[usize] {
        &self.structure.row_offsets
    }

    /// Column indices, row by row.
    pub fn col_indices(&self) -> &[u32] {
        &self.structure.col_indices
    }

    /// Values, row by row.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Mutable values (the pattern stays fixed).
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// Row `r` as `(columns, values)`.
    pub fn row(&self, r: usize) -> (&[u32], &[f64]) {
        let (s, e) = (
            self.structure.row_offsets[r],
            self.structure.row_offsets[r + 1],
        );
        (&self.structure.col_indices[s..e], &self.values[s..e])
    }

    /// The entry at `(r, c)`, zero when not stored.
    pub fn get(&self, r: usize, c: usize) -> f64 {
        let (cols, vals) = self.row(r);
        cols.binary_search(&(c as u32)).map_or(0.0, |k| vals[k])
    }

    /// Memory held by the arrays, in bytes (a shared structure counted in full).
    pub fn heap_bytes(&self) -> usize {
        self.structure.row_offsets.len() * std::mem::size_of::<usize>()
            + self.structure.col_indices.len() * 4
            + self.values.len() * 8
    }

    /// `y = A x` for a scalar field.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `x` or `y` has the wrong length.
    pub fn apply_into(&self, x: &[f64], y: &mut [f64]) -> Result<()> {
        check_len("x", self.ncols, x.len())?;
        check_len("y", self.nrows, y.len())?;
        const CHUNK: usize = 2048;
        y.par_chunks_mut(CHUNK).enumerate().for_each(|(b, ys)| {
            let r0 = b * CHUNK;
            for (k, yr) in ys.iter_mut().enumerate() {
                let r = r0 + k;
                let (s, e) = (
                    self.structure.row_offsets[r],
                    self.structure.row_offsets[r + 1],
                );
                let (cols, vals) = (&self.structure.col_indices[s..e], &self.values[s..e]);
                let mut acc = 0.0;
                for (&c, &w) in cols.iter().zip(vals) {
                    acc += w * x[c as usize];
                }
                *yr = acc;
            }
        });
        Ok(())
    }

    /// `A x` for a scalar field.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `x` has the wrong length.
    pub fn apply(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut y = vec![0.0; self.nrows];
        self.apply_into(x, &mut y)?;
        Ok(y)
    }

    /// `Y = A X` for a field of 3-vectors (positions): one pass over the matrix for all three columns.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `x` or `y` has the wrong length.
    pub fn apply_vec3_into(&self, x: &[[f64; 3]], y: &mut [[f64; 3]]) -> Result<()> {
        check_len("x", self.ncols, x.len())?;
        check_len("y", self.nrows, y.len())?;
        const CHUNK: usize = 2048;
        y.par_chunks_mut(CHUNK).enumerate().for_each(|(b, ys)| {
            let r0 = b * CHUNK;
            for (k, yr) in ys.iter_mut().enumerate() {
                let r = r0 + k;
                let (s, e) = (
                    self.structure.row_offsets[r],
                    self.structure.row_offsets[r + 1],
                );
                // Slices first, so the loop carries one bounds check (the gather) per entry.
                let (cols, vals) = (&self.structure.col_indices[s..e], &self.values[s..e]);
                let mut acc = [0.0; 3];
                for (&c, &w) in cols.iter().zip(vals) {
                    let p = x[c as usize];
                    acc[0] += w * p[0];
                    acc[1] += w * p[1];
                    acc[2] += w * p[2];
                }
                *yr = acc;
            }
        });
        Ok(())
    }

    /// `A X` for a field of 3-vectors.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `x` has the wrong length.
    pub fn apply_vec3(&self, x: &[[f64; 3]]) -> Result<Vec<[f64; 3]>> {
        let mut y = vec![[0.0; 3]; self.nrows];
        self.apply_vec3_into(x, &mut y)?;
        Ok(y)
    }

    /// Converts to faer's CSR type (for factorisation and products).
    pub fn to_faer(&self) -> faer::sparse::SparseRowMat<usize, f64> {
        let triplets: Vec<faer::sparse::Triplet<usize, usize, f64>> = (0..self.nrows)
            .flat_map(|r| {
                let (cols, vals) = self.row(r);
                cols.iter()
                    .zip(vals)
                    .map(move |(&c, &v)| faer::sparse::Triplet::new(r, c as usize, v))
                    .collect::<Vec<_>>()
            })
            .collect();
        faer::sparse::SparseRowMat::try_new_from_triplets(self.nrows, self.ncols, &triplets)
            .expect("a valid CSR matrix converts to faer")
    }

    /// The transpose.
    pub fn transpose(&self) -> SparseMatrix {
        let mut counts = vec![0usize; self.ncols + 1];
        for &c in &self.structure.col_indices {
            counts[c as usize + 1] += 1;
        }
        for c in 0..self.ncols {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut cols = vec![0u32; self.nnz()];
        let mut vals = vec![0.0; self.nnz()];
        for r in 0..self.nrows {
            let (rc, rv) = self.row(r);
            for (&c, &v) in rc.iter().zip(rv) {
                let slot = &mut fill[c as usize];
                cols[*slot] = r as u32;
                vals[*slot] = v;
                *slot += 1;
            }
        }
        SparseMatrix::from_parts_unchecked(self.ncols, self.nrows, counts, cols, vals)
    }
}

/// Whether every value is finite: a fold without early exit, which the compiler vectorises (rows
/// are checked after they are written, and almost always pass).
#[inline]
pub(crate) fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(true, |finite, v| finite & v.is_finite())
}

fn check_len(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            what,
            expected,
            found,
        })
    }
}

/// Assembles an `N × N` operator whose row `i` has the one-ring pattern: vertex `i` and its
/// neighbours. `row(i, w)` fills `w[k]` with the weight of neighbour `one_ring(i)[k]` and `w[n]` with
/// the diagonal (`n` the valence); `w` arrives zeroed.
///
/// The pattern is known from the topology, so every row is written in place into the final CSR
/// arrays, in parallel blocks, and sorted there by a short insertion sort: no triplets, no merge,
/// no per-vertex allocation. Rows whose status is invalid, or that hold a non-finite value (then
/// reported as [`VertexStatus::Degenerate`]), are removed afterwards, leaving them empty as
/// [`crate::operator::assemble_rows`] does; a mesh without such rows skips that pass.
pub(crate) fn assemble_one_ring<F>(topology: &Topology, row: F) -> (SparseMatrix, Vec<VertexStatus>)
where
    F: Fn(usize, &mut [f64]) -> VertexStatus + Sync,
{
    const BLOCK: usize = 4096;
    let n = topology.vertex_count();
    let (ring_offsets, ring) = topology.ring_arrays();
    let full = ring.len() + n;
    let mut cols = vec![0u32; full];
    crate::memory::advise_huge_pages(&cols);
    let mut vals = vec![0.0f64; full];
    crate::memory::advise_huge_pages(&vals);
    let mut status = vec![VertexStatus::Valid; n];

    // Cut the output arrays at block boundaries so each block owns its rows.
    let mut pieces = Vec::with_capacity(n.div_ceil(BLOCK));
    {
        let (mut c_rest, mut v_rest, mut s_rest) = (&mut cols[..], &mut vals[..], &mut status[..]);
        for lo in (0..n).step_by(BLOCK) {
            let hi = (lo + BLOCK).min(n);
            let len = (ring_offsets[hi] - ring_offsets[lo]) as usize + (hi - lo);
            let (c, cr) = std::mem::take(&mut c_rest).split_at_mut(len);
            let (v, vr) = std::mem::take(&mut v_rest).split_at_mut(len);
            let (s, sr) = std::mem::take(&mut s_rest).split_at_mut(hi - lo);
            (c_rest, v_rest, s_rest) = (cr, vr, sr);
            pieces.push((lo, hi, c, v, s));
        }
    }
    let all_valid = pieces
        .into_par_iter()
        .map(|(lo, hi, c, v, s)| {
            let mut at = 0;
            let mut all_valid = true;
            for i in lo..hi {
                let nbrs = &ring[ring_offsets[i] as usize..ring_offsets[i + 1] as usize];
                let m = nbrs.len() + 1;
                let (rc, rv) = (&mut c[at..at + m], &mut v[at..at + m]);
                let mut st = row(i, rv);
                if st.is_valid() && !all_finite(rv) {
                    st = VertexStatus::Degenerate;
                }
                if !st.is_valid() {
                    rv.fill(0.0);
                    all_valid = false;
                }
                rc[..m - 1].copy_from_slice(nbrs);
                rc[m - 1] = i as u32;
                sort_row(rc, rv);
                s[i - lo] = st;
                at += m;
            }
            all_valid
        })
        .reduce(|| true, |a, b| a && b);

    if all_valid {
        let offsets = (0..=n).map(|i| ring_offsets[i] as usize + i).collect();
        return (
            SparseMatrix::from_parts_unchecked(n, n, offsets, cols, vals),
            status,
        );
    }
    // Drop the invalid rows' entries, compacting in place (rows only move towards the front).
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0usize);
    let mut write = 0;
    for i in 0..n {
        let start = ring_offsets[i] as usize + i;
        let end = ring_offsets[i + 1] as usize + i + 1;
        if status[i].is_valid() {
            cols.copy_within(start..end, write);
            vals.copy_within(start..end, write);
            write += end - start;
        }
        offsets.push(write);
    }
    cols.truncate(write);
    vals.truncate(write);
    (
        SparseMatrix::from_parts_unchecked(n, n, offsets, cols, vals),
        status,
    )
}

/// Assembles an `n × ncols` matrix whose row `i` has at most `bound(i)` entries. `row(i, cols, vals)`
/// writes exactly `bound(i)` entries, in any order, columns possibly repeated (repeats are summed).
///
/// Each row is written to scratch and placed into the arrays sized by the bounds sorted by column
/// ([`Ranker`]; repeated columns are summed by a general sort instead). Nothing is copied unless some
/// row comes out shorter (repeated columns, an invalid or non-finite row, which is left empty and in
/// the latter case reported as [`VertexStatus::Degenerate`]); then the rows from the first short one
/// on are moved up.
pub(crate) fn assemble_bounded<B, F>(
    n: usize,
    ncols: usize,
    bound: B,
    row: F,
) -> (SparseMatrix, Vec<VertexStatus>)
where
    B: Fn(usize) -> usize + Sync,
    F: Fn(usize, &mut [u32], &mut [f64]) -> VertexStatus + Sync,
{
    const BLOCK: usize = 4096;
    let mut rows = BoundedRows::with_bounds(n, bound);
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
                let span = starts[i] - slots.base..starts[i + 1] - slots.base;
                let (rc, rv) = (&mut slots.cols[span.clone()], &mut slots.vals[span]);
                // The row is written to scratch and placed into its span sorted.
                in_cols.resize(rc.len(), 0);
                in_vals.resize(rc.len(), 0.0);
                let (ic, iv) = (&mut in_cols[..rc.len()], &mut in_vals[..rc.len()]);
                let mut s = row(i, ic, iv);
                if s.is_valid() && !all_finite(iv) {
                    s = VertexStatus::Degenerate;
                }
                let len = if s.is_valid() {
                    // Distinct columns are placed by rank; repeats are summed by the general path.
                    if ranker.place(ic, iv, rc, rv) {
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
                (slots.status[i - slots.lo], slots.lens[i - slots.lo]) = (s, len);
            }
            all_full
        })
        .reduce(|| true, |a, b| a && b);
    rows.finish(all_full, ncols)
}

/// Output arrays with room for `starts[i + 1] − starts[i]` entries in row `i`, on huge pages, cut
/// into blocks of rows that parallel workers fill in place, then closed up into a matrix.
pub(crate) struct BoundedRows {
    starts: Vec<usize>,
    cols: Vec<u32>,
    vals: Vec<f64>,
    status: Vec<VertexStatus>,
    lens: Vec<usize>,
}

/// One block's share of [`BoundedRows`]: rows `lo..hi`, whose slots begin at `starts[lo] = base`,
/// with each row's status and the number of entries it wrote.
pub(crate) struct RowSlots<'a> {
    pub lo: usize,
    pub hi: usize,
    pub base: usize,
    pub cols: &'a mut [u32],
    pub vals: &'a mut [f64],
    pub status: &'a mut [VertexStatus],
    pub lens: &'a mut [usize],
}

impl BoundedRows {
    /// Room for `bound(i)` entries in row `i` of `n`. The bounds read the mesh, so they are summed in
    /// parallel: each chunk of rows its own running sum, then shifted by the chunks before it. With a
    /// sequential running sum, the bounds took a tenth of Δᴬ's first assembly; now about half that.
    pub(crate) fn with_bounds<B>(n: usize, bound: B) -> Self
    where
        B: Fn(usize) -> usize + Sync,
    {
        const CHUNK: usize = 16384;
        let mut starts = vec![0usize; n + 1];
        let totals: Vec<usize> = starts[1..]
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(c, out)| {
                let mut sum = 0;
                for (i, start) in (c * CHUNK..).zip(out.iter_mut()) {
                    sum += bound(i);
                    *start = sum;
                }
                sum
            })
            .collect();
        let mut before = Vec::with_capacity(totals.len());
        let mut sum = 0;
        for t in totals {
            before.push(sum);
            sum += t;
        }
        starts[1..]
            .par_chunks_mut(CHUNK)
            .zip(before)
            .filter(|&(_, b)| b != 0)
            .for_each(|(out, b)| out.iter_mut().for_each(|s| *s += b));
        Self::new(starts)
    }

    /// Room for row `i` at `starts[i]..starts[i + 1]` (`starts` has one entry per row and one more).
    fn new(starts: Vec<usize>) -> Self {
        let n = starts.len() - 1;
        let cols = vec![0u32; starts[n]];
        crate::memory::advise_huge_pages(&cols);
        let vals = vec![0.0f64; starts[n]];
        crate::memory::advise_huge_pages(&vals);
        Self {
            starts,
            cols,
            vals,
            status: vec![VertexStatus::Valid; n],
            lens: vec![0; n],
        }
    }

    /// The row starts, and the arrays cut into blocks of `block` rows.
    pub(crate) fn blocks(&mut self, block: usize) -> (&[usize], Vec<RowSlots<'_>>) {
        let n = self.status.len();
        let starts = &self.starts;
        let mut blocks = Vec::with_capacity(n.div_ceil(block));
        let (mut c_rest, mut v_rest) = (&mut self.cols[..], &mut self.vals[..]);
        let (mut s_rest, mut l_rest) = (&mut self.status[..], &mut self.lens[..]);
        for lo in (0..n).step_by(block) {
            let hi = (lo + block).min(n);
            let len = starts[hi] - starts[lo];
            let (cols, cr) = std::mem::take(&mut c_rest).split_at_mut(len);
            let (vals, vr) = std::mem::take(&mut v_rest).split_at_mut(len);
            let (status, sr) = std::mem::take(&mut s_rest).split_at_mut(hi - lo);
            let (lens, lr) = std::mem::take(&mut l_rest).split_at_mut(hi - lo);
            (c_rest, v_rest, s_rest, l_rest) = (cr, vr, sr, lr);
            blocks.push(RowSlots {
                lo,
                hi,
                base: starts[lo],
                cols,
                vals,
                status,
                lens,
            });
        }
        (starts, blocks)
    }

    /// The matrix (`ncols` columns) and statuses; `full` when every row filled its room, else the
    /// rows are first moved together.
    pub(crate) fn finish(self, full: bool, ncols: usize) -> (SparseMatrix, Vec<VertexStatus>) {
        let Self {
            starts,
            mut cols,
            mut vals,
            status,
            lens,
        } = self;
        let n = status.len();
        let offsets = if full {
            starts
        } else {
            compact_rows(&starts[..n], &lens, &mut cols, &mut vals)
        };
        (
            SparseMatrix::from_parts_unchecked(n, ncols, offsets, cols, vals),
            status,
        )
    }
}

/// Moves rows written at `starts[i]` with `lens[i]` entries together, in place (rows only move
/// towards the front), and returns their CSR offsets.
pub(crate) fn compact_rows(
    starts: &[usize],
    lens: &[usize],
    cols: &mut Vec<u32>,
    vals: &mut Vec<f64>,
) -> Vec<usize> {
    let mut offsets = Vec::with_capacity(lens.len() + 1);
    offsets.push(0usize);
    let mut write = 0;
    for (&start, &len) in starts.iter().zip(lens) {
        cols.copy_within(start..start + len, write);
        vals.copy_within(start..start + len, write);
        write += len;
        offsets.push(write);
    }
    cols.truncate(write);
    vals.truncate(write);
    offsets
}

/// Sorts a row by column and sums repeated columns, in place; returns the merged length. Sorting
/// packed `(column, slot)` integers is several times faster than sorting the pairs.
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

/// Sorts rows of distinct columns by placing each entry at its rank (the number of smaller columns),
/// counted in SIMD lanes: no branches and no moves, several times fewer instructions than a
/// comparison sort on the 13 to 19 columns of a two-ring row. Equal columns are detected, not
/// merged: the ranks then sum to less than `0 + 1 + … + (n − 1)`. Where the processor has AVX2
/// (checked once, when the ranker is made), the lanes are eight wide instead of four; the ranks,
/// integers, are the same either way.
pub(crate) struct Ranker {
    /// Ranks of rows longer than [`Ranker::WIDEST`].
    ranks: Vec<i32>,
    avx2: bool,
}

impl Default for Ranker {
    fn default() -> Self {
        Self {
            ranks: Vec::new(),
            avx2: has_avx2(),
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn has_avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

#[cfg(not(target_arch = "x86_64"))]
fn has_avx2() -> bool {
    false
}

impl Ranker {
    /// The ranker without AVX2, to test both paths on one machine.
    #[cfg(test)]
    fn portable() -> Self {
        Self {
            ranks: Vec::new(),
            avx2: false,
        }
    }

    /// Writes `(cols[k], vals[k])` into `out_cols`/`out_vals` (of the same length) sorted by column;
    /// returns `false`, having written nothing, when two columns are equal.
    pub(crate) fn place(
        &mut self,
        cols: &[u32],
        vals: &[f64],
        out_cols: &mut [u32],
        out_vals: &mut [f64],
    ) -> bool {
        let n = cols.len();
        debug_assert!(vals.len() == n && out_cols.len() == n && out_vals.len() == n);
        // With the number of eight-column chunks known at compile time, keys and ranks stay in
        // registers.
        match n.div_ceil(8) {
            0 => true,
            1 => self.place_in::<1>(cols, vals, out_cols, out_vals),
            2 => self.place_in::<2>(cols, vals, out_cols, out_vals),
            3 => self.place_in::<3>(cols, vals, out_cols, out_vals),
            4 => self.place_in::<4>(cols, vals, out_cols, out_vals),
            5 => self.place_in::<5>(cols, vals, out_cols, out_vals),
            6 => self.place_in::<6>(cols, vals, out_cols, out_vals),
            _ => {
                let mut ranks = std::mem::take(&mut self.ranks);
                ranks.clear();
                self.long_ranks(cols, &mut ranks);
                let placed = scatter(&ranks, cols, vals, out_cols, out_vals);
                self.ranks = ranks;
                placed
            }
        }
    }

    /// Rows longer than this are ranked by a comparison sort: counting is quadratic in the row's
    /// length, which rows next to a vertex of high valence make large (a two-ring row next to a
    /// vertex of valence 10,000 has 10,000 columns).
    const COUNTED: usize = 512;

    /// The ranks of rows longer than 48 columns: counted in chunks up to [`Ranker::COUNTED`]
    /// columns, by sorting above. Equal columns get equal ranks, which [`scatter`] detects.
    fn long_ranks(&mut self, cols: &[u32], out: &mut Vec<i32>) {
        if cols.len() <= Self::COUNTED {
            for part in cols.chunks(48) {
                out.extend_from_slice(&self.rank::<6>(part, cols).as_flattened()[..part.len()]);
            }
            return;
        }
        let mut keys: Vec<u64> = cols
            .iter()
            .enumerate()
            .map(|(k, &c)| (u64::from(c) << 32) | k as u64)
            .collect();
        keys.sort_unstable();
        let at = out.len();
        out.resize(at + cols.len(), 0);
        let mut rank = 0;
        for (r, pair) in keys.iter().enumerate() {
            if r > 0 && (keys[r - 1] >> 32) != (pair >> 32) {
                rank = r as i32;
            }
            out[at + (*pair as u32 as usize)] = rank;
        }
    }

    /// Appends to `out` the rank of each of the distinct `cols` among them (its position once
    /// sorted).
    pub(crate) fn ranks(&mut self, cols: &[u32], out: &mut Vec<i32>) {
        let n = cols.len();
        let mut push = |r: &[i32]| out.extend_from_slice(&r[..n]);
        match n.div_ceil(8) {
            0 => {}
            1 => push(self.rank::<1>(cols, cols).as_flattened()),
            2 => push(self.rank::<2>(cols, cols).as_flattened()),
            3 => push(self.rank::<3>(cols, cols).as_flattened()),
            4 => push(self.rank::<4>(cols, cols).as_flattened()),
            _ => self.long_ranks(cols, out),
        }
    }

    /// [`Ranker::place`] for rows of at most `8C` columns.
    #[inline(always)]
    fn place_in<const C: usize>(
        &self,
        cols: &[u32],
        vals: &[f64],
        out_cols: &mut [u32],
        out_vals: &mut [f64],
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: AVX2 was detected when the ranker was made.
            return unsafe { place_avx2::<C>(cols, vals, out_cols, out_vals) };
        }
        let ranks = self.rank::<C>(cols, cols);
        scatter(
            &ranks.as_flattened()[..cols.len()],
            cols,
            vals,
            out_cols,
            out_vals,
        )
    }

    /// The ranks among `all` of the columns `part` (at most `8C`); lanes past `part` are padding.
    #[inline(always)]
    fn rank<const C: usize>(&self, part: &[u32], all: &[u32]) -> [[i32; 8]; C] {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: AVX2 was detected when the ranker was made.
            return unsafe { rank_avx2::<C>(part, all) };
        }
        rank_portable::<C>(part, all)
    }
}

/// Writes each entry at its rank, unless the ranks show a repeated column.
#[inline(always)]
fn scatter(
    ranks: &[i32],
    cols: &[u32],
    vals: &[f64],
    out_cols: &mut [u32],
    out_vals: &mut [f64],
) -> bool {
    let n = cols.len();
    let total: usize = ranks.iter().map(|&r| r as usize).sum();
    if total != n * n.saturating_sub(1) / 2 {
        return false;
    }
    for ((&r, &c), &v) in ranks.iter().zip(cols).zip(vals) {
        out_cols[r as usize] = c;
        out_vals[r as usize] = v;
    }
    true
}

/// Flipping the top bit orders u32 as i32 (vector compares are signed). Padding lanes, at
/// i32::MAX, are greater than every column (columns are below u32::MAX).
#[inline(always)]
fn padded_keys<const C: usize>(part: &[u32]) -> [[i32; 8]; C] {
    let mut keys = [[i32::MAX; 8]; C];
    for (key, &c) in keys.as_flattened_mut().iter_mut().zip(part) {
        *key = (c ^ 0x8000_0000) as i32;
    }
    keys
}

/// Lane `k` counts the columns of `all` smaller than `part[k]`, four lanes to a vector.
#[inline(always)]
fn rank_portable<const C: usize>(part: &[u32], all: &[u32]) -> [[i32; 8]; C] {
    use wide::{i32x4, CmpGt};
    let keys = padded_keys::<C>(part);
    let mut lo = [i32x4::ZERO; C];
    let mut hi = [i32x4::ZERO; C];
    let split = |k: &[i32; 8]| {
        (
            i32x4::new([k[0], k[1], k[2], k[3]]),
            i32x4::new([k[4], k[5], k[6], k[7]]),
        )
    };
    let keys = keys.map(|k| split(&k));
    for &c in all {
        let c = i32x4::splat((c ^ 0x8000_0000) as i32);
        for ((l, h), (kl, kh)) in lo.iter_mut().zip(hi.iter_mut()).zip(&keys) {
            // True lanes are −1.
            *l -= kl.cmp_gt(c);
            *h -= kh.cmp_gt(c);
        }
    }
    let mut ranks = [[0i32; 8]; C];
    for ((r, l), h) in ranks.iter_mut().zip(&lo).zip(&hi) {
        r[..4].copy_from_slice(&l.to_array());
        r[4..].copy_from_slice(&h.to_array());
    }
    ranks
}

/// [`rank_portable`] eight lanes to a vector.
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rank_avx2<const C: usize>(part: &[u32], all: &[u32]) -> [[i32; 8]; C] {
    use std::arch::x86_64::{
        __m256i, _mm256_cmpgt_epi32, _mm256_loadu_si256, _mm256_set1_epi32, _mm256_setzero_si256,
        _mm256_storeu_si256, _mm256_sub_epi32,
    };
    let lanes = padded_keys::<C>(part);
    let mut keys = [_mm256_setzero_si256(); C];
    for (key, lane) in keys.iter_mut().zip(&lanes) {
        *key = _mm256_loadu_si256(lane.as_ptr().cast::<__m256i>());
    }
    let mut ranks = [_mm256_setzero_si256(); C];
    for &c in all {
        let c = _mm256_set1_epi32((c ^ 0x8000_0000) as i32);
        for (rank, key) in ranks.iter_mut().zip(&keys) {
            // True lanes are −1.
            *rank = _mm256_sub_epi32(*rank, _mm256_cmpgt_epi32(*key, c));
        }
    }
    let mut out = [[0i32; 8]; C];
    for (o, rank) in out.iter_mut().zip(&ranks) {
        _mm256_storeu_si256(o.as_mut_ptr().cast::<__m256i>(), *rank);
    }
    out
}

/// [`Ranker::place`] for `8(C − 1) < n ≤ 8C` columns on AVX2, in one pass: the keys are loaded
/// under a mask, the ranks summed in the vector lanes, and the entries placed without bounds checks
/// (a rank counts the other columns smaller than one's own, so it is below `n`).
///
/// # Safety
/// The processor must support AVX2; `vals`, `out_cols` and `out_vals` are as long as `cols`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn place_avx2<const C: usize>(
    cols: &[u32],
    vals: &[f64],
    out_cols: &mut [u32],
    out_vals: &mut [f64],
) -> bool {
    use std::arch::x86_64::{
        __m256i, _mm256_add_epi32, _mm256_blendv_epi8, _mm256_castsi256_si128, _mm256_cmpgt_epi32,
        _mm256_extracti128_si256, _mm256_maskload_epi32, _mm256_set1_epi32, _mm256_setr_epi32,
        _mm256_setzero_si256, _mm256_storeu_si256, _mm256_sub_epi32, _mm256_xor_si256,
        _mm_add_epi32, _mm_cvtsi128_si32, _mm_shuffle_epi32,
    };
    let n = cols.len();
    debug_assert!(n > 8 * (C - 1) && n <= 8 * C);
    debug_assert!(vals.len() == n && out_cols.len() == n && out_vals.len() == n);
    let flip = _mm256_set1_epi32(i32::MIN);
    let padding = _mm256_set1_epi32(i32::MAX);
    let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    // Flipping the top bit orders u32 as i32; padding lanes, at i32::MAX, are greater than every
    // column (columns are below u32::MAX) and are not read from `cols`.
    let mut keys = [_mm256_setzero_si256(); C];
    let mut flat = [[0i32; 8]; C];
    for (q, (key, out)) in keys.iter_mut().zip(flat.iter_mut()).enumerate() {
        let inside = _mm256_cmpgt_epi32(_mm256_set1_epi32((n - 8 * q) as i32), lane);
        let loaded = _mm256_maskload_epi32(cols.as_ptr().add(8 * q).cast::<i32>(), inside);
        *key = _mm256_blendv_epi8(padding, _mm256_xor_si256(loaded, flip), inside);
        _mm256_storeu_si256(out.as_mut_ptr().cast::<__m256i>(), *key);
    }
    let mut ranks = [_mm256_setzero_si256(); C];
    for &c in &flat.as_flattened()[..n] {
        let c = _mm256_set1_epi32(c);
        for (rank, key) in ranks.iter_mut().zip(&keys) {
            // True lanes are −1.
            *rank = _mm256_sub_epi32(*rank, _mm256_cmpgt_epi32(*key, c));
        }
    }
    let mut total = ranks[0];
    for rank in &ranks[1..] {
        total = _mm256_add_epi32(total, *rank);
    }
    let half = _mm_add_epi32(
        _mm256_castsi256_si128(total),
        _mm256_extracti128_si256::<1>(total),
    );
    let half = _mm_add_epi32(half, _mm_shuffle_epi32::<0b01_00_11_10>(half));
    let half = _mm_add_epi32(half, _mm_shuffle_epi32::<0b10_11_00_01>(half));
    // Padding lanes have rank n.
    let sum = _mm_cvtsi128_si32(half) as i64 - ((8 * C - n) * n) as i64;
    if sum != (n * (n - 1) / 2) as i64 {
        return false;
    }
    for (out, rank) in flat.iter_mut().zip(&ranks) {
        _mm256_storeu_si256(out.as_mut_ptr().cast::<__m256i>(), *rank);
    }
    for (k, &r) in flat.as_flattened()[..n].iter().enumerate() {
        let r = r as usize;
        debug_assert!(r < n);
        *out_cols.get_unchecked_mut(r) = *cols.get_unchecked(k);
        *out_vals.get_unchecked_mut(r) = *vals.get_unchecked(k);
    }
    true
}

/// Rows assembled by one parallel block, before they are joined: each row's length, the rows'
/// columns and values back to back, and the block's vertex statuses.
#[derive(Debug, Default)]
pub(crate) struct RowBlock {
    pub lens: Vec<usize>,
    pub cols: Vec<u32>,
    pub vals: Vec<f64>,
    pub status: Vec<VertexStatus>,
}

/// Joins blocks (in row order) into one `nrows × ncols` matrix and the vertex statuses; the copy runs
/// in parallel into arrays on huge pages, since at a million faces it moves over 100 MB.
pub(crate) fn join_blocks(
    blocks: Vec<RowBlock>,
    nrows: usize,
    ncols: usize,
) -> (SparseMatrix, Vec<VertexStatus>) {
    let mut offsets = Vec::with_capacity(nrows + 1);
    offsets.push(0usize);
    let mut acc = 0;
    for blk in &blocks {
        for &l in &blk.lens {
            acc += l;
            offsets.push(acc);
        }
    }
    let statuses: usize = blocks.iter().map(|b| b.status.len()).sum();
    let mut cols = vec![0u32; acc];
    crate::memory::advise_huge_pages(&cols);
    let mut vals = vec![0.0f64; acc];
    crate::memory::advise_huge_pages(&vals);
    let mut status = vec![VertexStatus::Valid; statuses];
    {
        let mut pieces = Vec::with_capacity(blocks.len());
        let (mut c_rest, mut v_rest, mut s_rest) = (&mut cols[..], &mut vals[..], &mut status[..]);
        for blk in &blocks {
            let (c, cr) = std::mem::take(&mut c_rest).split_at_mut(blk.cols.len());
            let (v, vr) = std::mem::take(&mut v_rest).split_at_mut(blk.vals.len());
            let (s, sr) = std::mem::take(&mut s_rest).split_at_mut(blk.status.len());
            (c_rest, v_rest, s_rest) = (cr, vr, sr);
            pieces.push((blk, c, v, s));
        }
        pieces.into_par_iter().for_each(|(blk, c, v, s)| {
            c.copy_from_slice(&blk.cols);
            v.copy_from_slice(&blk.vals);
            s.copy_from_slice(&blk.status);
        });
    }
    (
        SparseMatrix::from_parts_unchecked(nrows, ncols, offsets, cols, vals),
        status,
    )
}

/// Sorts a short row by column, moving values along (insertion sort: rows hold a one-ring, and on
/// them it beat a branch-free rank placement).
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

#[cfg(test)]
mod tests {
    use super::Ranker;
    use rand::{seq::SliceRandom, Rng, SeedableRng};

    #[test]
    fn ranker_sorts_distinct_columns_and_refuses_repeats() {
        // The detected path (AVX2 where the processor has it) and the portable one.
        for mut ranker in [Ranker::default(), Ranker::portable()] {
            check_ranker(&mut ranker);
        }
    }

    fn check_ranker(ranker: &mut Ranker) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for n in (0..150).chain([511, 512, 513, 700, 2000]) {
            // Distinct columns across the whole u32 range (the top bit is where signed lanes
            // would go wrong), shuffled, with values that travel along.
            let mut cols: Vec<u32> = (0..n as u32)
                .map(|k| k.wrapping_mul(0x9E37_79B9) ^ (k << 31))
                .map(|c| c.min(u32::MAX - 1))
                .collect();
            cols.sort_unstable();
            cols.dedup();
            cols.shuffle(&mut rng);
            let vals: Vec<f64> = cols.iter().map(|&c| f64::from(c) * 0.5).collect();
            let len = cols.len();
            let (mut oc, mut ov) = (vec![0u32; len], vec![0.0; len]);
            assert!(ranker.place(&cols, &vals, &mut oc, &mut ov), "n = {n}");
            let mut want = cols.clone();
            want.sort_unstable();
            assert_eq!(oc, want, "n = {n}");
            assert!(oc.iter().zip(&ov).all(|(&c, &v)| v == f64::from(c) * 0.5));
            if len >= 2 {
                // One column repeated: refused, and nothing written.
                let mut repeated = cols.clone();
                let (a, b) = (rng.gen_range(0..len), rng.gen_range(0..len));
                if a != b {
                    repeated[a] = repeated[b];
                    let (mut rc, mut rv) = (vec![7u32; len], vec![7.0; len]);
                    assert!(!ranker.place(&repeated, &vals, &mut rc, &mut rv), "n = {n}");
                    assert!(rc.iter().all(|&c| c == 7) && rv.iter().all(|&v| v == 7.0));
                }
            }
        }
    }
}
