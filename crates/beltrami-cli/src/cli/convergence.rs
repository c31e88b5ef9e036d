//! `beltrami convergence`: the paper's Section 5 experiment. Prints the law table of a domain
//! (Tables 5.1–5.3), or with `--noise` the noisy errors at h = 2⁻⁶ and their timings (Tables 5.4,
//! 5.5); optionally writes every measurement as CSV and a log–log plot of error against h.

use std::path::{Path, PathBuf};
use std::time::Instant;

use beltrami::{Error, Result, Scheme};
use beltrami_paper::{
    law_table, measure, sci, Domain, DomainSetup, Measurement, Noise, Table, TestFunction,
    NOISE_STEP, SCHEMES,
};
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `beltrami convergence`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Domain triangulation of the paper's Fig. 5.1: a (three-directional), b (four-directional),
    /// c (unstructured, midpoint subdivision).
    #[arg(long, default_value = "a")]
    pub domain: String,
    /// Test functions, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "F1,F2,F3,F4")]
    pub functions: Vec<String>,
    /// Schemes (the `--scheme` names), comma-separated; default: the paper's seven and `auto`.
    #[arg(long, value_delimiter = ',')]
    pub schemes: Vec<String>,
    /// Write one row per measurement: domain,function,operator,h,max_error.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw the errors against h on log–log axes into a PNG (one panel per function).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Table 5.4 mode: perturb the function values by this relative amount (0.001 = 0.1%) at
    /// h = 2⁻⁶ and report the errors and the time each operator took (Table 5.5).
    #[arg(long, allow_negative_numbers = true, value_parser = super::non_negative)]
    pub noise: Option<f64>,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the tables with the paper's cells only (no fitted orders).
    #[arg(long)]
    pub brief: bool,
}

/// Runs `beltrami convergence`.
pub fn run(args: Args) -> Result<()> {
    if let Some(csv) = &args.csv {
        super::check_output("--csv", csv, super::Output::Any)?;
    }
    if let Some(plot) = &args.plot {
        super::check_output("--plot", plot, super::Output::Png)?;
    }
    let domain = Domain::from_name(&args.domain)?;
    let functions = args
        .functions
        .iter()
        .map(|f| TestFunction::from_name(f))
        .collect::<Result<Vec<_>>>()?;
    let schemes = if args.schemes.is_empty() {
        SCHEMES.to_vec()
    } else {
        args.schemes
            .iter()
            .map(|s| super::parse_scheme(s, -1.0))
            .collect::<Result<Vec<_>>>()?
    };
    let noise = args.noise.map(|fraction| Noise {
        fraction,
        seed: args.seed,
    });
    let steps = match noise {
        None => domain.default_steps(),
        Some(_) => vec![noise_step(domain)],
    };
    let setup = DomainSetup::with_steps(domain, &steps)?;
    let runs = measure_all(&setup, &functions, &schemes, noise)?;
    for (s, why) in &runs.unavailable {
        eprintln!("note: {s} left out: {why}");
    }
    if let Some(fraction) = args.noise {
        print_noise_tables(&setup, fraction, &functions, &schemes, &runs);
    } else {
        let table = law_table(domain, &functions, &schemes, &runs.measurements)?;
        if args.brief {
            super::say!("{}", table.to_paper_markdown());
        } else {
            super::say!("{}", table.to_detailed_markdown());
        }
        if domain == Domain::Unstructured {
            super::say!(
                "h0 = {:.4}; Δᶠ (fitting) leaves out centres of valence 3 and 4.",
                steps[0]
            );
        }
    }
    if let Some(path) = &args.csv {
        write_csv(path, &runs.measurements)?;
    }
    if let Some(path) = &args.plot {
        if noise.is_some() {
            eprintln!("note: --plot needs several mesh sizes; not drawn in --noise mode");
        } else {
            plot(path, domain, &functions, &schemes, &runs.measurements)?;
        }
    }
    Ok(())
}

