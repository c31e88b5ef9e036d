//! The paper's Section 5 experiment: how the error of `‖Δx‖` against the exact `|κ₁ + κ₂|` behaves
//! as the mesh is refined, for the test surfaces F1–F4 ([`functions`]) over the domain
//! triangulations (a), (b), (c) of Fig. 5.1 ([`domains`]), summarised by a fitted law ([`law`]) in
//! the layout of Tables 5.1–5.3, and with noisy function values as Table 5.4.
//!
//! For every evaluation point `q` a local patch `p_j(h) = G(q + h(q_j − q))` is built (`G` the graph
//! of `F`), the scheme is assembled on it with [`beltrami::assemble`], and `Δx` is read at the centre
//! vertex from [`beltrami::Operator::apply_vec3`]. The error at a mesh size is the maximum over the
//! points of `|‖Δx‖ − |κ₁ + κ₂||`. Points are processed in parallel.
//!
//! Δᶠ (`fitting`) is not defined by the full quadratic basis at valence 3 and 4 and does not converge
//! there; as in the paper, such centres (only (c) has them) are left out of its maximum.
//!
//! ```
//! use beltrami_paper::{measure, Domain, DomainSetup, TestFunction};
//! use beltrami::Scheme;
//! let setup = DomainSetup::with_steps(Domain::ThreeDirectional, &[0.125])?;
//! let m = measure(&setup, 0, TestFunction::F1, Scheme::Mayer, None)?;
//! assert!((m.max_error - 0.3636).abs() < 0.01); // Table 5.1: Mayer's Δ² does not converge.
//! # Ok::<(), beltrami::Error>(())
//! ```

pub mod domains;
pub mod functions;
pub mod law;

pub use domains::{Domain, DomainSetup, Level, Patch, Sample};
pub use functions::{Derivatives, TestFunction};
pub use law::{fit_law, sci, Law};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use beltrami::error::{Error, Result};
use beltrami::geometry::norm;
use beltrami::mesh::TriMesh;
use beltrami::operator::{assemble, Scheme};

/// The operators of the paper's tables in its column order (Δ², Δ³, Δ⁴, Δᴬ, Δᴸ, Δᶠ, Δᴰ), then `auto`.
pub const SCHEMES: [Scheme; 8] = [
    Scheme::Mayer,
    Scheme::Desbrun,
    Scheme::Meyer,
    Scheme::AveragedGradient,
    Scheme::LoopGradient,
    Scheme::Fitting,
    Scheme::Direct,
    Scheme::Auto,
];

/// The paper's symbol for a scheme's column (`Δ²`, `Δᴬ`, …), or its name.
pub fn paper_symbol(scheme: Scheme) -> &'static str {
    match scheme {
        Scheme::Mayer => "Δ²",
        Scheme::Desbrun => "Δ³",
        Scheme::Meyer => "Δ⁴",
        Scheme::AveragedGradient => "Δᴬ",
        Scheme::LoopGradient => "Δᴸ",
        Scheme::Fitting => "Δᶠ",
        Scheme::Direct => "Δᴰ",
        other => other.name(),
    }
}

/// Relative random perturbation of the function values (Table 5.4): each `z` becomes
/// `z·(1 + fraction·u)` with `u` uniform in `[−1, 1)`, drawn from a ChaCha8 stream seeded by
/// `seed` and the point's index, so the result does not depend on the thread schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// The relative amplitude (the paper's 0.1% is `0.001`).
    pub fraction: f64,
    /// The seed.
    pub seed: u64,
}

/// The paper's Table 5.4 mesh size, `h = 2⁻⁶`.
pub const NOISE_STEP: f64 = 1.0 / 64.0;

