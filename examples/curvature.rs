//! Mean, Gaussian and principal curvatures at every vertex.
//!
//! `cargo run --release --example curvature [MESH]`: without a mesh file it uses the built-in torus,
//! whose curvatures are known in closed form, and fails when an error exceeds its tolerance.

use beltrami::operator::jet;
use beltrami::{curvature, shapes, Topology};

fn max_and_median(mut values: Vec<f64>) -> (f64, f64) {
    values.sort_by(f64::total_cmp);
    let median = values.get(values.len() / 2).copied();
    (
        values.last().copied().unwrap_or(f64::NAN),
        median.unwrap_or(f64::NAN),
    )
}

fn run(path: Option<&str>) -> Result<(), Box<dyn std::error::Error>> {
    let mesh = path.map_or_else(|| Ok(shapes::default_mesh()), beltrami::io::read)?;
    let topology = Topology::new(&mesh)?;
    // κ₁ ≥ κ₂ and H = (κ₁+κ₂)/2 from the osculating jet; K as the angle defect over the mixed area.
    let jet = jet::principal_curvatures(&mesh, &topology)?;
    let (gaussian, gaussian_valid) = curvature::gaussian_curvature(&mesh, &topology)?;
    let n = mesh.vertex_count();
    let valid: Vec<usize> = (0..n)
        .filter(|&i| jet.status[i].is_valid() && gaussian_valid[i])
        .collect();
    println!("{n} vertices, {} with every curvature", valid.len());
    if valid.is_empty() || jet.mean.iter().chain(&gaussian).any(|x| !x.is_finite()) {
        return Err("no usable vertex, or a non-finite curvature".into());
    }
    // The built-in torus (R = 1, r = 0.6) at tube angle v: κ₁ = 1/r, κ₂ = cos v / (R + r cos v).
    let closed_form = |&(_, v): &(f64, f64)| {
        let k2 = v.cos() / (1.0 + 0.6 * v.cos());
        [(1.0 / 0.6 + k2) / 2.0, k2 / 0.6, 1.0 / 0.6, k2]
    };
    let torus = || shapes::torus_parameters(96, 48, 0.0, None);
    let exact: Option<Vec<[f64; 4]>> = path
        .is_none()
        .then(|| torus().iter().map(closed_form).collect());
    // Tolerances: a few times what the jet and the angle defect reach on the torus.
    let checks = [
        ("H", &jet.mean, 1e-2),
        ("K", &gaussian, 5e-2),
        ("k1", &jet.k1, 2e-2),
        ("k2", &jet.k2, 2e-2),
    ];
    for (q, (name, values, tolerance)) in checks.into_iter().enumerate() {
        let Some(exact) = &exact else {
            let (max, median) = max_and_median(valid.iter().map(|&i| values[i].abs()).collect());
            println!("|{name}|: largest {max:.3e}, median {median:.3e}");
            continue;
        };
        let (max, median) = max_and_median(
            valid
                .iter()
                .map(|&i| (values[i] - exact[i][q]).abs())
                .collect(),
        );
        println!("{name:>2}: error max {max:.2e}, median {median:.2e} (tolerance {tolerance:.0e})");
        if !(max <= tolerance) {
            return Err(format!("{name} is out of tolerance").into());
        }
    }
    Ok(())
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
