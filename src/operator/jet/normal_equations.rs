//! The weighted normal equations `M c = r` of a jet fit (`M = Σ ω b bᵀ`, at most 15 unknowns) on the
//! stack. For monomials `b = (x^a y^b)`, `M` holds only the 45 moments `Σ ω x^p y^q`, `p + q ≤ 2d`
//! (entry `((a, b), (a', b'))` is the moment `(a + a', b + b')`), so a sample costs 45 + 15 products
//! instead of a rank-1 update of 120. Then an in-place Cholesky factor, solves by substitution and
//! LAPACK's `dpocon`-style estimate of the reciprocal 1-norm condition number (a step of Hager's
//! method with Higham's safeguard): no inverse is ever formed.
#![allow(clippy::needless_range_loop)]

/// Most unknowns: the 15 coefficients of a degree-4 jet.
pub(super) const MAX: usize = 15;

/// A vector of at most [`MAX`] entries.
pub(super) type Vector = [f64; MAX];

/// Exponents `(a, b)` of the monomials `x^a y^b`, by total degree then falling `a`.
pub(super) const EXPONENTS: [(usize, usize); MAX] = [
    (0, 0),
    (1, 0),
    (0, 1),
    (2, 0),
    (1, 1),
    (0, 2),
    (3, 0),
    (2, 1),
    (1, 2),
    (0, 3),
    (4, 0),
    (3, 1),
    (2, 2),
    (1, 3),
    (0, 4),
];

/// The weighted moments of the samples of a degree-`D` fit: `Σ ω x^p y^q` (`p + q ≤ 2D`) and
/// `Σ ω z x^p y^q` (`p + q ≤ D`).
pub(super) struct Moments<const D: usize> {
    m: [[f64; 9]; 9],
    rhs: [[f64; 5]; 5],
}

impl<const D: usize> Moments<D> {
    pub(super) fn new() -> Self {
        Self {
            m: [[0.0; 9]; 9],
            rhs: [[0.0; 5]; 5],
        }
    }

    /// Adds the sample `(x, y, z)` with weight `w`.
    #[inline(always)]
    pub(super) fn add(&mut self, x: f64, y: f64, z: f64, w: f64) {
        let mut wx = [w; 9];
        let mut yp = [1.0; 9];
        for e in 1..=2 * D {
            wx[e] = wx[e - 1] * x;
            yp[e] = yp[e - 1] * y;
        }
        for p in 0..=2 * D {
            for q in 0..=2 * D - p {
                self.m[p][q] += wx[p] * yp[q];
            }
        }
        for p in 0..=D {
            let wzx = wx[p] * z;
            for q in 0..=D - p {
                self.rhs[p][q] += wzx * yp[q];
            }
        }
    }

    /// The normal equations over the `(D + 1)(D + 2)/2` monomials of degree ≤ `D`.
    pub(super) fn equations(&self) -> NormalEquations {
        let n = (D + 1) * (D + 2) / 2;
        let mut eq = NormalEquations::new(n);
        for r in 0..n {
            let (a, b) = EXPONENTS[r];
            for c in 0..=r {
                let (a2, b2) = EXPONENTS[c];
                eq.a[r][c] = self.m[a + a2][b + b2];
            }
            eq.rhs[r] = self.rhs[a][b];
        }
        eq
    }
}

/// `M` and `r` of a fit with `n` unknowns while samples are added; after [`Self::factor`], the
/// Cholesky factor `L` of `M` in the lower triangle.
#[derive(Clone)]
pub(super) struct NormalEquations {
    n: usize,
    /// Row-major; only `a[r][c]`, `c ≤ r`, is used.
    a: [[f64; MAX]; MAX],
    rhs: Vector,
}

impl NormalEquations {
    pub(super) fn new(n: usize) -> Self {
        debug_assert!(n <= MAX);
        Self {
            n,
            a: [[0.0; MAX]; MAX],
            rhs: [0.0; MAX],
        }
    }

    /// `M += w b bᵀ` (lower triangle) and `r += w z b`.
    #[cfg(test)]
    fn add(&mut self, b: &Vector, w: f64, z: f64) {
        let n = self.n;
        for r in 0..n {
            let wr = w * b[r];
            let row = &mut self.a[r];
            for c in 0..=r {
                row[c] += wr * b[c];
            }
            self.rhs[r] += wr * z;
        }
    }

    /// The 1-norm of the symmetric `M` (its largest absolute column sum).
    fn norm1(&self) -> f64 {
        let mut sums = [0.0f64; MAX];
        for r in 0..self.n {
            for c in 0..r {
                let v = self.a[r][c].abs();
                sums[c] += v;
                sums[r] += v;
            }
            sums[r] += self.a[r][r].abs();
        }
        sums[..self.n].iter().copied().fold(0.0, f64::max)
    }

