//! Fitting the asymptotic law of an error sequence `e(h)` as `h → 0`, the way the paper's tables
//! summarise them: `C·h^k` when it converges, a constant when it levels off, `C·h⁻¹` when it grows.
//!
//! The order `k` is the least-squares slope of `log e` against `log h` over the tail (the smallest
//! [`TAIL`] mesh sizes). A slope above ½ is convergence, below −½ growth, anything between a
//! non-convergent but bounded error. The constant is taken at the finest `h` with the *nominal*
//! order — the fitted one rounded to the nearest integer when within [`ROUNDING`] of it — so that it
//! is comparable with the paper's `C` in `C·h²`.

use beltrami::error::{Error, Result};

/// Number of finest mesh sizes the slope is fitted on.
pub const TAIL: usize = 3;

/// A fitted order within this distance of an integer is reported with that integer as its nominal order.
pub const ROUNDING: f64 = 0.3;

/// The asymptotic law of an error sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// `e ≈ C·h^k` with `k > 0`: the scheme converges.
    Power {
        /// The fitted log–log slope.
        order: f64,
        /// The order `C` refers to: `order` rounded to an integer when close to one.
        nominal: f64,
        /// `C = e(h_min) / h_min^nominal`.
        constant: f64,
    },
    /// `e → A > 0`: bounded, not convergent.
    Constant {
        /// The fitted log–log slope (near zero).
        order: f64,
        /// The error at the finest `h`.
        asymptote: f64,
    },
    /// `e ≈ C·h^k` with `k < 0`: the error grows as the mesh is refined.
    Growth {
        /// The fitted log–log slope.
        order: f64,
        /// The order `C` refers to (usually −1).
        nominal: f64,
        /// `C = e(h_min) / h_min^nominal`.
        constant: f64,
    },
}

impl Law {
    /// The fitted log–log slope.
    pub fn order(&self) -> f64 {
        match *self {
            Law::Power { order, .. } | Law::Constant { order, .. } | Law::Growth { order, .. } => {
                order
            }
        }
    }

    /// Whether the error goes to zero.
    pub fn converges(&self) -> bool {
        matches!(self, Law::Power { .. })
    }

    /// The constant in front of `h^nominal` (the asymptote for [`Law::Constant`]).
    pub fn constant(&self) -> f64 {
        match *self {
            Law::Power { constant, .. } | Law::Growth { constant, .. } => constant,
            Law::Constant { asymptote, .. } => asymptote,
        }
    }

    /// The paper's law name: `h^2`, `h`, `h^-1`, `const` (or `h^1.37` when not near an integer).
    pub fn law_name(&self) -> String {
        match *self {
            Law::Constant { .. } => "const".into(),
            Law::Power { nominal, .. } | Law::Growth { nominal, .. } => power_name(nominal),
        }
    }
}

fn power_name(k: f64) -> String {
    if k == 1.0 {
        "h".into()
    } else if k.fract() == 0.0 {
        format!("h^{}", k as i64)
    } else {
        format!("h^{k:.2}")
    }
}

/// `x` as the paper prints it: three significant digits and a signed exponent, `1.23e-1`, `4.34e+2`.
pub fn sci(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let s = format!("{x:.2e}");
    match s.split_once('e') {
        Some((m, e)) if !e.starts_with('-') => format!("{m}e+{e}"),
        _ => s,
    }
}

impl std::fmt::Display for Law {
    /// `1.23e-1*h^2`, `3.64e-1`, `1.01e+0*h^-1`, as in the paper's tables.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Law::Constant { asymptote, .. } => f.write_str(&sci(asymptote)),
            Law::Power {
                nominal, constant, ..
            }
            | Law::Growth {
                nominal, constant, ..
            } => write!(f, "{}*{}", sci(constant), power_name(nominal)),
        }
    }
}

/// Fits the law of the errors `e` at the mesh sizes `h` (any order; sorted internally).
///
/// # Errors
/// [`Error::LengthMismatch`] when the lengths differ; [`Error::InvalidOption`] with fewer than two
/// points, or a mesh size or error that is not positive and finite (an error of exactly zero has no
/// law), or two equal mesh sizes.
///
/// # Examples
/// ```
/// use beltrami_paper::{fit_law, Law};
/// let h: Vec<f64> = (3..10).map(|k| 0.5f64.powi(k)).collect();
/// let e: Vec<f64> = h.iter().map(|h| 0.123 * h * h).collect();
/// let law = fit_law(&h, &e)?;
/// assert!(matches!(law, Law::Power { .. }));
/// assert_eq!(law.to_string(), "1.23e-1*h^2");
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn fit_law(h: &[f64], e: &[f64]) -> Result<Law> {
    if h.len() != e.len() {
        return Err(Error::LengthMismatch {
            what: "errors",
            expected: h.len(),
            found: e.len(),
        });
    }
    if h.len() < 2 {
        return Err(Error::InvalidOption {
            name: "errors",
            message: format!("a law needs at least two mesh sizes, got {}", h.len()),
        });
    }
    for (i, (&hi, &ei)) in h.iter().zip(e).enumerate() {
        if !(hi.is_finite() && hi > 0.0 && ei.is_finite() && ei > 0.0) {
            return Err(Error::InvalidOption {
                name: "errors",
                message: format!("entry {i} (h = {hi}, error = {ei}) is not positive and finite"),
            });
        }
    }
    let mut pts: Vec<(f64, f64)> = h.iter().copied().zip(e.iter().copied()).collect();
    pts.sort_by(|a, b| b.0.total_cmp(&a.0));
    if pts.windows(2).any(|w| w[0].0 == w[1].0) {
        return Err(Error::InvalidOption {
            name: "errors",
            message: "two measurements share a mesh size".into(),
        });
    }
    let tail = &pts[pts.len().saturating_sub(TAIL)..];
    let xs: Vec<f64> = tail.iter().map(|p| p.0.ln()).collect();
    let ys: Vec<f64> = tail.iter().map(|p| p.1.ln()).collect();
    let m = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / m, ys.iter().sum::<f64>() / m);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    let order = sxy / sxx;
    let (h_min, e_min) = *tail.last().expect("non-empty");
    let nominal = if (order - order.round()).abs() <= ROUNDING {
        order.round()
    } else {
        order
    };
    Ok(if order > 0.5 {
        Law::Power {
            order,
            nominal,
            constant: e_min / h_min.powf(nominal),
        }
    } else if order < -0.5 {
        Law::Growth {
            order,
            nominal,
            constant: e_min / h_min.powf(nominal),
        }
    } else {
        Law::Constant {
            order,
            asymptote: e_min,
        }
    })
}