/// What [`measure_all`] found.
struct Runs {
    measurements: Vec<Measurement>,
    /// Seconds each function and scheme took over all levels.
    seconds: Vec<(TestFunction, Scheme, f64)>,
    /// The schemes left out, and why.
    unavailable: Vec<(Scheme, String)>,
}

/// Every function with every scheme at every level of `setup`, behind a progress bar. A scheme
/// that cannot run on the domain ([`Error::Unsupported`]) is left out from then on.
fn measure_all(
    setup: &DomainSetup,
    functions: &[TestFunction],
    schemes: &[Scheme],
    noise: Option<Noise>,
) -> Result<Runs> {
    let levels = setup.levels().len();
    let total = (functions.len() * schemes.len() * levels) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{msg:>24} [{bar:40}] {pos}/{len} {elapsed}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let mut runs = Runs {
        measurements: Vec::new(),
        seconds: Vec::new(),
        unavailable: Vec::new(),
    };
    for &f in functions {
        for &s in schemes {
            bar.set_message(format!("{f} {s}"));
            if runs.unavailable.iter().any(|u| u.0 == s) {
                bar.inc(levels as u64);
                continue;
            }
            let t = Instant::now();
            let mut these = Vec::with_capacity(levels);
            let failed =
                measure_levels(setup, f, s, noise, &bar, &mut these).inspect_err(|_| {
                    bar.abandon();
                })?;
            match failed {
                Some(why) => {
                    bar.inc((levels - these.len()) as u64);
                    runs.unavailable.push((s, why));
                }
                None => {
                    runs.seconds.push((f, s, t.elapsed().as_secs_f64()));
                    runs.measurements.extend(these);
                }
            }
        }
    }
    bar.finish_and_clear();
    Ok(runs)
}

/// Measures `f` with `s` at each level into `these`, one tick of `bar` each; stops at the first
/// level the scheme does not support, and returns why.
fn measure_levels(
    setup: &DomainSetup,
    f: TestFunction,
    s: Scheme,
    noise: Option<Noise>,
    bar: &ProgressBar,
    these: &mut Vec<Measurement>,
) -> Result<Option<String>> {
    for level in 0..setup.levels().len() {
        match measure(setup, level, f, s, noise) {
            Ok(m) => these.push(m),
            Err(Error::Unsupported(why)) => return Ok(Some(why)),
            Err(e) => return Err(e),
        }
        bar.inc(1);
    }
    Ok(None)
}

/// Tables 5.4 and 5.5: the noisy errors and the time each entry took.
fn print_noise_tables(
    setup: &DomainSetup,
    fraction: f64,
    functions: &[TestFunction],
    schemes: &[Scheme],
    runs: &Runs,
) {
    let h = setup.levels()[0].h;
    let errors = value_table(
        format!(
            "Maximal errors for domain ({}) with h = {} and {}% noise on the function values (Table 5.4)",
            setup.domain().name(),
            sci(h),
            fraction * 100.0
        ),
        functions,
        schemes,
        |f, s| {
            runs.measurements
                .iter()
                .find(|m| m.function == f && m.scheme == s)
                .map(|m| m.max_error)
        },
    );
    super::say!("{}", errors.to_markdown(|v| format!("{v:.3}")));
    let times = value_table(
        "Seconds spent per entry of the table above (Table 5.5)".into(),
        functions,
        schemes,
        |f, s| {
            runs.seconds
                .iter()
                .find(|t| t.0 == f && t.1 == s)
                .map(|t| t.2)
        },
    );
    super::say!("{}", times.to_markdown(|v| format!("{v:.3}")));
}

/// h = 2⁻⁶ for (a) and (b); for (c) the subdivision level nearest to it.
fn noise_step(domain: Domain) -> f64 {
    match domain {
        Domain::Unstructured => {
            let steps = domain.default_steps();
            let l = (steps[0] / NOISE_STEP).log2().round().max(0.0) as i32;
            steps[0] / f64::powi(2.0, l)
        }
        _ => NOISE_STEP,
    }
}

