//! `beltrami fair`: fill the holes of a mesh with patches that join the surface with G⁰, G¹ or G²
//! continuity, by default the steady state `Δᵏx = 0` solved directly. Original vertices keep
//! their index and position; each hole's outcome is printed.

use std::path::PathBuf;

use beltrami::fairing::{self, Continuity, FairOptions, Hole, HoleOutcome};
use beltrami::flow::Flow;
use beltrami::{Error, Result};

/// Arguments of `beltrami fair`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file with holes (OBJ, PLY, OFF, STL).
    pub mesh: PathBuf,
    /// Output mesh file (format from the extension).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Fair by one of the paper's flows (sdf, willmore, mcf, amcf) instead of solving the steady
    /// state directly.
    #[arg(long)]
    pub flow: Option<String>,
    /// Continuity with the surrounding surface: g0, g1 or g2.
    #[arg(long, default_value = "g1")]
    pub continuity: String,
    /// Discretization of the Laplace–Beltrami operator of the flows (the steady state always
    /// uses the cotangent Laplacian with the mixed-area mass, i.e. meyer).
    #[arg(long, default_value = super::DEFAULT_SCHEME)]
    pub scheme: String,
    /// Exponent α of the `umbrella-edge` weights.
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true)]
    pub alpha: f64,
    /// Semi-implicit steps of a flow.
    #[arg(long, default_value_t = 20)]
    pub steps: usize,
    /// Time step of a flow (default: chosen from each hole's own size).
    #[arg(long, allow_negative_numbers = true, value_parser = super::positive)]
    pub dt: Option<f64>,
    /// Fill only these holes (boundary loop indices, as `info` lists them), comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub holes: Vec<usize>,
    /// Skip holes with more vertices than this.
    #[arg(long)]
    pub max_hole_vertices: Option<usize>,
    /// Write a before/after picture (PNG).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Repairs applied on loading.
    #[command(flatten)]
    pub repair: super::RepairArgs,
}

/// Runs `beltrami fair`.
pub fn run(args: Args) -> Result<()> {
    super::check_outputs(&args.output, args.png.as_deref())?;
    let mut options = FairOptions::default();
    options.flow = args.flow.as_deref().map(Flow::from_name).transpose()?;
    options.continuity = Continuity::from_name(&args.continuity)?;
    options.scheme = super::parse_scheme(&args.scheme, args.alpha)?;
    options.steps = args.steps;
    if let Some(dt) = args.dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidOption {
                name: "dt",
                message: format!("{dt}: the time step must be positive and finite"),
            });
        }
        options.dt = dt;
    }
    options.max_hole_vertices = args.max_hole_vertices.unwrap_or(0);
    let mesh = super::load_repaired(Some(&args.mesh), &args.repair)?;
    let holes: Vec<Hole> = args.holes.iter().map(|&h| Hole::new(h)).collect();
    let selection = (!holes.is_empty()).then_some(holes.as_slice());
    let (filled, reports) = fairing::fill_holes_report(&mesh, selection, &options)?;
    beltrami::io::write(&args.output, &filled)?;
    let mut count = 0;
    for r in &reports {
        match &r.outcome {
            HoleOutcome::Filled {
                new_vertices,
                new_faces,
                continuity,
                note,
            } => {
                count += 1;
                let note = if note.is_empty() {
                    String::new()
                } else {
                    format!("; {note}")
                };
                super::say!(
                    "hole {} ({} vertices): filled with {new_vertices} new vertices and {new_faces} faces at {continuity:?}{note}",
                    r.hole, r.vertices
                );
            }
            HoleOutcome::Skipped(why) => {
                super::say!("hole {} ({} vertices): skipped, {why}", r.hole, r.vertices)
            }
            HoleOutcome::Failed(why) => {
                super::say!(
                    "hole {} ({} vertices): NOT filled, {why}",
                    r.hole,
                    r.vertices
                )
            }
        }
    }
    super::say!(
        "filled {count} of {} hole(s) ({}); wrote {}",
        reports.len(),
        options.flow.map_or("steady state", |f| f.name()),
        args.output.display()
    );
    if let Some(path) = &args.png {
        super::smooth::before_after_png(path, &mesh, &filled)?;
    }
    Ok(())
}
