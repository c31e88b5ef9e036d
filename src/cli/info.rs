//! `beltrami info`: counts, boundary loops, valence histogram and every validation finding.

use std::path::PathBuf;

use beltrami::mesh::{validate, Severity};
use beltrami::{Result, Topology};

/// Arguments of `beltrami info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file (OBJ, PLY, OFF, STL). Without it, the built-in torus.
    pub mesh: Option<PathBuf>,
}

/// Runs `beltrami info`. Exits with an error when the mesh has a fatal finding.
pub fn run(args: Args) -> Result<()> {
    let mesh = super::load_mesh(args.mesh.as_deref())?;
    println!("vertices {}", mesh.vertex_count());
    println!("faces {}", mesh.face_count());
    let area = beltrami::curvature::surface_area(&mesh);
    let (lo, hi) = mesh.bounding_box();
    if area.is_finite() {
        println!("area {area:.6e}");
    } else {
        println!(
            "area beyond {:.6e} (not representable as a double)",
            f64::MAX
        );
    }
    println!(
        "bounding box [{:.4}, {:.4}, {:.4}] – [{:.4}, {:.4}, {:.4}]",
        lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
    );
    let findings = validate(&mesh);
    if let Ok(topology) = Topology::new(&mesh) {
        let loops = topology.boundary_loops();
        let edges = (0..mesh.vertex_count())
            .map(|i| topology.valence(i))
            .sum::<usize>()
            + loops.iter().map(|l| l.len()).sum::<usize>();
        let edges = edges / 2;
        let chi = mesh.vertex_count() as i64 - edges as i64 + mesh.face_count() as i64;
        println!("edges {edges}");
        println!("euler characteristic {chi}");
        println!("boundary loops {}", loops.len());
        for (k, l) in loops.iter().enumerate() {
            println!("  loop {k}: {} vertices", l.len());
        }
        let mut histogram = std::collections::BTreeMap::new();
        for i in 0..mesh.vertex_count() {
            let kind = if topology.is_boundary(i) {
                "boundary"
            } else {
                "interior"
            };
            *histogram
                .entry((kind, topology.valence(i)))
                .or_insert(0usize) += 1;
        }
        println!("valence histogram");
        for ((kind, v), count) in histogram {
            println!("  {kind} valence {v}: {count}");
        }
    }
    if findings.is_empty() {
        println!("findings none");
    } else {
        println!("findings {}", findings.len());
        for f in &findings {
            let tag = match f.severity {
                Severity::Fatal => "error",
                Severity::Note => "note",
            };
            println!("  {tag}: {}", f.message);
        }
    }
    if let Some(e) = findings
        .iter()
        .find(|f| f.severity == Severity::Fatal)
        .and_then(|f| f.error.clone())
    {
        return Err(e);
    }
    Ok(())
}
