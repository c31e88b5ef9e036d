//! A sparse direct solver that factorises a pattern once and refactors numerically: the repeated
//! work of every semi-implicit flow step.
//!
//! The matrix is handed over as CSR arrays (`row_offsets`, sorted `cols`, `values`). A symmetric
//! positive definite matrix is factorised by faer's sparse Cholesky (CSR = CSC for a symmetric
//! matrix, and only its lower half is read); any other by faer's sparse LU applied to the
//! transpose (CSR of `A` is CSC of `Aᵀ`), solved with `Aᵀᵀ`. The symbolic analysis (fill-reducing
//! ordering, elimination tree, supernodes) is kept as long as the pattern stays the same; a new
//! pattern, or a Cholesky that finds the matrix not positive definite, triggers a new analysis.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Side};

use crate::error::{Error, Result};

/// Which factorisation a [`SparseSolver`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factorization {
    /// Sparse Cholesky `LLᵀ` (symmetric positive definite systems).
    Cholesky,
    /// Sparse LU with partial pivoting (any non-singular system).
    Lu,
}

impl Factorization {
    /// A short lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Factorization::Cholesky => "cholesky",
            Factorization::Lu => "lu",
        }
    }
}

/// Below this size minimum degree (faer's AMD) orders the Cholesky systems; above it nested
/// dissection, whose fill is similar on surface meshes at a fraction of the ordering time and
/// whose large separator blocks suit the parallel dense kernels.
const NESTED_DISSECTION_MIN: usize = 20_000;

enum Symbolic {
    Llt(Box<SymbolicCholesky<usize>>),
    Lu(Box<SymbolicLu<usize>>),
}

/// How many parts faer's dense kernels split their work into: a number fixed here rather than the
/// thread pool's size, since the split decides the order of the sums and so the last bits of the
/// result. With it a flow gives the same bytes on any number of threads (the pool still runs the
/// parts in parallel); the global setting still turns parallelism off.
const PARALLEL_PARTS: usize = 8;

fn parallelism() -> faer::Par {
    match faer::get_global_parallelism() {
        faer::Par::Seq => faer::Par::Seq,
        _ => faer::Par::rayon(PARALLEL_PARTS),
    }
}

// Boxing would save stack space for an object that exists once per solver: not worth the indirection.
#[allow(clippy::large_enum_variant)]
enum Numeric {
    /// The values of `L`, laid out by the symbolic factorisation.
    Llt,
    Lu(NumericLu<usize, f64>),
}

/// Factorises square sparse systems that share one pattern: symbolic analysis once, numeric
/// factorisation per call of [`SparseSolver::factorize`].
pub struct SparseSolver {
    n: usize,
    row_offsets: Vec<usize>,
    cols: Vec<usize>,
    symbolic: Option<(Factorization, Symbolic)>,
    numeric: Option<Numeric>,
    symbolic_count: usize,
    /// The Cholesky factor's values, reused across numeric factorisations.
    l_values: Vec<f64>,
    /// Scratch of the numeric factorisation, reused across calls, and its size.
    scratch: (MemBuffer, usize),
}

impl std::fmt::Debug for SparseSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseSolver")
            .field("n", &self.n)
            .field("nnz", &self.cols.len())
            .field("factorization", &self.factorization())
            .field("symbolic_count", &self.symbolic_count)
            .finish()
    }
}

impl Default for SparseSolver {
    fn default() -> Self {
        Self::new()
    }
}

impl SparseSolver {
    /// An empty solver; the first [`SparseSolver::factorize`] analyses the pattern.
    pub fn new() -> Self {
        Self {
            n: 0,
            row_offsets: Vec::new(),
            cols: Vec::new(),
            symbolic: None,
            numeric: None,
            symbolic_count: 0,
            l_values: Vec::new(),
            scratch: (MemBuffer::new(StackReq::EMPTY), 0),
        }
    }

    /// How many symbolic analyses were done so far (1 when the pattern never changed).
    pub fn symbolic_count(&self) -> usize {
        self.symbolic_count
    }

    /// The factorisation in use, once one was computed.
    pub fn factorization(&self) -> Option<Factorization> {
        self.symbolic.as_ref().map(|s| s.0)
    }

