//! Mean, Gaussian and principal curvatures at every vertex.
//!
//! `cargo run --release --example curvature [MESH]`: without a mesh file it uses the built-in torus
//! (R = 1, r = 0.6), whose curvatures are known in closed form, and fails when an error exceeds its
//! stated tolerance.

use beltrami::operator::jet;
use beltrami::{curvature, shapes, Topology, TriMesh};

/// Largest and median of `|a − b|` over the vertices where `valid` holds.
fn errors(a: &[f64], b: &[f64], valid: &[bool]) -> (f64, f64) {
    let mut e: Vec<f64> = (0..a.len()).filter(|&i| valid[i]).map(|i| (a[i] - b[i]).abs()).collect();
    e.sort_by(f64::total_cmp);
    (e.last().copied().unwrap_or(f64::NAN), e.get(e.len() / 2).copied().unwrap_or(f64::NAN))
}

fn run(path: Option<&str>) -> Result<(), Box<dyn std::error::Error>> {
    let mesh: TriMesh = match path {
        Some(p) => beltrami::io::read(p)?,
        None => shapes::default_mesh(),
    };
    let topology = Topology::new(&mesh)?;
    // κ₁ ≥ κ₂, H = (κ₁+κ₂)/2 from the osculating jet; K as the angle defect over the mixed area.
    let jet = jet::principal_curvatures(&mesh, &topology)?;
    let (gaussian, gaussian_valid) = curvature::gaussian_curvature(&mesh, &topology);
    let valid: Vec<bool> = (0..mesh.vertex_count())
        .map(|i| jet.status[i].is_valid() && gaussian_valid[i])
        .collect();
    let usable = valid.iter().filter(|&&v| v).count();
    println!("{} vertices, {usable} with every curvature", mesh.vertex_count());
    if usable == 0 || jet.mean.iter().chain(&gaussian).any(|x| !x.is_finite()) {
        return Err("no usable vertex, or a non-finite curvature".into());
    }
    if path.is_some() {
        let abs_h: Vec<f64> = jet.mean.iter().map(|h| h.abs()).collect();
        let (max, median) = errors(&abs_h, &vec![0.0; abs_h.len()], &valid);
        println!("|H|: largest {max:.4e}, median {median:.4e} (no closed form for a file)");
        return Ok(());
    }
    // The built-in torus: κ₁ = 1/r around the tube, κ₂ = cos v / (R + r cos v) along it.
    let (big_r, r) = (1.0, 0.6);
    let tube_angles: Vec<f64> = shapes::torus_parameters(96, 48, 0.0, None).iter().map(|&(_, v)| v).collect();
    let exact_k1 = vec![1.0 / r; tube_angles.len()];
    let exact_k2: Vec<f64> = tube_angles.iter().map(|v| v.cos() / (big_r + r * v.cos())).collect();
    let exact_h = shapes::default_mesh_mean_curvature();
    let exact_k: Vec<f64> = tube_angles.iter().map(|&v| shapes::torus_gaussian_curvature(big_r, r, v)).collect();
    // Tolerances: a few times what the jet and the angle defect reach on this mesh.
    let checks = [
        ("H", &jet.mean, &exact_h, 1e-2),
        ("K", &gaussian, &exact_k, 5e-2),
        ("k1", &jet.k1, &exact_k1, 2e-2),
        ("k2", &jet.k2, &exact_k2, 2e-2),
    ];
    let mut failed = Vec::new();
    for (name, estimate, exact, tolerance) in checks {
        let (max, median) = errors(estimate, exact, &valid);
        println!("{name:>2}: max error {max:.2e}, median {median:.2e} (tolerance {tolerance:.0e})");
        if !(max <= tolerance) {
            failed.push(name);
        }
    }
    if failed.is_empty() { Ok(()) } else { Err(format!("out of tolerance: {failed:?}").into()) }
}

fn main() {
    if let Err(e) = run(std::env::args().nth(1).as_deref()) {
        eprintln!("curvature: {e}");
        std::process::exit(1);
    }
}

#[test]
fn built_in_torus_matches_the_closed_forms() {
    run(None).unwrap();
}
