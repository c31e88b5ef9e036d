//! `beltrami operator`: assembles a scheme and writes its stiffness `C`, mass `M` and `Δ` as Matrix
//! Market files (coordinate, real, general), in the vertex order of the input file.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use beltrami::operator::{assemble_pair, cotan_pair, MassKind, Operator};
use beltrami::{assemble, Error, Result, Scheme, SparseMatrix, Topology, TriMesh};

/// Arguments of `beltrami operator`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file (OBJ, PLY, OFF, STL).
    pub mesh: PathBuf,
    /// The scheme (`robust` and `intrinsic-delaunay` take any triangle soup).
    #[arg(long, default_value = "robust")]
    pub scheme: String,
    /// Exponent α of `umbrella-edge`.
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true)]
    pub alpha: f64,
    /// The mass matrix: barycentric, voronoi, mixed or galerkin (default: the scheme's own).
    #[arg(long)]
    pub mass_kind: Option<String>,
    /// Write the stiffness matrix C here.
    #[arg(long)]
    pub stiffness: Option<PathBuf>,
    /// Write the mass matrix M here.
    #[arg(long)]
    pub mass: Option<PathBuf>,
    /// Write Δ = M⁻¹C here (the scheme's own matrix for schemes without a pair).
    #[arg(long)]
    pub matrix: Option<PathBuf>,
    /// Print the assembly time (from the mesh in memory to the matrices) to stderr.
    #[arg(long)]
    pub timings: bool,
}

/// Runs `beltrami operator`.
pub fn run(args: Args) -> Result<()> {
    let mesh = beltrami::io::read(&args.mesh)?;
    let scheme = super::parse_scheme(&args.scheme, args.alpha)?;
    let kind = args
        .mass_kind
        .as_deref()
        .map(MassKind::from_name)
        .transpose()?;
    let (op, times) = build(&mesh, scheme, kind)?;
    if args.timings {
        for (name, seconds) in times {
            eprintln!("{name} {seconds:.6} s");
        }
    }
    let pair = op.stiffness().zip(op.mass());
    if pair.is_none() && (args.stiffness.is_some() || args.mass.is_some()) {
        return Err(Error::Unsupported(format!(
            "{scheme} has no stiffness/mass pair; only --matrix is available"
        )));
    }
    if let Some((c, m)) = pair {
        if let Some(path) = &args.stiffness {
            write_matrix_market(path, c)?;
        }
        if let Some(path) = &args.mass {
            write_matrix_market(path, &m.to_sparse())?;
        }
        if let Some(path) = &args.matrix {
            write_matrix_market(path, &cotan_pair::lumped_inverse_times(c, m)?)?;
        }
    } else if let Some(path) = &args.matrix {
        write_matrix_market(path, op.matrix())?;
    }
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for s in op.status() {
        match counts.iter_mut().find(|(n, _)| *n == s.name()) {
            Some(entry) => entry.1 += 1,
            None => counts.push((s.name(), 1)),
        }
    }
    for (name, count) in counts {
        eprintln!("status {name} {count}");
    }
    Ok(())
}

/// The operator and the time of each stage: `assemble` (everything, for the intrinsic schemes), or
/// `topology`, `assemble` (Δ) and `pair` (C and M) for the others.
fn build(
    mesh: &TriMesh,
    scheme: Scheme,
    kind: Option<MassKind>,
) -> Result<(Operator, Vec<(&'static str, f64)>)> {
    let clock = Instant::now();
    if Scheme::INTRINSIC.contains(&scheme) {
        let op = assemble_pair(mesh, scheme, kind.unwrap_or(MassKind::Barycentric))?;
        return Ok((op, vec![("assemble", clock.elapsed().as_secs_f64())]));
    }
    let topology = Topology::new(mesh)?;
    let mut times = vec![("topology", clock.elapsed().as_secs_f64())];
    let clock = Instant::now();
    let op = assemble(mesh, &topology, scheme)?;
    times.push(("assemble", clock.elapsed().as_secs_f64()));
    let clock = Instant::now();
    let op = match scheme {
        Scheme::UmbrellaCot | Scheme::Polthier | Scheme::Desbrun | Scheme::Meyer => {
            let (c, m) = cotan_pair::cotan_pair_on(mesh, &topology, scheme, kind)?;
            op.with_pair(c, m)
        }
        _ if kind.is_some() => {
            return Err(Error::InvalidOption {
                name: "mass-kind",
                message: format!("{scheme} has no mass matrix"),
            })
        }
        _ => op,
    };
    times.push(("pair", clock.elapsed().as_secs_f64()));
    Ok((op, times))
}

/// Writes `m` as a Matrix Market `coordinate real general` file (1-based indices, every stored
/// entry, 17 significant digits).
pub fn write_matrix_market(path: &Path, m: &SparseMatrix) -> Result<()> {
    let io = |e: std::io::Error| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "%%MatrixMarket matrix coordinate real general").map_err(io)?;
    writeln!(w, "{} {} {}", m.nrows(), m.ncols(), m.nnz()).map_err(io)?;
    for r in 0..m.nrows() {
        let (cols, vals) = m.row(r);
        for (&c, &v) in cols.iter().zip(vals) {
            writeln!(w, "{} {} {:.16e}", r + 1, c + 1, v).map_err(io)?;
        }
    }
    w.flush().map_err(io)
}
