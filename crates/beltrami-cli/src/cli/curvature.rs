//! `beltrami curvature`: mean and Gaussian curvature at every vertex, as CSV, PLY or a picture.

use std::path::PathBuf;
use std::time::Instant;

use beltrami::io::Format;
use beltrami::{assemble, curvature, Error, Result, Scheme, Topology, VertexStatus};

use super::render;

/// The default `--scheme` of `curvature`: the most accurate on irregular meshes
/// (`scripts/compare-curvature`, docs/accuracy.md).
pub const CURVATURE_SCHEME: &str = "jet";

/// Arguments of `beltrami curvature`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file (OBJ, PLY, OFF, STL). Without it, a built-in torus (R = 1, r = 0.6, 4,608 vertices).
    pub mesh: Option<PathBuf>,
    /// Discretization of the Laplace–Beltrami operator (see `--scheme help` for the list).
    #[arg(long, default_value = CURVATURE_SCHEME)]
    pub scheme: String,
    /// Exponent α of the `umbrella-edge` weights ‖p_i − p_j‖^α (Fujiwara: −1).
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true, value_parser = super::finite)]
    pub alpha: f64,
    /// Write the mesh in the format its extension names: PLY with per-vertex `mean_curvature`,
    /// `gaussian_curvature`, `valid` and colours; OBJ (`v x y z r g b`) or OFF (`COFF`) with the
    /// colours only. STL, which has no vertex data, is refused.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Write one CSV row per vertex: vertex,valid,hx,hy,hz,mean_curvature,gaussian_curvature,
    /// k1,k2,d1x,d1y,d1z,d2x,d2y,d2z (hx..hz = the mean curvature normal ½Δx; mean_curvature =
    /// signed H = (κ₁+κ₂)/2; k1 ≥ k2 and their directions d1, d2 from the jet fit, whatever the
    /// scheme, zero where it is invalid).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Render the mesh shaded and coloured by mean curvature (blue < 0 < red) into a PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Print the seconds spent in load, topology, assemble and apply to stderr.
    #[arg(long)]
    pub timings: bool,
    /// Repairs applied on loading.
    #[command(flatten)]
    pub repair: super::RepairArgs,
}

/// Runs `beltrami curvature`.
pub fn run(args: Args) -> Result<()> {
    let output_format = check_outputs(&args)?;
    let scheme = super::parse_scheme(&args.scheme, args.alpha)?;
    let c = compute(&args, scheme)?;
    print_summary(&c, scheme, args.mesh.is_none());
    print_status(&c);
    if let Some(path) = &args.csv {
        write_csv(path, &c)?;
        super::say!("wrote {}", path.display());
    }
    let (colors, range) = render::diverging_colors(&c.h, &c.valid);
    if let (Some(path), Some(format)) = (&args.output, output_format) {
        write_mesh(path, format, &c, &colors)?;
        super::say!("wrote {}", path.display());
    }
    if let Some(path) = &args.png {
        let mesh = &c.mesh;
        let picture = render::render(mesh, &colors, mesh, render::View::for_mesh(mesh));
        render::write_png(path, &picture)?;
        super::say!(
            "wrote {} (colour range ±{range:.4}: blue H < 0, red H > 0, grey invalid)",
            path.display()
        );
    }
    Ok(())
}

/// Checks the output paths before any work; the format `--output` names.
fn check_outputs(args: &Args) -> Result<Option<Format>> {
    let output_format = args
        .output
        .as_deref()
        .map(|path| {
            super::check_output("--output", path, super::Output::Mesh)?;
            match Format::from_path(path)? {
                Format::Stl => Err(Error::InvalidOption {
                    name: "--output",
                    message: format!(
                        "{}: STL has no per-vertex data to hold the curvature; use .ply (values \
                         and colours), .obj or .off (colours), or --csv",
                        path.display()
                    ),
                }),
                format => Ok(format),
            }
        })
        .transpose()?;
    if let Some(csv) = &args.csv {
        super::check_output("--csv", csv, super::Output::Any)?;
    }
    if let Some(png) = &args.png {
        super::check_output("--png", png, super::Output::Png)?;
    }
    Ok(output_format)
}

/// The mesh and its curvatures.
struct Curvatures {
    mesh: beltrami::TriMesh,
    topology: Topology,
    op: beltrami::Operator,
    /// The mean curvature normal ½Δx.
    hn: Vec<[f64; 3]>,
    /// The signed mean curvature.
    h: Vec<f64>,
    /// The Gaussian curvature, and where it is valid.
    k: Vec<f64>,
    k_valid: Vec<bool>,
    /// Where the operator's row is valid.
    valid: Vec<bool>,
}

/// Loads the mesh and computes its curvatures, printing the times with `--timings`.
fn compute(args: &Args, scheme: Scheme) -> Result<Curvatures> {
    let t0 = Instant::now();
    let mesh = super::load_repaired(args.mesh.as_deref(), &args.repair)?;
    let t_load = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let topology = Topology::new(&mesh)?;
    let t_topology = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let op = assemble(&mesh, &topology, scheme)?;
    let t_assemble = t2.elapsed().as_secs_f64();
    let t3 = Instant::now();
    let hn = curvature::mean_curvature_normal(&mesh, &op)?;
    let t_apply = t3.elapsed().as_secs_f64();
    let h = curvature::signed_mean_curvature(&mesh, &op, &hn)?;
    let (k, k_valid) = curvature::gaussian_curvature(&mesh, &topology)?;
    let valid: Vec<bool> = op.status().iter().map(|s| s.is_valid()).collect();
    if args.timings {
        eprintln!("load {t_load:.6}");
        eprintln!("topology {t_topology:.6}");
        eprintln!("assemble {t_assemble:.6}");
        eprintln!("apply {t_apply:.6}");
    }
    Ok(Curvatures {
        mesh,
        topology,
        op,
        hn,
        h,
        k,
        k_valid,
        valid,
    })
}

