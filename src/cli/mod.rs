//! Command-line parsing and dispatch; each subcommand lives in its own file.

pub mod convergence;
pub mod curvature;
pub mod fair;
pub mod info;
pub mod operator;
pub mod render;
pub mod smooth;

use std::path::Path;

use beltrami::{Error, Result, Scheme, TriMesh};
use clap::{Parser, Subcommand};

/// The scheme used when `--scheme` is not given.
pub const DEFAULT_SCHEME: &str = "fitting";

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
    /// Write a scheme's stiffness C, mass M and Δ = M⁻¹C as Matrix Market files.
    Operator(operator::Args),
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Curvature(a) => curvature::run(a),
        Command::Info(a) => info::run(a),
        Command::Convergence(a) => convergence::run(a),
        Command::Smooth(a) => smooth::run(a),
        Command::Fair(a) => fair::run(a),
        Command::Operator(a) => operator::run(a),
    }
}

/// Parses `--scheme`, listing the known names on a mistake.
pub fn parse_scheme(name: &str, alpha: f64) -> Result<Scheme> {
    if name == "help" || name == "list" {
        return Err(Error::InvalidOption {
            name: "scheme",
            message: format!("choose one of: {}", curvature::scheme_list()),
        });
    }
    Scheme::from_name(name, alpha)
}

/// Reads a mesh file, or gives the built-in default mesh when no path is given.
pub fn load_mesh(path: Option<&Path>) -> Result<TriMesh> {
    match path {
        None => Ok(beltrami::shapes::default_mesh()),
        Some(p) => beltrami::io::read(p),
    }
}

/// Writes `mesh` as binary PLY with per-vertex scalars and optional colours.
pub fn write_ply_with(
    path: &Path,
    mesh: &TriMesh,
    scalars: &[(&str, &[f64])],
    colors: Option<&[[u8; 3]]>,
) -> Result<()> {
    beltrami::io::write_ply_file(
        path,
        mesh,
        scalars,
        colors,
        beltrami::io::Encoding::BinaryLittleEndian,
    )
}
