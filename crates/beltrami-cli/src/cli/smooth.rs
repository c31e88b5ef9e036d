//! `beltrami smooth`: smooth or denoise a mesh by a geometric flow (mean curvature, averaged mean
//! curvature, surface diffusion, Willmore), explicit or semi-implicit, with a progress bar.

use std::path::PathBuf;

use beltrami::flow::{self, Constraint, Flow, FlowOptions, StepControl, Stepping};
use beltrami::{Error, Result, Topology, TriMesh};
use indicatif::{ProgressBar, ProgressStyle};

use super::render;

/// Arguments of `beltrami smooth`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file (OBJ, PLY, OFF, STL).
    pub mesh: PathBuf,
    /// Output mesh file (format from the extension).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The flow: mcf (mean curvature), amcf (volume-preserving), sdf (surface diffusion), willmore.
    #[arg(long, default_value = "mcf")]
    pub flow: String,
    /// Discretization of the Laplace–Beltrami operator (see `--scheme help` for the list).
    #[arg(long, default_value = super::DEFAULT_SCHEME)]
    pub scheme: String,
    /// Exponent α of the `umbrella-edge` weights.
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true, value_parser = super::finite)]
    pub alpha: f64,
    /// Number of time steps.
    #[arg(long, default_value_t = 10, value_parser = super::at_least_one)]
    pub steps: usize,
    /// Time step. Default: explicit, half the stability bound, estimated again before every step;
    /// --implicit, c·ℓ̄² (c·ℓ̄⁴ for sdf and willmore) with ℓ̄ the mean edge length and c = 1.
    #[arg(long, allow_negative_numbers = true, value_parser = super::positive)]
    pub dt: Option<f64>,
    /// Semi-implicit steps (sparse Cholesky or LU) instead of explicit Euler.
    #[arg(long)]
    pub implicit: bool,
    /// The paper's adaptive speed a = A_i / Ā.
    #[arg(long)]
    pub adaptive: bool,
    /// Restore the initial volume after every step.
    #[arg(long)]
    pub preserve_volume: bool,
    /// Held vertices: free, g0 (boundary) or g1 (boundary and its one-ring).
    #[arg(long, default_value = "free")]
    pub constraint: String,
    /// Write a before/after picture (PNG).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Repairs applied on loading.
    #[command(flatten)]
    pub repair: super::RepairArgs,
}

fn parse_constraint(name: &str) -> Result<Constraint> {
    match name {
        "free" => Ok(Constraint::Free),
        "g0" => Ok(Constraint::FixedBoundary),
        "g1" => Ok(Constraint::FixedBoundaryRing),
        _ => Err(Error::InvalidOption {
            name: "constraint",
            message: format!("unknown constraint '{name}'; known: free, g0, g1"),
        }),
    }
}

/// A progress bar over `total` steps, and the callback that advances it.
pub(super) fn progress_bar(total: usize) -> ProgressBar {
    ProgressBar::new(total as u64).with_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed} (eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    )
}

/// Writes the before/after picture, both framed by `before`.
pub(super) fn before_after_png(
    path: &std::path::Path,
    before: &TriMesh,
    after: &TriMesh,
) -> Result<()> {
    let grey = |m: &TriMesh| vec![[205u8, 205, 210]; m.vertex_count()];
    let view = render::View {
        width: 700,
        height: 600,
        ..render::View::for_mesh(before)
    };
    let pictures = [
        render::render(before, &grey(before), before, view),
        render::render(after, &grey(after), before, view),
    ];
    render::write_png(path, &render::side_by_side(&pictures))?;
    super::say!("wrote {} (left: before, right: after)", path.display());
    Ok(())
}

