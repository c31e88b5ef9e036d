//! A hole cut into a sphere, filled and faired with G¹ and with G² continuity.
//!
//! `cargo run --release --example hole_filling`: prints how far each patch's new vertices lie from the
//! true sphere, and fails when a patch is missing, leaves the mesh open, or strays further than its
//! tolerance (5% of the radius for G¹, whose thin plate is flatter than a sphere; 0.5% for G²).

use beltrami::fairing::{fill_holes_report, Continuity, FairOptions, HoleOutcome};
use beltrami::{shapes, Topology, TriMesh};

/// Fills the one hole of `open` at `continuity`; the largest distance of a new vertex from the unit
/// sphere.
fn fill(open: &TriMesh, continuity: Continuity) -> Result<f64, Box<dyn std::error::Error>> {
    let mut options = FairOptions::default();
    options.continuity = continuity;
    let (filled, reports) = fill_holes_report(open, None, &options)?;
    let closed = Topology::new(&filled)?.is_closed();
    let reached = |r: &HoleOutcome| matches!(r, HoleOutcome::Filled { continuity: c, .. } if *c == continuity);
    if reports.len() != 1 || !reached(&reports[0].outcome) || !closed {
        return Err(format!("the hole was not closed at {continuity:?}: {reports:?}").into());
    }
    let new = &filled.positions()[open.vertex_count()..];
    let distance = |q: &[f64; 3]| ((q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() - 1.0).abs();
    let largest = new.iter().map(distance).fold(0.0, f64::max);
    let mean = new.iter().map(distance).sum::<f64>() / new.len() as f64;
    println!("{continuity:?}: {} new vertices, off the sphere by {largest:.2e} at most, {mean:.2e} on average", new.len());
    Ok(largest)
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    // The unit icosphere without the faces whose centroid lies above z = 0.7 (the cut-off vertices
    // stay, unused: a fill never moves or renumbers the original vertices).
    let sphere = shapes::icosphere(1.0, 4);
    let p = sphere.positions();
    let above = |f: &&[u32; 3]| f.iter().map(|&v| p[v as usize][2]).sum::<f64>() > 3.0 * 0.7;
    let kept = sphere
        .faces()
        .iter()
        .filter(|f| !above(f))
        .copied()
        .collect();
    let open = TriMesh::new(p.to_vec(), kept)?;
    let rim = Topology::new(&open)?.boundary_loops()[0].len();
    println!("the unit sphere with a hole of {rim} rim vertices");
    for (continuity, tolerance) in [(Continuity::G1, 0.05), (Continuity::G2, 0.005)] {
        let largest = fill(&open, continuity)?;
        if !(largest <= tolerance) {
            return Err(
                format!("the {continuity:?} patch strays {largest:.2e} from the sphere").into(),
            );
        }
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
