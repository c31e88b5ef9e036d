//! A compressed-sparse-row matrix: the form every operator is assembled into and applied from.
//!
//! Written by hand because assembly fills rows in place, block by block in parallel, and the
//! C ABI hands these exact arrays to callers; [`SparseMatrix::to_faer`] converts for factorisation.

use rayon::prelude::*;

use crate::error::{Error, Result};

/// CSR matrix with `u32` column indices; within a row, columns are strictly increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseMatrix {
    nrows: usize,
    ncols: usize,
    row_offsets: Vec<usize>,
    col_indices: Vec<u32>,
    values: Vec<f64>,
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
        Ok(Self {
            nrows,
            ncols,
            row_offsets,
            col_indices,
            values,
        })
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
            row_offsets,
            col_indices,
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
        &self.row_offsets
    }

    /// Column indices, row by row.
    pub fn col_indices(&self) -> &[u32] {
        &self.col_indices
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
        let (s, e) = (self.row_offsets[r], self.row_offsets[r + 1]);
        (&self.col_indices[s..e], &self.values[s..e])
    }

    /// The entry at `(r, c)`, zero when not stored.
    pub fn get(&self, r: usize, c: usize) -> f64 {
        let (cols, vals) = self.row(r);
        cols.binary_search(&(c as u32)).map_or(0.0, |k| vals[k])
    }

    /// Memory held by the arrays, in bytes.
    pub fn heap_bytes(&self) -> usize {
        self.row_offsets.len() * std::mem::size_of::<usize>()
            + self.col_indices.len() * 4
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
                let (s, e) = (self.row_offsets[r], self.row_offsets[r + 1]);
                let mut acc = 0.0;
                for idx in s..e {
                    acc += self.values[idx] * x[self.col_indices[idx] as usize];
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
                let (s, e) = (self.row_offsets[r], self.row_offsets[r + 1]);
                let mut acc = [0.0; 3];
                for idx in s..e {
                    let w = self.values[idx];
                    let p = x[self.col_indices[idx] as usize];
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
        for &c in &self.col_indices {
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
