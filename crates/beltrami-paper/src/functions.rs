//! The paper's four test surfaces (Section 5), graphs `z = F(x, y)` over the unit square, with their
//! first and second derivatives derived by hand and the exact curvature sum `κ₁ + κ₂`.
//!
//! For a graph, with the upward normal `(−F_x, −F_y, 1)/W`, `W = √(1 + F_x² + F_y²)`,
//!
//! `κ₁ + κ₂ = ((1 + F_y²) F_xx − 2 F_x F_y F_xy + (1 + F_x²) F_yy) / W³`.
//!
//! The paper's tables compare `‖Δx‖` with `|κ₁ + κ₂|` (the crate's convention: `Δx = −(κ₁+κ₂) n`).

use beltrami::error::{Error, Result};

/// One of the paper's test functions F1–F4.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TestFunction {
    /// `F1 = √(4 − (x − ½)² − (y − ½)²)`: a cap of the sphere of radius 2 (`|κ₁ + κ₂| = 1`).
    F1,
    /// `F2 = tanh(9y − 9x)`: a steep ridge along the diagonal.
    F2,
    /// `F3 = (1.25 + cos 5.4y) / (6 + 6(3x − 1)²)`.
    F3,
    /// `F4 = exp(−81/16 · ((x − ½)² + (y − ½)²))`: a Gaussian bump.
    F4,
}

/// Value and partial derivatives of a test function at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derivatives {
    /// `F`.
    pub f: f64,
    /// `∂F/∂x`.
    pub fx: f64,
    /// `∂F/∂y`.
    pub fy: f64,
    /// `∂²F/∂x²`.
    pub fxx: f64,
    /// `∂²F/∂x∂y`.
    pub fxy: f64,
    /// `∂²F/∂y²`.
    pub fyy: f64,
}

impl Derivatives {
    /// `κ₁ + κ₂` of the graph for its upward normal (negative on F1's spherical cap).
    pub fn curvature_sum(&self) -> f64 {
        let (fx, fy) = (self.fx, self.fy);
        let w2 = 1.0 + fx * fx + fy * fy;
        ((1.0 + fy * fy) * self.fxx - 2.0 * fx * fy * self.fxy + (1.0 + fx * fx) * self.fyy)
            / (w2 * w2.sqrt())
    }
}

impl TestFunction {
    /// F1, F2, F3, F4.
    pub const ALL: [TestFunction; 4] = [
        TestFunction::F1,
        TestFunction::F2,
        TestFunction::F3,
        TestFunction::F4,
    ];

    /// `"F1"` … `"F4"`.
    pub fn name(self) -> &'static str {
        match self {
            TestFunction::F1 => "F1",
            TestFunction::F2 => "F2",
            TestFunction::F3 => "F3",
            TestFunction::F4 => "F4",
        }
    }

    /// Parses `F1` … `F4` (case-insensitive).
    ///
    /// # Errors
    /// [`Error::InvalidOption`] naming the unknown function.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(name.trim()))
            .ok_or_else(|| Error::InvalidOption {
                name: "function",
                message: format!("unknown test function '{name}'; known: F1, F2, F3, F4"),
            })
    }

    /// `F(x, y)`.
    pub fn value(self, x: f64, y: f64) -> f64 {
        match self {
            TestFunction::F1 => {
                let (u, v) = (x - 0.5, y - 0.5);
                (4.0 - u * u - v * v).sqrt()
            }
            TestFunction::F2 => (9.0 * (y - x)).tanh(),
            TestFunction::F3 => {
                let b = 3.0 * x - 1.0;
                (1.25 + (5.4 * y).cos()) / (6.0 + 6.0 * b * b)
            }
            TestFunction::F4 => {
                let (u, v) = (x - 0.5, y - 0.5);
                (-81.0 / 16.0 * (u * u + v * v)).exp()
            }
        }
    }

    /// `F` and its first and second partial derivatives at `(x, y)`, in closed form.
    ///
    /// F1 is defined for `(x − ½)² + (y − ½)² < 4`; outside it the values are NaN.
    pub fn derivatives(self, x: f64, y: f64) -> Derivatives {
        match self {
            TestFunction::F1 => {
                // S = 4 − u² − v², F = √S: F_x = −u/√S, F_xx = −(S + u²)/S^{3/2}, F_xy = −uv/S^{3/2}.
                let (u, v) = (x - 0.5, y - 0.5);
                let s = 4.0 - u * u - v * v;
                let r = s.sqrt();
                let s32 = s * r;
                Derivatives {
                    f: r,
                    fx: -u / r,
                    fy: -v / r,
                    fxx: -(s + u * u) / s32,
                    fxy: -u * v / s32,
                    fyy: -(s + v * v) / s32,
                }
            }
            TestFunction::F2 => {
                // t = tanh(9(y − x)), s = 1 − t²: t_x = −9s, s_x = 18ts, t_y = 9s, s_y = −18ts.
                let t = (9.0 * (y - x)).tanh();
                let s = 1.0 - t * t;
                Derivatives {
                    f: t,
                    fx: -9.0 * s,
                    fy: 9.0 * s,
                    fxx: -162.0 * t * s,
                    fxy: 162.0 * t * s,
                    fyy: -162.0 * t * s,
                }
            }
            TestFunction::F3 => {
                // F = A(y)/B(x), A = 1.25 + cos 5.4y, B = 6 + 6(3x − 1)², B' = 36(3x − 1), B'' = 108.
                let a = 1.25 + (5.4 * y).cos();
                let a1 = -5.4 * (5.4 * y).sin();
                let a2 = -5.4 * 5.4 * (5.4 * y).cos();
                let c = 3.0 * x - 1.0;
                let b = 6.0 + 6.0 * c * c;
                let b1 = 36.0 * c;
                let b2 = 108.0;
                Derivatives {
                    f: a / b,
                    fx: -a * b1 / (b * b),
                    fy: a1 / b,
                    fxx: a * (2.0 * b1 * b1 / (b * b * b) - b2 / (b * b)),
                    fxy: -a1 * b1 / (b * b),
                    fyy: a2 / b,
                }
            }
            TestFunction::F4 => {
                // F = exp(−c r²): F_x = −2cuF, F_xx = (4c²u² − 2c)F, F_xy = 4c²uvF.
                let c = 81.0 / 16.0;
                let (u, v) = (x - 0.5, y - 0.5);
                let f = (-c * (u * u + v * v)).exp();
                Derivatives {
                    f,
                    fx: -2.0 * c * u * f,
                    fy: -2.0 * c * v * f,
                    fxx: (4.0 * c * c * u * u - 2.0 * c) * f,
                    fxy: 4.0 * c * c * u * v * f,
                    fyy: (4.0 * c * c * v * v - 2.0 * c) * f,
                }
            }
        }
    }

    /// The exact `κ₁ + κ₂` at `(x, y)` for the upward normal; the paper's tables use its absolute value.
    pub fn curvature_sum(self, x: f64, y: f64) -> f64 {
        self.derivatives(x, y).curvature_sum()
    }
}

impl std::fmt::Display for TestFunction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for TestFunction {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::from_name(s)
    }
}
