//! Command-line parsing and dispatch; each subcommand lives in its own file.

pub mod convergence;
pub mod curvature;
pub mod fair;
pub mod info;
pub mod smooth;

use clap::{Parser, Subcommand};

/// Discrete Laplace–Beltrami operators on triangle meshes.
///
/// Every command reads OBJ, PLY, OFF or STL; `curvature` runs on a built-in torus when no mesh is given.
#[derive(Debug, Parser)]
#[command(name = "beltrami", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Mean and Gaussian curvature at every vertex.
    Curvature(curvature::Args),
    /// Counts, boundary loops, valences and every validation finding of a mesh.
    Info(info::Args),
    /// The paper's convergence experiment (Section 5, Tables 5.1–5.5).
    Convergence(convergence::Args),
    /// Smooth or denoise a mesh by a geometric flow.
    Smooth(smooth::Args),
    /// Fill the holes of a mesh with a fair patch.
    Fair(fair::Args),
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> beltrami::Result<()> {
    match cli.command {
        Command::Curvature(a) => curvature::run(a),
        Command::Info(a) => info::run(a),
        Command::Convergence(a) => convergence::run(a),
        Command::Smooth(a) => smooth::run(a),
        Command::Fair(a) => fair::run(a),
    }
}