/// The mesh's size, the range of H over the valid rows and, on the built-in torus, the error
/// against its closed form.
fn print_summary(c: &Curvatures, scheme: Scheme, builtin_torus: bool) {
    let (h, valid) = (&c.h, &c.valid);
    let valid_count = valid.iter().filter(|&&v| v).count();
    let hs: Vec<f64> = h
        .iter()
        .zip(valid)
        .filter(|(_, &v)| v)
        .map(|(x, _)| *x)
        .collect();
    let mean = hs.iter().sum::<f64>() / hs.len().max(1) as f64;
    let (lo, hi) = hs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    super::say!(
        "{} vertices, {} faces, scheme {}: {} valid rows",
        c.mesh.vertex_count(),
        c.mesh.face_count(),
        scheme,
        valid_count
    );
    if valid_count > 0 {
        super::say!("mean curvature H = (k1+k2)/2: min {lo:.6}, mean {mean:.6}, max {hi:.6}");
    }
    if builtin_torus {
        // The built-in torus has a closed form: show how close the scheme comes.
        let exact = beltrami::shapes::default_mesh_mean_curvature();
        let mut errors: Vec<f64> = h
            .iter()
            .zip(&exact)
            .zip(valid)
            .filter(|(_, &v)| v)
            .map(|((a, b), _)| (a - b).abs())
            .collect();
        errors.sort_by(f64::total_cmp);
        if let (Some(max), false) = (errors.last(), errors.is_empty()) {
            super::say!(
                "error against the exact H of the torus: max {max:.3e}, median {:.3e}",
                errors[errors.len() / 2]
            );
        }
    }
}

/// How many rows have each status, and why rows are degenerate on a mesh without degenerate
/// faces.
fn print_status(c: &Curvatures) {
    let mut status_counts = std::collections::BTreeMap::new();
    for s in c.op.status() {
        *status_counts.entry(s.name()).or_insert(0usize) += 1;
    }
    super::say!(
        "vertex status: {}",
        status_counts
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if status_counts.contains_key(VertexStatus::Degenerate.name())
        && c.mesh.check_geometry().is_ok()
    {
        // No face is degenerate, so the rows failed on scale: the weights (1/area, 1/h²) of a mesh
        // with edges beyond about 1e±75 (or their fourth powers) leave the doubles.
        let (lo, hi) = c.mesh.bounding_box();
        let diagonal = beltrami::geometry::norm(beltrami::geometry::sub(hi, lo));
        super::say!(
            "note: no face is degenerate; the degenerate rows come from the mesh's scale (bounding box \
             diagonal {diagonal:.3e}), at which the scheme's weights over- or underflow: rescale the mesh"
        );
    }
}

/// The `--csv` table, with the jet fit's principal curvatures.
fn write_csv(path: &std::path::Path, c: &Curvatures) -> Result<()> {
    let pc = beltrami::operator::jet::principal_curvatures(&c.mesh, &c.topology)?;
    let (hn, h, k, k_valid, valid) = (&c.hn, &c.h, &c.k, &c.k_valid, &c.valid);
    super::write_output(path, |out| {
        writeln!(
            out,
            "vertex,valid,hx,hy,hz,mean_curvature,gaussian_curvature,k1,k2,d1x,d1y,d1z,d2x,d2y,d2z"
        )?;
        for i in 0..c.mesh.vertex_count() {
            let kg = if k_valid[i] { k[i] } else { 0.0 };
            let (d1, d2) = (pc.d1[i], pc.d2[i]);
            writeln!(
                out,
                "{i},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
                valid[i] as u8,
                hn[i][0],
                hn[i][1],
                hn[i][2],
                h[i],
                kg,
                pc.k1[i],
                pc.k2[i],
                d1[0],
                d1[1],
                d1[2],
                d2[0],
                d2[1],
                d2[2]
            )?;
        }
        Ok(())
    })
}

/// The `--output` mesh: PLY with the curvatures and colours, OBJ or OFF with the colours.
fn write_mesh(
    path: &std::path::Path,
    format: Format,
    c: &Curvatures,
    colors: &[[u8; 3]],
) -> Result<()> {
    let mesh = &c.mesh;
    match format {
        Format::Obj => beltrami::io::write_file(path, |file| {
            beltrami::io::write_obj_with_colors(file, mesh, colors)
        }),
        Format::Off => beltrami::io::write_file(path, |file| {
            beltrami::io::write_off_with_colors(file, mesh, colors)
        }),
        _ => {
            let valid_f: Vec<f64> = c.valid.iter().map(|&v| v as u8 as f64).collect();
            super::write_ply_with(
                path,
                mesh,
                &[
                    ("mean_curvature", &c.h[..]),
                    ("gaussian_curvature", &c.k[..]),
                    ("valid", &valid_f[..]),
                ],
                Some(colors),
            )
        }
    }
}

/// Lists the schemes (for `--scheme help`).
pub fn scheme_list() -> String {
    Scheme::ALL
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(", ")
}
