//! Command-line parsing and dispatch; each subcommand lives in its own file.

pub mod convergence;
pub mod curvature;
pub mod fair;
pub mod info;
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
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Curvature(a) => curvature::run(a),
        Command::Info(a) => info::run(a),
        Command::Convergence(a) => convergence::run(a),
        Command::Smooth(a) => smooth::run(a),
        Command::Fair(a) => fair::run(a),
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

/// The repairs every command that reads a mesh applies on loading (docs/real-meshes.md).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RepairArgs {
    /// Keep each face's orientation as in the file (by default every connected component is
    /// oriented consistently, closed ones outward, and the flipped faces are reported).
    #[arg(long)]
    pub keep_orientation: bool,
    /// Split each non-manifold vertex into one vertex per fan; the copies are appended after the
    /// file's vertices, so outputs have more vertices than the input.
    #[arg(long)]
    pub split_non_manifold: bool,
    /// Merge vertices with exactly equal coordinates first (for soups whose triangles share no
    /// vertices); outputs then have the merged vertices.
    #[arg(long)]
    pub merge_vertices: bool,
}

/// [`load_mesh`], then the repairs `repair` asks for, in this order: merging coincident vertices
/// (on request), leaving out exact duplicate faces, orienting every component (unless
/// `--keep-orientation`), splitting non-manifold vertices (on request). What was done goes to stderr.
pub fn load_repaired(path: Option<&Path>, repair: &RepairArgs) -> Result<TriMesh> {
    use beltrami::mesh::repair;
    let mut mesh = load_mesh(path)?;
    if path.is_none() {
        return Ok(mesh);
    }
    if repair.merge_vertices {
        let (merged, report) = repair::merge_coincident_vertices(&mesh)?;
        if report.merged > 0 {
            eprintln!(
                "repair: merged {} coincident vertices ({} faces collapsed and left out)",
                report.merged,
                report.collapsed_faces.len()
            );
        }
        mesh = merged;
    }
    let (deduplicated, dropped) = repair::drop_duplicate_faces(&mesh)?;
    if !dropped.is_empty() {
        eprintln!(
            "repair: left out {} exact duplicate faces (first: {})",
            dropped.len(),
            first_few(&dropped)
        );
        mesh = deduplicated;
    }
    if !repair.keep_orientation {
        let (oriented, report) = repair::orient(&mesh);
        if !report.flipped_faces.is_empty() {
            eprintln!(
                "repair: flipped {} faces to orient {} components consistently (first: {})",
                report.flipped_faces.len(),
                report.components,
                first_few(&report.flipped_faces)
            );
        }
        if !report.non_orientable.is_empty() {
            eprintln!(
                "repair: {} components are not orientable and were left as they are (lowest faces: {})",
                report.non_orientable.len(),
                first_few(&report.non_orientable)
            );
        }
        mesh = oriented;
    }
    if repair.split_non_manifold {
        let topology = beltrami::Topology::new(&mesh)?;
        if topology.non_manifold_vertices().next().is_some() {
            let (split, report) = repair::split_non_manifold(&mesh, &topology)?;
            eprintln!(
                "repair: split {} non-manifold vertices into {} new vertices (first: {})",
                report.split_vertices.len(),
                split.vertex_count() - mesh.vertex_count(),
                first_few(&report.split_vertices)
            );
            mesh = split;
        }
    }
    Ok(mesh)
}

/// Up to the first five of `items`, comma-separated, with "…" when there are more.
pub fn first_few(items: &[usize]) -> String {
    let mut s = items
        .iter()
        .take(5)
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if items.len() > 5 {
        s.push_str(", …");
    }
    s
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