/// One measurement: the maximal error of a scheme on a function at one mesh size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// The domain triangulation.
    pub domain: Domain,
    /// The test function.
    pub function: TestFunction,
    /// The scheme.
    pub scheme: Scheme,
    /// The mesh size.
    pub h: f64,
    /// `max_q |‖Δx(q)‖ − |κ₁ + κ₂|(q)|`.
    pub max_error: f64,
    /// The point where the maximum is attained.
    pub worst: [f64; 2],
    /// How many points entered the maximum.
    pub points: usize,
}

/// Whether `scheme` is measured at a centre of this valence (Δᶠ is left out at valence 3 and 4).
pub fn is_measured(scheme: Scheme, valence: usize) -> bool {
    !(scheme == Scheme::Fitting && valence <= 4)
}

/// The error of `scheme` at one sample: `|‖Δx‖ − |κ₁ + κ₂||` at the patch centre.
///
/// # Errors
/// Those of [`beltrami::assemble`] (for example [`Error::Unsupported`] for a scheme not built in);
/// [`Error::Unsupported`] when the scheme's row at the centre is not valid (its support leaves the
/// patch or is degenerate); [`Error::NonFiniteCoordinate`] when the function is undefined there.
pub fn sample_error(
    sample: &Sample,
    function: TestFunction,
    scheme: Scheme,
    noise: Option<(Noise, u64)>,
) -> Result<f64> {
    let patch = &sample.patch;
    let mut positions = patch.lift(sample.q, sample.scale, function);
    if let Some((noise, stream)) = noise {
        let mut rng = ChaCha8Rng::seed_from_u64(noise.seed);
        rng.set_stream(stream);
        for p in &mut positions {
            p[2] *= 1.0 + noise.fraction * rng.gen_range(-1.0..1.0);
        }
    }
    let mesh = TriMesh::new(positions, patch.faces().to_vec())?;
    let op = assemble(&mesh, patch.topology(), scheme)?;
    let c = patch.centre();
    let status = op.status()[c];
    if !status.is_valid() {
        return Err(Error::Unsupported(format!(
            "{scheme} is not defined at the centre of the patch around ({:.4}, {:.4}): {}",
            sample.q[0],
            sample.q[1],
            status.name()
        )));
    }
    let dx = op.apply_vec3(mesh.positions())?;
    let exact = function.curvature_sum(sample.q[0], sample.q[1]).abs();
    Ok((norm(dx[c]) - exact).abs())
}

/// The maximal error of `scheme` on `function` at level `level` of `setup`, optionally with noise.
///
/// # Errors
/// [`Error::InvalidOption`] for a level out of range or a noise fraction that is not in `[0, 1)`;
/// those of [`sample_error`].
pub fn measure(
    setup: &DomainSetup,
    level: usize,
    function: TestFunction,
    scheme: Scheme,
    noise: Option<Noise>,
) -> Result<Measurement> {
    let lvl = setup
        .levels()
        .get(level)
        .ok_or_else(|| Error::InvalidOption {
            name: "level",
            message: format!("level {level} of {}", setup.levels().len()),
        })?;
    if let Some(n) = noise {
        if !(n.fraction.is_finite() && (0.0..1.0).contains(&n.fraction)) {
            return Err(Error::InvalidOption {
                name: "noise",
                message: format!("fraction {} is not in [0, 1)", n.fraction),
            });
        }
    }
    let errors: Vec<Option<(f64, [f64; 2])>> = lvl
        .samples
        .par_iter()
        .enumerate()
        .map(|(k, s)| {
            if !is_measured(scheme, s.patch.centre_valence()) {
                return Ok(None);
            }
            let e = sample_error(s, function, scheme, noise.map(|n| (n, k as u64)))?;
            Ok(Some((e, s.q)))
        })
        .collect::<Result<_>>()?;
    let mut max_error = 0.0;
    let mut worst = [f64::NAN; 2];
    let mut points = 0;
    for (e, q) in errors.into_iter().flatten() {
        points += 1;
        // NaN propagates: a NaN error must not hide behind a max.
        if e.is_nan() || e > max_error {
            max_error = e;
            worst = q;
        }
    }
    Ok(Measurement {
        domain: setup.domain(),
        function,
        scheme,
        h: lvl.h,
        max_error,
        worst,
        points,
    })
}