    /// Factorises the `n × n` matrix given in CSR form. `symmetric` promises that the matrix is
    /// symmetric (and asks for Cholesky); when Cholesky fails it falls back to LU.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] for inconsistent arrays, [`Error::FactorizationFailed`] when the
    /// matrix is singular.
    pub fn factorize(
        &mut self,
        n: usize,
        row_offsets: &[usize],
        cols: &[usize],
        values: &[f64],
        symmetric: bool,
    ) -> Result<()> {
        if row_offsets.len() != n + 1 || row_offsets[n] != cols.len() || cols.len() != values.len()
        {
            return Err(Error::LengthMismatch {
                what: "system matrix",
                expected: row_offsets.last().copied().unwrap_or(0),
                found: values.len(),
            });
        }
        let wanted = if symmetric {
            Factorization::Cholesky
        } else {
            Factorization::Lu
        };
        let same_pattern = self.n == n && self.row_offsets == row_offsets && self.cols == cols;
        let same_kind = self.symbolic.as_ref().map(|s| s.0) == Some(wanted);
        if !(same_pattern && same_kind) {
            self.n = n;
            self.row_offsets.clear();
            self.row_offsets.extend_from_slice(row_offsets);
            self.cols.clear();
            self.cols.extend_from_slice(cols);
            self.analyse(wanted)?;
        }
        self.numeric = None;
        let result = self.numeric_factorize(values);
        match result {
            Err(_) if wanted == Factorization::Cholesky => {
                // Not positive definite after all (e.g. a scheme with negative weights): LU.
                self.analyse(Factorization::Lu)?;
                self.numeric_factorize(values)
            }
            r => r,
        }
    }

    fn pattern(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.row_offsets, None, &self.cols)
    }

    fn analyse(&mut self, kind: Factorization) -> Result<()> {
        let pattern = self.pattern();
        let symbolic = match kind {
            Factorization::Cholesky if self.n >= NESTED_DISSECTION_MIN => {
                let order =
                    super::ordering::nested_dissection(self.n, &self.row_offsets, &self.cols);
                let mut inverse = vec![0usize; self.n];
                for (k, &v) in order.iter().enumerate() {
                    inverse[v] = k;
                }
                factorize_symbolic_cholesky(
                    pattern,
                    Side::Lower,
                    SymmetricOrdering::Custom(PermRef::new_checked(&order, &inverse, self.n)),
                    CholeskySymbolicParams::default(),
                )
                .map(|s| Symbolic::Llt(Box::new(s)))
            }
            Factorization::Cholesky => factorize_symbolic_cholesky(
                pattern,
                Side::Lower,
                SymmetricOrdering::Amd,
                CholeskySymbolicParams::default(),
            )
            .map(|s| Symbolic::Llt(Box::new(s))),
            Factorization::Lu => factorize_symbolic_lu(pattern, Default::default())
                .map(|s| Symbolic::Lu(Box::new(s))),
        }
        .map_err(|e| Error::FactorizationFailed {
            message: format!("symbolic analysis: {e:?}"),
        })?;
        self.symbolic = Some((kind, symbolic));
        self.symbolic_count += 1;
        Ok(())
    }

    fn numeric_factorize(&mut self, values: &[f64]) -> Result<()> {
        let pattern = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.row_offsets,
            None,
            &self.cols,
        );
        let mat = SparseColMatRef::new(pattern, values);
        let par = parallelism();
        let numeric = match &self.symbolic {
            Some((_, Symbolic::Llt(s))) => {
                self.l_values.clear();
                self.l_values.resize(s.len_val(), 0.0);
                let req = s.factorize_numeric_llt_scratch::<f64>(par, Default::default());
                grow(&mut self.scratch, req);
                s.factorize_numeric_llt::<f64>(
                    &mut self.l_values,
                    mat,
                    Side::Lower,
                    Default::default(),
                    par,
                    MemStack::new(&mut self.scratch.0),
                    Default::default(),
                )
                .map(|_| Numeric::Llt)
                .map_err(|e| format!("{e:?}"))
            }
            Some((_, Symbolic::Lu(s))) => {
                let mut numeric = NumericLu::new();
                let req = s.factorize_numeric_lu_scratch::<f64>(par, Default::default());
                grow(&mut self.scratch, req);
                let done = s
                    .factorize_numeric_lu::<f64>(
                        &mut numeric,
                        mat,
                        par,
                        MemStack::new(&mut self.scratch.0),
                        Default::default(),
                    )
                    .map(|_| ())
                    .map_err(|e| format!("{e:?}"));
                done.map(|()| Numeric::Lu(numeric))
            }
            None => Err("no symbolic factorisation".to_string()),
        }
        .map_err(|message| Error::FactorizationFailed { message })?;
        self.numeric = Some(numeric);
        Ok(())
    }

    /// Solves `A X = B` in place for `ncols` right-hand sides stored column after column in `rhs`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `rhs` is not `n · ncols` long, [`Error::FactorizationFailed`]
    /// when nothing was factorised, or the solution is not finite (a numerically singular system).
    pub fn solve_in_place(&self, rhs: &mut [f64], ncols: usize) -> Result<()> {
        if rhs.len() != self.n * ncols {
            return Err(Error::LengthMismatch {
                what: "right-hand side",
                expected: self.n * ncols,
                found: rhs.len(),
            });
        }
        let b = MatMut::from_column_major_slice_mut(rhs, self.n, ncols);
        match &self.numeric {
            Some(Numeric::Llt) => {
                let Some((_, Symbolic::Llt(s))) = &self.symbolic else {
                    unreachable!("a Cholesky factor has a Cholesky analysis")
                };
                let par = parallelism();
                let mut scratch = MemBuffer::new(s.solve_in_place_scratch::<f64>(ncols, par));
                LltRef::new(s, &self.l_values).solve_in_place_with_conj(
                    Conj::No,
                    b,
                    par,
                    MemStack::new(&mut scratch),
                );
            }
            // The stored pattern is CSC of Aᵀ, so A x = b is the transposed solve.
            Some(Numeric::Lu(f)) => {
                let Some((_, Symbolic::Lu(s))) = &self.symbolic else {
                    unreachable!("an LU factor has an LU analysis")
                };
                let par = parallelism();
                let mut scratch =
                    MemBuffer::new(s.solve_transpose_in_place_scratch::<f64>(ncols, par));
                LuRef::new_unchecked(s, f).solve_transpose_in_place_with_conj(
                    Conj::No,
                    b,
                    par,
                    MemStack::new(&mut scratch),
                );
            }
            None => {
                return Err(Error::FactorizationFailed {
                    message: "solve before factorisation".into(),
                })
            }
        }
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(Error::FactorizationFailed {
                message: "the solution is not finite (singular system)".into(),
            })
        }
    }
}