    /// Factors `M = L Lᵀ` into `factor`; `None` when `M` is not (numerically) positive definite or
    /// its estimated reciprocal condition is below `min_rcond`. Returns the solution of the
    /// accumulated right-hand side.
    pub(super) fn factor_into(&mut self, min_rcond: f64, factor: &mut Factor) -> Option<Vector> {
        let positive = match self.n {
            15 => self.cholesky(factor, 15),
            10 => self.cholesky(factor, 10),
            6 => self.cholesky(factor, 6),
            n => self.cholesky(factor, n),
        };
        if !positive {
            return None;
        }
        let anorm = self.norm1();
        let (inverse_norm, solution) = factor.inverse_norm1_estimate(&self.rhs);
        let rcond = 1.0 / (anorm * inverse_norm);
        if !(rcond >= min_rcond) {
            return None;
        }
        Some(solution)
    }

    /// The Cholesky factor of `M` (`n = self.n`) into `factor`, `M` left intact; false when a
    /// pivot is not positive.
    #[inline(always)]
    fn cholesky(&self, factor: &mut Factor, n: usize) -> bool {
        let mut a = self.a;
        factor.n = n;
        // Right-looking: after column j, the trailing block holds its Schur complement; the
        // updates run along contiguous rows.
        for j in 0..n {
            let d = a[j][j];
            if !(d > 0.0) {
                return false;
            }
            let d = d.sqrt();
            let inv = 1.0 / d;
            factor.lower[j][j] = d;
            factor.upper[j][j] = d;
            factor.inv_diag[j] = inv;
            let mut column = [0.0; MAX];
            for i in j + 1..n {
                column[i] = a[i][j] * inv;
            }
            for i in j + 1..n {
                factor.lower[i][j] = column[i];
                let li = column[i];
                let row = &mut a[i];
                for k in j + 1..=i {
                    row[k] -= li * column[k];
                }
            }
            factor.upper[j][j + 1..n].copy_from_slice(&column[j + 1..n]);
        }
        true
    }
}

/// The Cholesky factor of a fit's normal matrix.
#[derive(Clone)]
pub(super) struct Factor {
    n: usize,
    /// `L`, row-major.
    lower: [[f64; MAX]; MAX],
    /// `Lᵀ`, row-major (so both substitutions run along rows).
    upper: [[f64; MAX]; MAX],
    inv_diag: [f64; MAX],
}

impl Default for Factor {
    fn default() -> Self {
        Self {
            n: 0,
            lower: [[0.0; MAX]; MAX],
            upper: [[0.0; MAX]; MAX],
            inv_diag: [0.0; MAX],
        }
    }
}

impl Factor {
    /// `M⁻¹ v` for `K` right-hand sides at once, by forward and backward substitution in
    /// column (axpy) order; entries past `n` are zero.
    pub(super) fn solve_many<const K: usize>(&self, v: [&Vector; K]) -> [Vector; K] {
        // A constant size per arm lets the compiler unroll and vectorise the substitutions.
        match self.n {
            15 => self.substitute(v, 15),
            10 => self.substitute(v, 10),
            6 => self.substitute(v, 6),
            n => self.substitute(v, n),
        }
    }

    #[inline(always)]
    fn substitute<const K: usize>(&self, v: [&Vector; K], n: usize) -> [Vector; K] {
        let mut y: [Vector; K] = [[0.0; MAX]; K];
        for k in 0..K {
            y[k][..n].copy_from_slice(&v[k][..n]);
        }
        for i in 0..n {
            let (u, inv) = (&self.upper[i], self.inv_diag[i]);
            for yk in y.iter_mut() {
                let yi = yk[i] * inv;
                yk[i] = yi;
                for r in i + 1..n {
                    yk[r] -= u[r] * yi;
                }
            }
        }
        for i in (0..n).rev() {
            let (l, inv) = (&self.lower[i], self.inv_diag[i]);
            for yk in y.iter_mut() {
                let xi = yk[i] * inv;
                yk[i] = xi;
                for r in 0..i {
                    yk[r] -= l[r] * xi;
                }
            }
        }
        y
    }

    /// `M⁻¹ v`.
    pub(super) fn solve(&self, v: &Vector) -> Vector {
        let [x] = self.solve_many([v]);
        x
    }

