//! A hole cut into a sphere, filled and faired with G¹ continuity, compared with the sphere.
//!
//! `cargo run --release --example hole_filling`: prints how far the patch's new vertices lie from
//! the true sphere, and fails when the patch is missing, leaves the mesh open, or strays more than
//! 2% of the radius from the sphere.

use beltrami::fairing::{fill_holes_report, FairOptions, HoleOutcome};
use beltrami::{shapes, Topology, TriMesh};

const RADIUS: f64 = 1.0;

/// The icosphere without the faces whose centroid lies above `z = cut`, its vertices renumbered
/// so that none is left without a face.
fn sphere_with_hole(cut: f64) -> Result<TriMesh, beltrami::Error> {
    let sphere = shapes::icosphere(RADIUS, 4);
    let p = sphere.positions();
    let kept: Vec<[u32; 3]> = (sphere.faces().iter().copied())
        .filter(|f| f.iter().map(|&v| p[v as usize][2]).sum::<f64>() / 3.0 <= cut)
        .collect();
    let mut index = vec![u32::MAX; p.len()];
    let mut positions = Vec::new();
    let faces = kept
        .iter()
        .map(|f| {
            f.map(|v| {
                if index[v as usize] == u32::MAX {
                    index[v as usize] = positions.len() as u32;
                    positions.push(p[v as usize]);
                }
                index[v as usize]
            })
        })
        .collect();
    TriMesh::new(positions, faces)
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let open = sphere_with_hole(0.7)?;
    let loops = Topology::new(&open)?.boundary_loops().len();
    let (filled, reports) = fill_holes_report(&open, None, &FairOptions::default())?;
    for r in &reports {
        println!("hole {} ({} rim vertices): {:?}", r.hole, r.vertices, r.outcome);
    }
    let deviations: Vec<f64> = filled.positions()[open.vertex_count()..]
        .iter()
        .map(|q| ((q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() - RADIUS).abs())
        .collect();
    let largest = deviations.iter().copied().fold(0.0, f64::max);
    let mean = deviations.iter().sum::<f64>() / deviations.len().max(1) as f64;
    println!("{loops} hole, {} new vertices", deviations.len());
    println!("distance from the sphere: largest {largest:.2e}, mean {mean:.2e} (radius {RADIUS})");
    let all_filled = reports.iter().all(|r| matches!(r.outcome, HoleOutcome::Filled { .. }));
    if loops != 1 || !all_filled || deviations.is_empty() || !Topology::new(&filled)?.is_closed() {
        return Err("the hole was not closed".into());
    }
    if !(largest <= 0.02 * RADIUS) {
        return Err(format!("the patch strays {largest:.2e} from the sphere").into());
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("hole_filling: {e}");
        std::process::exit(1);
    }
}

#[test]
fn filled_hole_follows_the_sphere() {
    run().unwrap();
}