/// Runs `beltrami smooth`.
pub fn run(args: Args) -> Result<()> {
    super::check_outputs(&args.output, args.png.as_deref())?;
    let mut options = flow_options(&args)?;
    let mut mesh = super::load_repaired(Some(&args.mesh), &args.repair)?;
    let before = mesh.clone();
    let topology = Topology::new(&mesh)?;
    // With nothing free every step is a no-op: the output is the input, and the user is told why
    // (rather than what that does to a default dt).
    let bound = flow::stable_time_step(&mesh, &topology, &options)?;
    if !bound.is_finite() {
        eprintln!(
            "note: no vertex of {} can move: every vertex is held by --constraint {} or has an \
             invalid row of --scheme {} (see `beltrami curvature --csv` for the statuses); \
             the mesh is written unchanged",
            args.mesh.display(),
            args.constraint,
            options.scheme
        );
        beltrami::io::write(&args.output, &mesh)?;
        super::say!("wrote {}", args.output.display());
        return Ok(());
    }
    set_time_step(&args, &mesh, &topology, bound, &mut options)?;
    let bar = progress_bar(options.steps);
    bar.set_message(options.flow.name());
    let result = flow::evolve(&mut mesh, &topology, &options, None, &mut |k, _| {
        bar.set_position(k as u64);
        true
    });
    bar.finish_and_clear();
    let report = match result {
        Ok(r) => r,
        Err(e) => {
            // The mesh is at its last good positions: keep it for inspection, then report.
            if matches!(e, Error::Diverged { .. }) {
                beltrami::io::write(&args.output, &mesh)?;
                eprintln!("wrote the last good mesh to {}", args.output.display());
            }
            return Err(e);
        }
    };
    beltrami::io::write(&args.output, &mesh)?;
    print_report(&report, &options);
    super::say!("wrote {}", args.output.display());
    if let Some(path) = &args.png {
        before_after_png(path, &before, &mesh)?;
    }
    Ok(())
}

/// The flow options the arguments ask for (the time step is set later).
fn flow_options(args: &Args) -> Result<FlowOptions> {
    let mut options = FlowOptions::default();
    options.flow = Flow::from_name(&args.flow)?;
    options.scheme = super::parse_scheme(&args.scheme, args.alpha)?;
    options.steps = args.steps;
    options.stepping = if args.implicit {
        Stepping::SemiImplicit
    } else {
        Stepping::Explicit
    };
    options.adaptive = args.adaptive;
    options.preserve_volume = args.preserve_volume;
    options.constraint = parse_constraint(&args.constraint)?;
    Ok(options)
}

/// `--dt`, or the default for the stepping (told on stderr); explicit steps with the default take
/// half the stability bound (`bound` at the first step) at each step.
fn set_time_step(
    args: &Args,
    mesh: &TriMesh,
    topology: &Topology,
    bound: f64,
    options: &mut FlowOptions,
) -> beltrami::Result<()> {
    options.dt = match args.dt {
        Some(dt) => dt,
        None if args.implicit => {
            let dt = flow::implicit_time_step(mesh, topology, options.flow)?;
            eprintln!(
                "time step {dt:.3e} ({} x the mean edge length{})",
                flow::IMPLICIT_DT_FACTOR,
                if options.flow.is_fourth_order() {
                    " to the 4th"
                } else {
                    " squared"
                }
            );
            dt
        }
        None => {
            // Each step takes half of its own stability bound, which shrinks as the flow goes.
            options.step_control = StepControl::StabilityFraction(0.5);
            eprintln!(
                "time step: half the explicit stability bound at each step ({:.3e} at the first)",
                0.5 * bound
            );
            f64::MAX
        }
    };
    Ok(())
}

/// The steps taken, time steps, energy and volume before and after.
fn print_report(report: &flow::FlowReport, options: &FlowOptions) {
    let (e0, e1) = (
        report.energy[0],
        *report.energy.last().expect("initial energy"),
    );
    let (v0, v1) = (
        report.volume[0],
        *report.volume.last().expect("initial volume"),
    );
    let dt = match (report.time_steps.first(), report.time_steps.last()) {
        (Some(a), Some(b)) if a != b => format!("dt {a:.3e} .. {b:.3e}"),
        (Some(a), _) => format!("dt {a:.3e}"),
        _ => format!("dt {:.3e}", options.dt),
    };
    super::say!(
        "{} steps of {} ({}, {}{}): energy {e0:.6e} -> {e1:.6e}, volume {v0:.6e} -> {v1:.6e} ({:+.3}%), {} vertices held",
        report.steps_taken,
        options.flow.name(),
        options.scheme,
        dt,
        report
            .factorization
            .map_or(String::new(), |f| format!(", {}", f.name())),
        100.0 * (v1 - v0) / v0.abs().max(f64::MIN_POSITIVE),
        report.held_fixed
    );
}