/// Makes `buffer` hold at least `req`.
fn grow(buffer: &mut (MemBuffer, usize), req: StackReq) {
    let bytes = req.unaligned_bytes_required();
    if buffer.1 < bytes {
        *buffer = (MemBuffer::new(req), bytes);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3×3 SPD tridiagonal system and a non-symmetric one, against hand-solved answers.
    #[test]
    fn solves_small_systems() {
        // [[4,1,0],[1,4,1],[0,1,4]] x = [1,2,3]  →  x = (1/56)[ 6, 32... ] checked by residual.
        let ro = [0, 2, 5, 7];
        let cols = [0, 1, 0, 1, 2, 1, 2];
        let vals = [4.0, 1.0, 1.0, 4.0, 1.0, 1.0, 4.0];
        let mut s = SparseSolver::new();
        s.factorize(3, &ro, &cols, &vals, true).unwrap();
        assert_eq!(s.factorization(), Some(Factorization::Cholesky));
        let mut b = [1.0, 2.0, 3.0];
        s.solve_in_place(&mut b, 1).unwrap();
        let r = [
            4.0 * b[0] + b[1] - 1.0,
            b[0] + 4.0 * b[1] + b[2] - 2.0,
            b[1] + 4.0 * b[2] - 3.0,
        ];
        assert!(r.iter().all(|v| v.abs() < 1e-12), "{r:?}");
        // Refactor with new values, same pattern: no new analysis.
        let vals2 = [5.0, 1.0, 1.0, 5.0, 1.0, 1.0, 5.0];
        s.factorize(3, &ro, &cols, &vals2, true).unwrap();
        assert_eq!(s.symbolic_count(), 1);
        // Non-symmetric: [[2,1,0],[0,3,1],[1,0,4]].
        let ro = [0, 2, 4, 6];
        let cols = [0, 1, 1, 2, 0, 2];
        let vals = [2.0, 1.0, 3.0, 1.0, 1.0, 4.0];
        let mut lu = SparseSolver::new();
        lu.factorize(3, &ro, &cols, &vals, false).unwrap();
        let mut b = [3.0, 4.0, 5.0]; // x = (1, 1, 1)
        lu.solve_in_place(&mut b, 1).unwrap();
        assert!(b.iter().all(|v| (v - 1.0).abs() < 1e-12), "{b:?}");
    }

    /// A system large enough for the nested dissection ordering (`4I − grid Laplacian` on a
    /// 150 × 150 grid), checked by its residual.
    #[test]
    fn solves_a_large_system_ordered_by_nested_dissection() {
        let w = 150usize;
        let n = w * w;
        assert!(n >= NESTED_DISSECTION_MIN);
        let (mut ro, mut cols, mut vals) = (vec![0], Vec::new(), Vec::new());
        for i in 0..n {
            let (x, y) = (i % w, i / w);
            let mut row = vec![(i, 8.0)];
            for (ok, j) in [
                (y > 0, i.wrapping_sub(w)),
                (x > 0, i.wrapping_sub(1)),
                (x + 1 < w, i + 1),
                (y + 1 < w, i + w),
            ] {
                if ok {
                    row.push((j, -1.0));
                }
            }
            row.sort_by_key(|e| e.0);
            cols.extend(row.iter().map(|e| e.0));
            vals.extend(row.iter().map(|e| e.1));
            ro.push(cols.len());
        }
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
        let mut s = SparseSolver::new();
        s.factorize(n, &ro, &cols, &vals, true).unwrap();
        assert_eq!(s.factorization(), Some(Factorization::Cholesky));
        let mut x = b.clone();
        s.solve_in_place(&mut x, 1).unwrap();
        let worst = (0..n)
            .map(|i| {
                let ax: f64 = (ro[i]..ro[i + 1]).map(|k| vals[k] * x[cols[k]]).sum();
                (ax - b[i]).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-10, "residual {worst}");
    }
}
