//! A noisy sphere smoothed by three semi-implicit mean curvature flow steps.
//!
//! `cargo run --release --example smoothing`: prints the noise (spread of the radius) before and
//! after and the change of the enclosed volume, and fails when the noise is not cut at least
//! fivefold or the volume moves by more than 0.1%.

use beltrami::flow::{evolve, implicit_time_step, Flow, FlowOptions};
use beltrami::{curvature, shapes, Topology, TriMesh};

/// Standard deviation of the distance to the origin, relative to its mean.
fn radial_noise(mesh: &TriMesh) -> f64 {
    let radii: Vec<f64> = mesh
        .positions()
        .iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
        .collect();
    let mean = radii.iter().sum::<f64>() / radii.len() as f64;
    let variance = radii.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / radii.len() as f64;
    variance.sqrt() / mean
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let sphere = shapes::icosphere(1.0, 4);
    // 1% radial noise from a fixed hash of the vertex index, so every run sees the same mesh.
    let noisy: Vec<[f64; 3]> = sphere
        .positions()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let unit = ((i as f64 * 12.9898).sin() * 43_758.545_3).fract(); // in (−1, 1)
            p.map(|c| c * (1.0 + 0.01 * unit))
        })
        .collect();
    let mut mesh = TriMesh::new(noisy, sphere.faces().to_vec())?;
    let topology = Topology::new(&mesh)?;
    let mut options = FlowOptions::default(); // semi-implicit, Meyer's Δ⁴
    options.flow = Flow::MeanCurvature;
    options.steps = 3;
    options.dt = implicit_time_step(&mesh, &topology, options.flow)?;
    options.preserve_volume = true;

    let (noise_before, volume_before) = (radial_noise(&mesh), curvature::enclosed_volume(&mesh));
    let report = evolve(&mut mesh, &topology, &options, None, &mut |_, _| true)?;
    let (noise_after, volume_after) = (radial_noise(&mesh), curvature::enclosed_volume(&mesh));
    let volume_change = (volume_after - volume_before) / volume_before;
    println!(
        "{} vertices, {} steps of dt = {:.2e}",
        mesh.vertex_count(),
        report.steps_taken,
        options.dt
    );
    println!(
        "noise: {noise_before:.3e} before, {noise_after:.3e} after ({:.1}x less)",
        noise_before / noise_after
    );
    println!("volume change: {:+.4}%", 100.0 * volume_change);
    if !(noise_after * 5.0 <= noise_before) || !(volume_change.abs() <= 1e-3) {
        return Err("the flow did not smooth the noise while keeping the volume".into());
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("smoothing: {e}");
        std::process::exit(1);
    }
}

#[test]
fn smoothing_cuts_the_noise_and_keeps_the_volume() {
    run().unwrap();
}
