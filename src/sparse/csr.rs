//! The compressed-sparse-row matrix every operator is assembled into and applied from.
//!
//! Written by hand because assembly fills rows in place, block by block in parallel, and the C ABI
//! hands these exact arrays to callers. Row offsets and column indices are both `u32`, the one index
//! type faer's sparse views need, so [`SparseMatrix::as_faer`] lends the arrays without a copy.

use std::sync::Arc;

use rayon::prelude::*;

use crate::error::{Error, Result};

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
    pub row_offsets: Vec<u32>,
    pub col_indices: Vec<u32>,
}

impl SparseMatrix {
    /// Builds a matrix from CSR arrays, checking their consistency.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] or [`Error::InvalidOption`] when the arrays are not a valid CSR matrix
    /// or its size exceeds what a `u32`-indexed matrix holds (more than `u32::MAX` entries, or more
    /// than `i32::MAX` rows or columns, which faer's views index as `i32`).
    pub fn from_csr(
        nrows: usize,
        ncols: usize,
        row_offsets: Vec<u32>,
        col_indices: Vec<u32>,
        values: Vec<f64>,
    ) -> Result<Self> {
        check_size(nrows, ncols, values.len())?;
        if row_offsets.len() != nrows + 1 {
            return Err(Error::LengthMismatch {
                what: "row_offsets",
                expected: nrows + 1,
                found: row_offsets.len(),
            });
        }
        if col_indices.len() != values.len()
            || row_offsets[nrows] as usize != values.len()
            || row_offsets[0] != 0
        {
            return Err(Error::LengthMismatch {
                what: "col_indices/values",
                expected: row_offsets[nrows] as usize,
                found: values.len(),
            });
        }
        for r in 0..nrows {
            let (s, e) = (row_offsets[r] as usize, row_offsets[r + 1] as usize);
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

    /// Builds without checks; callers guarantee sorted, in-range columns and sizes that passed
    /// [`check_size`].
    pub(crate) fn from_parts_unchecked(
        nrows: usize,
        ncols: usize,
        row_offsets: Vec<u32>,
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
    pub fn row_offsets(&self) -> &[u32] {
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
        let (s, e) = self.span(r);
        (&self.structure.col_indices[s..e], &self.values[s..e])
    }

    /// Row `r`'s range in the column and value arrays.
    #[inline]
    fn span(&self, r: usize) -> (usize, usize) {
        let offsets = &self.structure.row_offsets;
        (offsets[r] as usize, offsets[r + 1] as usize)
    }

    /// `y[r] = row(cols, vals)` with row `r`'s columns and values, for every row (`y.len() == nrows`),
    /// in parallel blocks of rows.
    #[inline]
    fn rows_into<T: Send>(&self, y: &mut [T], row: impl Fn(&[u32], &[f64]) -> T + Sync) {
        const CHUNK: usize = 2048;
        y.par_chunks_mut(CHUNK).enumerate().for_each(|(b, ys)| {
            let r0 = b * CHUNK;
            for (k, yr) in ys.iter_mut().enumerate() {
                let (s, e) = self.span(r0 + k);
                // Slices first, so the loop carries one bounds check (the gather) per entry.
                *yr = row(&self.structure.col_indices[s..e], &self.values[s..e]);
            }
        });
    }

    /// The entry at `(r, c)`, zero when not stored.
    pub fn get(&self, r: usize, c: usize) -> f64 {
        let (cols, vals) = self.row(r);
        cols.binary_search(&(c as u32)).map_or(0.0, |k| vals[k])
    }

    /// Memory held by the arrays, in bytes (a shared structure counted in full).
    pub fn heap_bytes(&self) -> usize {
        self.structure.row_offsets.len() * 4
            + self.structure.col_indices.len() * 4
            + self.values.len() * 8
    }

    /// `y = A x` for a scalar field.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `x` or `y` has the wrong length.
    pub fn apply_into(&self, x: &[f64], y: &mut [f64]) -> Result<()> {
        crate::error::check_len("x", self.ncols, x.len())?;
        crate::error::check_len("y", self.nrows, y.len())?;
        self.rows_into(y, |cols, vals| {
            let mut acc = 0.0;
            for (&c, &w) in cols.iter().zip(vals) {
                acc += w * x[c as usize];
            }
            acc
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
        crate::error::check_len("x", self.ncols, x.len())?;
        crate::error::check_len("y", self.nrows, y.len())?;
        self.rows_into(y, |cols, vals| {
            let mut acc = [0.0; 3];
            for (&c, &w) in cols.iter().zip(vals) {
                let p = x[c as usize];
                acc[0] += w * p[0];
                acc[1] += w * p[1];
                acc[2] += w * p[2];
            }
            acc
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

    /// The row offsets, column indices and values, moved out without a copy unless another matrix
    /// shares the structure (then the structure is copied).
    pub fn into_raw_parts(self) -> (Vec<u32>, Vec<u32>, Vec<f64>) {
        let structure = Arc::try_unwrap(self.structure).unwrap_or_else(|shared| (*shared).clone());
        (structure.row_offsets, structure.col_indices, self.values)
    }

    /// The matrix as faer's borrowed CSR view, without a copy (`.to_owned()` gives faer's own).
    pub fn as_faer(&self) -> faer::sparse::SparseRowMatRef<'_, u32, f64> {
        // SAFETY: the offsets are non-decreasing and end at the number of entries, each row's
        // columns are sorted and below `ncols`, and the dimensions fit faer's signed `u32` index
        // (`check_size`), as every constructor guarantees.
        let symbolic = unsafe {
            faer::sparse::SymbolicSparseRowMatRef::new_unchecked(
                self.nrows,
                self.ncols,
                &self.structure.row_offsets,
                None,
                &self.structure.col_indices,
            )
        };
        faer::sparse::SparseRowMatRef::new(symbolic, &self.values)
    }

    /// The transpose.
    pub fn transpose(&self) -> SparseMatrix {
        let mut counts = vec![0u32; self.ncols + 1];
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
                cols[*slot as usize] = r as u32;
                vals[*slot as usize] = v;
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

/// Whether a matrix of `nrows × ncols` with `nnz` entries can be stored: offsets and columns are
/// `u32`, and faer's views index rows and columns with the signed `i32`.
///
/// # Errors
/// [`Error::InvalidOption`] naming the size that does not fit.
pub(crate) fn check_size(nrows: usize, ncols: usize, nnz: usize) -> Result<()> {
    let dimension = i32::MAX as usize;
    let message = if nnz > u32::MAX as usize {
        format!("{nnz} stored entries exceed the u32 index range")
    } else if nrows.max(ncols) > dimension {
        format!("{nrows} × {ncols} exceeds {dimension} rows or columns")
    } else {
        return Ok(());
    };
    Err(Error::InvalidOption {
        name: "matrix size",
        message,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_faer_view_lends_the_arrays_and_reads_the_same_entries() {
        // [[1, 0, 2], [0, 0, 0], [0, 3, 4]]: an empty row in the middle.
        let m = SparseMatrix::from_csr(
            3,
            3,
            vec![0, 2, 2, 4],
            vec![0, 2, 1, 2],
            vec![1., 2., 3., 4.],
        )
        .unwrap();
        let view = m.as_faer();
        assert_eq!(view.symbolic().row_ptr().as_ptr(), m.row_offsets().as_ptr());
        assert_eq!(view.symbolic().col_idx().as_ptr(), m.col_indices().as_ptr());
        assert_eq!(view.val().as_ptr(), m.values().as_ptr());
        let dense = view.to_dense();
        for r in 0..3 {
            for c in 0..3 {
                assert_eq!(dense[(r, c)], m.get(r, c), "({r}, {c})");
            }
        }
    }

    #[test]
    fn sizes_past_the_index_types_are_typed_errors() {
        let too_many = u32::MAX as usize + 1;
        for (rows, cols, nnz, named) in [
            (10, 10, too_many, too_many),
            (i32::MAX as usize + 1, 1, 0, i32::MAX as usize + 1),
            (1, i32::MAX as usize + 1, 0, i32::MAX as usize + 1),
        ] {
            match check_size(rows, cols, nnz) {
                Err(Error::InvalidOption { name, message }) => {
                    assert_eq!(name, "matrix size");
                    assert!(message.contains(&named.to_string()), "{message}");
                }
                other => panic!("{rows} × {cols}, {nnz} entries: {other:?}"),
            }
        }
        assert!(check_size(i32::MAX as usize, i32::MAX as usize, u32::MAX as usize).is_ok());
        // from_csr refuses offsets that do not end at the number of values.
        assert!(SparseMatrix::from_csr(1, 1, vec![0, 2], vec![0], vec![1.0]).is_err());
    }
}
