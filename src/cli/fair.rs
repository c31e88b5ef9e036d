//! `beltrami fair`: fill every hole of a mesh with a patch faired by a geometric flow, joining the
//! surface with G⁰ or G¹ continuity. Original vertices keep their index and position.

use std::path::PathBuf;

use beltrami::fairing::{self, Continuity, FairOptions};
use beltrami::flow::Flow;
use beltrami::{Result, Topology};

/// Arguments of `beltrami fair`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file with holes (OBJ, PLY, OFF, STL).
    pub mesh: PathBuf,
    /// Output mesh file (format from the extension).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The fairing flow: sdf (surface diffusion), willmore (also mcf, amcf).
    #[arg(long, default_value = "sdf")]
    pub flow: String,
    /// Continuity with the surrounding surface: g0 or g1.
    #[arg(long, default_value = "g1")]
    pub continuity: String,
    /// Discretization of the Laplace–Beltrami operator.
    #[arg(long, default_value = super::DEFAULT_SCHEME)]
    pub scheme: String,
    /// Exponent α of the `umbrella-edge` weights.
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true)]
    pub alpha: f64,
    /// Semi-implicit steps.
    #[arg(long, default_value_t = 20)]
    pub steps: usize,
    /// Time step (default: chosen from the size of the holes).
    #[arg(long, allow_negative_numbers = true, value_parser = super::positive)]
    pub dt: Option<f64>,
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
    options.flow = Flow::from_name(&args.flow)?;
    options.continuity = Continuity::from_name(&args.continuity)?;
    options.scheme = super::parse_scheme(&args.scheme, args.alpha)?;
    options.steps = args.steps;
    options.dt = args.dt.unwrap_or(0.0);
    let mesh = super::load_repaired(Some(&args.mesh), &args.repair)?;
    let holes = Topology::new(&mesh)?.boundary_loops().len();
    let (mut filled, original) = fairing::initial_patch(&mesh)?;
    if holes > 0 {
        let topology = Topology::new(&filled)?;
        let region: Vec<bool> = (0..filled.vertex_count()).map(|i| i >= original).collect();
        let bar = super::smooth::progress_bar(options.steps);
        bar.set_message(options.flow.name());
        let result =
            fairing::fair_region(&mut filled, &topology, &region, &options, &mut |k, _| {
                bar.set_position(k as u64);
                true
            });
        bar.finish_and_clear();
        result?;
    }
    beltrami::io::write(&args.output, &filled)?;
    super::say!(
        "filled {holes} hole(s) with {} new vertices and {} new faces ({}, {:?}); wrote {}",
        filled.vertex_count() - original,
        filled.face_count() - mesh.face_count(),
        options.flow.name(),
        options.continuity,
        args.output.display()
    );
    if let Some(path) = &args.png {
        super::smooth::before_after_png(path, &mesh, &filled)?;
    }
    Ok(())
}