/// Every level of `setup` for one function and scheme, finest last as given.
///
/// # Errors
/// Those of [`measure`].
pub fn measure_levels(
    setup: &DomainSetup,
    function: TestFunction,
    scheme: Scheme,
) -> Result<Vec<Measurement>> {
    (0..setup.levels().len())
        .map(|l| measure(setup, l, function, scheme, None))
        .collect()
}

/// Fits the law of a sequence of measurements of one (domain, function, scheme).
///
/// # Errors
/// Those of [`fit_law`].
pub fn law_of(measurements: &[Measurement]) -> Result<Law> {
    let h: Vec<f64> = measurements.iter().map(|m| m.h).collect();
    let e: Vec<f64> = measurements.iter().map(|m| m.max_error).collect();
    fit_law(&h, &e)
}

/// A table in the paper's layout: one row per function, one column per scheme.
#[derive(Debug, Clone)]
pub struct Table<T> {
    /// Caption.
    pub title: String,
    /// Row labels.
    pub functions: Vec<TestFunction>,
    /// Column labels.
    pub schemes: Vec<Scheme>,
    /// `entries[row][column]`; `None` where the scheme is not available.
    pub entries: Vec<Vec<Option<T>>>,
}

impl<T> Table<T> {
    /// The entry of `function` and `scheme`.
    pub fn get(&self, function: TestFunction, scheme: Scheme) -> Option<&T> {
        let r = self.functions.iter().position(|&f| f == function)?;
        let c = self.schemes.iter().position(|&s| s == scheme)?;
        self.entries[r][c].as_ref()
    }

    /// The table in markdown, each entry formatted by `cell`.
    pub fn to_markdown(&self, cell: impl Fn(&T) -> String) -> String {
        let mut s = format!("{}\n\n| F |", self.title);
        for sc in &self.schemes {
            s += &format!(" {} `{}` |", paper_symbol(*sc), sc.name());
        }
        s += "\n|---|";
        s += &"---|".repeat(self.schemes.len());
        s += "\n";
        for (f, row) in self.functions.iter().zip(&self.entries) {
            s += &format!("| {f} |");
            for e in row {
                s += &format!(" {} |", e.as_ref().map_or("n/a".into(), &cell));
            }
            s += "\n";
        }
        s
    }
}

impl Table<Law> {
    /// Cells like the paper's: `1.23e-1*h^2`, `3.64e-1`, `1.01e+0*h^-1`.
    pub fn to_paper_markdown(&self) -> String {
        self.to_markdown(|l| l.to_string())
    }

    /// Cells with the fitted order too: `1.23e-1*h^2 (k=1.99)`.
    pub fn to_detailed_markdown(&self) -> String {
        self.to_markdown(|l| format!("{l} (k={:.2})", l.order()))
    }
}

/// The law table of a domain from its measurements (any order; missing combinations stay `None`).
///
/// # Errors
/// Those of [`fit_law`].
pub fn law_table(
    domain: Domain,
    functions: &[TestFunction],
    schemes: &[Scheme],
    measurements: &[Measurement],
) -> Result<Table<Law>> {
    let mut entries = Vec::with_capacity(functions.len());
    for &f in functions {
        let mut row = Vec::with_capacity(schemes.len());
        for &s in schemes {
            let ms: Vec<Measurement> = measurements
                .iter()
                .filter(|m| m.domain == domain && m.function == f && m.scheme == s)
                .copied()
                .collect();
            row.push(if ms.len() < 2 {
                None
            } else {
                Some(law_of(&ms)?)
            });
        }
        entries.push(row);
    }
    Ok(Table {
        title: format!(
            "Maximal errors for domain ({}), {}",
            domain.name(),
            domain.description()
        ),
        functions: functions.to_vec(),
        schemes: schemes.to_vec(),
        entries,
    })
}
