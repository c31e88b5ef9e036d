//! Command-line parsing and dispatch; each subcommand lives in its own file.

pub mod convergence;
pub mod curvature;
pub mod fair;
pub mod info;
pub mod operator;
pub mod render;
pub mod smooth;

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use beltrami::{Error, Result, Scheme, TriMesh};
use clap::{Parser, Subcommand};

/// Prints a line of the program's report to stdout, like `println!`, but a closed stdout (the
/// reader of a pipe, such as `head`, went away) is no error: the rest of the report is dropped and
/// the work, with its output files, goes on.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::cli::say_line(format_args!($($arg)*))
    };
}
pub(crate) use say;

/// Set once stdout has refused a line.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// The body of [`say!`].
pub fn say_line(line: std::fmt::Arguments) {
    use std::io::Write;
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}").and_then(|()| out.flush()) {
        STDOUT_CLOSED.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("note: stdout failed ({e}); the report is not printed further");
        }
    }
}

/// Makes a `println!` that meets a closed pipe end the program quietly, with the status a shell
/// reports for a pipe's writer killed by SIGPIPE (141), instead of panicking with a stack trace.
/// A safety net behind [`say!`] for reports printed with `println!`.
pub fn quiet_on_closed_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or_default();
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}

/// The scheme `smooth` and `fair` use when `--scheme` is not given: Δ⁴'s rows are symmetric negative
/// semi-definite up to the mass, so semi-implicit steps of any size stay stable (docs/flows.md).
pub const DEFAULT_SCHEME: &str = "meyer";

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

/// `--flag` values that must be a positive finite number (a time step).
pub fn positive(value: &str) -> std::result::Result<f64, String> {
    let x = number(value)?;
    if x > 0.0 && x.is_finite() {
        Ok(x)
    } else {
        Err(format!("{x} is not a positive finite number"))
    }
}

/// `--flag` values that must be finite and not negative (a noise level).
pub fn non_negative(value: &str) -> std::result::Result<f64, String> {
    let x = number(value)?;
    if x >= 0.0 && x.is_finite() {
        Ok(x)
    } else {
        Err(format!("{x} is not a finite number ≥ 0"))
    }
}

/// `--flag` values that must be finite (an exponent).
pub fn finite(value: &str) -> std::result::Result<f64, String> {
    let x = number(value)?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("{x} is not a finite number"))
    }
}

/// `--flag` values that count something and must be at least 1 (steps).
pub fn at_least_one(value: &str) -> std::result::Result<usize, String> {
    match value.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("{value:?} is not a count: {e}")),
    }
}

fn number(value: &str) -> std::result::Result<f64, String> {
    value
        .parse::<f64>()
        .map_err(|e| format!("{value:?} is not a number: {e}"))
}

/// What an output path is for, and so which extensions it may have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// A mesh file: `.obj`, `.ply`, `.off` or `.stl`.
    Mesh,
    /// A picture: `.png`.
    Png,
    /// A table or anything else written as it is named.
    Any,
}

/// Checks an output path before any work: its extension fits what is written, its directory
/// exists, and it is not itself a directory.
///
/// # Errors
/// [`Error::InvalidOption`] naming the flag and saying what is wrong with the path.
pub fn check_output(flag: &'static str, path: &Path, kind: Output) -> Result<()> {
    let refuse = |message: String| Error::InvalidOption {
        name: flag,
        message: format!("{}: {message}", path.display()),
    };
    match kind {
        Output::Mesh => {
            beltrami::io::Format::from_path(path).map_err(|_| {
                refuse("the extension names no mesh format (use .obj, .ply, .off or .stl)".into())
            })?;
        }
        Output::Png => {
            let png = path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("png"));
            if !png {
                return Err(refuse(
                    "pictures are written as PNG: use a .png name".into(),
                ));
            }
        }
        Output::Any => {}
    }
    if path.is_dir() {
        return Err(refuse("is a directory".into()));
    }
    let directory = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !directory.is_dir() {
        return Err(refuse(format!(
            "the directory {} does not exist",
            directory.display()
        )));
    }
    Ok(())
}

/// [`check_output`] for a command's mesh `--output` and optional `--png`.
///
/// # Errors
/// As [`check_output`].
pub fn check_outputs(mesh: &Path, png: Option<&Path>) -> Result<()> {
    check_output("--output", mesh, Output::Mesh)?;
    png.map_or(Ok(()), |p| check_output("--png", p, Output::Png))
}

/// Reads a mesh file, or gives the built-in default mesh when no path is given.
pub fn load_mesh(path: Option<&Path>) -> Result<TriMesh> {
    match path {
        None => Ok(beltrami::shapes::default_mesh()),
        Some(p) => beltrami::io::read(p),
    }
}

/// Writes a CLI output file all or nothing ([`beltrami::io::write_file`]) through a buffered
/// writer: the old file, if any, survives any failure.
pub fn write_output(
    path: &Path,
    body: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<()> {
    beltrami::io::write_file(path, |file| {
        let mut w = std::io::BufWriter::new(file);
        body(&mut w)
            .and_then(|()| std::io::Write::flush(&mut w))
            .map_err(|e| Error::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })
    })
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