    /// A lower bound of `‖M⁻¹‖₁`, almost always within a small factor of it: the first step of
    /// Hager's method (LAPACK's `dlacn2`) for the symmetric `M⁻¹` — `‖M⁻¹x‖₁` for `x = 1/n` and
    /// `‖M⁻¹ sign(M⁻¹x)‖∞` — and Higham's alternating test vector; and `M⁻¹ rhs`, solved beside
    /// the first vectors. The later steps of Hager's iteration change the estimate by less than the
    /// orders of magnitude the singularity test needs.
    fn inverse_norm1_estimate(&self, rhs: &Vector) -> (f64, Vector) {
        let n = self.n;
        let mut x = [0.0; MAX];
        x[..n].fill(1.0 / n as f64);
        let mut alt = [0.0; MAX];
        for i in 0..n {
            let s = if i % 2 == 0 { 1.0 } else { -1.0 };
            alt[i] = s * (1.0 + i as f64 / (n.max(2) - 1) as f64);
        }
        let [solution, y, alt_y] = self.solve_many([rhs, &x, &alt]);
        let norm1 = |v: &Vector| v[..n].iter().map(|x| x.abs()).sum::<f64>();
        let mut sign = [0.0; MAX];
        for i in 0..n {
            sign[i] = if y[i] >= 0.0 { 1.0 } else { -1.0 };
        }
        let z = self.solve(&sign);
        let z_max = z[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let alt_estimate = 2.0 * norm1(&alt_y) / (3.0 * n as f64);
        (norm1(&y).max(z_max).max(alt_estimate), solution)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric positive definite matrix from rank-1 updates of pseudo-random vectors.
    fn system(n: usize, samples: usize, seed: u64) -> (NormalEquations, Vec<(Vector, f64, f64)>) {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut eq = NormalEquations::new(n);
        let mut rows = Vec::new();
        for _ in 0..samples {
            let mut b = [0.0; MAX];
            for v in b.iter_mut().take(n) {
                *v = next();
            }
            let (w, z) = (next() + 1.0, next());
            eq.add(&b, w, z);
            rows.push((b, w, z));
        }
        (eq, rows)
    }

    #[test]
    fn solve_matches_nalgebra_cholesky_and_inverse_norm() {
        for (n, seed) in [(6, 1), (10, 2), (15, 3), (15, 4)] {
            let (mut eq, rows) = system(n, 2 * n + 3, seed);
            let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
            let mut r = nalgebra::DVector::<f64>::zeros(n);
            for (b, w, z) in &rows {
                let bv = nalgebra::DVector::from_column_slice(&b[..n]);
                m += *w * &bv * bv.transpose();
                r += *w * *z * &bv;
            }
            let inv = m.clone().cholesky().unwrap().inverse();
            let expected = &inv * &r;
            let mut factor = Factor::default();
            let c = eq.factor_into(0.0, &mut factor).unwrap();
            for i in 0..n {
                assert!(
                    (c[i] - expected[i]).abs() <= 1e-10 * expected.amax(),
                    "n {n}"
                );
            }
            let exact = (0..n)
                .map(|j| inv.column(j).iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max);
            let (estimate, _) = factor.inverse_norm1_estimate(&[0.0; MAX]);
            // A lower bound, within the factor that dpocon accepts (here: attained to 10%).
            assert!(
                estimate <= exact * (1.0 + 1e-12),
                "n {n}: {estimate} > {exact}"
            );
            assert!(estimate >= 0.1 * exact, "n {n}: {estimate} vs {exact}");
        }
    }

    #[test]
    fn moments_give_the_rank_one_sums() {
        let mut moments = Moments::<4>::new();
        let mut direct = NormalEquations::new(MAX);
        for k in 0..20 {
            let (x, y) = ((k as f64 * 0.37).sin(), (k as f64 * 0.91).cos());
            let (z, w) = (x * y + 0.5 * x * x, 1.0 / (1.0 + k as f64));
            moments.add(x, y, z, w);
            let mut b = [0.0; MAX];
            for (v, &(a, e)) in b.iter_mut().zip(&EXPONENTS) {
                *v = x.powi(a as i32) * y.powi(e as i32);
            }
            direct.add(&b, w, z);
        }
        let from_moments = moments.equations();
        for r in 0..MAX {
            for c in 0..=r {
                assert!((from_moments.a[r][c] - direct.a[r][c]).abs() <= 1e-14);
            }
            assert!((from_moments.rhs[r] - direct.rhs[r]).abs() <= 1e-14);
        }
    }

    #[test]
    fn singular_systems_are_refused() {
        // Every sample has b[2] = b[1]: M is singular.
        let mut eq = NormalEquations::new(3);
        for k in 0..10 {
            let t = k as f64 * 0.1;
            let mut b = [0.0; MAX];
            b[..3].copy_from_slice(&[1.0, t, t]);
            eq.add(&b, 1.0, t * t);
        }
        assert!(eq.factor_into(1e-10, &mut Factor::default()).is_none());
    }
}