fn value_table(
    title: String,
    functions: &[TestFunction],
    schemes: &[Scheme],
    value: impl Fn(TestFunction, Scheme) -> Option<f64>,
) -> Table<f64> {
    Table {
        title,
        functions: functions.to_vec(),
        schemes: schemes.to_vec(),
        entries: functions
            .iter()
            .map(|&f| schemes.iter().map(|&s| value(f, s)).collect())
            .collect(),
    }
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn write_csv(path: &Path, measurements: &[Measurement]) -> Result<()> {
    super::write_output(path, |w| {
        writeln!(w, "domain,function,operator,h,max_error")?;
        for m in measurements {
            writeln!(
                w,
                "{},{},{},{:e},{:e}",
                m.domain.name(),
                m.function,
                m.scheme.name(),
                m.h,
                m.max_error
            )?;
        }
        Ok(())
    })
}

/// The errors against h on log–log axes, one panel per function, into the PNG `path`.
fn plot(
    path: &Path,
    domain: Domain,
    functions: &[TestFunction],
    schemes: &[Scheme],
    measurements: &[Measurement],
) -> Result<()> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| io_error(path, e);
    let cols = if functions.len() > 1 { 2 } else { 1 };
    let rows = functions.len().div_ceil(cols);
    let (width, height) = (640 * cols, 480 * rows);
    // Drawn into memory and written all or nothing, as every output.
    let mut rgb = vec![0u8; width * height * 3];
    {
        let root =
            BitMapBackend::with_buffer(&mut rgb, (width as u32, height as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let root = root
            .titled(
                &format!(
                    "Maximal error of ‖Δx‖ against h, domain ({}): {}",
                    domain.name(),
                    domain.description()
                ),
                ("sans-serif", 26),
            )
            .map_err(|e| err(&e))?;
        let panels = root.split_evenly((rows, cols));
        for (&f, area) in functions.iter().zip(panels.iter()) {
            let ms: Vec<&Measurement> = measurements.iter().filter(|m| m.function == f).collect();
            plot_panel(area, f, schemes, &ms, &err)?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    super::render::write_png(path, &super::render::Picture { width, height, rgb })
}

/// A positive, finite error: one a log scale can show.
fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// The panel of function `f`, with its measurements `ms`: one line per scheme. Nothing is drawn
/// without two mesh sizes with positive errors.
fn plot_panel(
    area: &plotters::drawing::DrawingArea<plotters::prelude::BitMapBackend, plotters::coord::Shift>,
    f: TestFunction,
    schemes: &[Scheme],
    ms: &[&Measurement],
    err: &dyn Fn(&dyn std::fmt::Display) -> Error,
) -> Result<()> {
    use plotters::prelude::*;
    let (mut h_lo, mut h_hi, mut e_lo, mut e_hi) = (f64::MAX, 0.0f64, f64::MAX, 0.0f64);
    for m in ms.iter().filter(|m| positive(m.max_error)) {
        h_lo = h_lo.min(m.h);
        h_hi = h_hi.max(m.h);
        e_lo = e_lo.min(m.max_error);
        e_hi = e_hi.max(m.max_error);
    }
    if h_lo >= h_hi {
        return Ok(());
    }
    let mut chart = ChartBuilder::on(area)
        .caption(f.name(), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        // x is log₂ h so that the ticks fall on the powers of two the paper uses.
        .build_cartesian_2d(
            h_lo.log2() - 0.25..h_hi.log2() + 0.25,
            (e_lo / 2.0..e_hi * 2.0).log_scale(),
        )
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("h")
        .y_desc("max error")
        .x_labels((h_hi.log2() - h_lo.log2()).ceil() as usize + 2)
        .x_label_formatter(&|v| format!("2^{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| err(&e))?;
    for (i, &s) in schemes.iter().enumerate() {
        let pts: Vec<(f64, f64)> = ms
            .iter()
            .filter(|m| m.scheme == s && positive(m.max_error))
            .map(|m| (m.h.log2(), m.max_error))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(s.name())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))
}
