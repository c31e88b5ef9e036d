//! `beltrami info`: counts, boundary loops, valence histogram and every finding, grouped by kind
//! with counts and the first few elements. The mesh is shown as the file has it (no repair); the
//! orientation repair the other commands apply is described, not applied.

use std::collections::BTreeMap;
use std::path::PathBuf;

use beltrami::mesh::{repair, Defect};
use beltrami::{Result, Topology, TriMesh};

/// Arguments of `beltrami info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file (OBJ, PLY, OFF, STL). Without it, the built-in torus.
    pub mesh: Option<PathBuf>,
}

/// How many elements of each kind of finding are printed.
const FIRST_FEW: usize = 5;

/// Runs `beltrami info`. Findings are reported, never refused: the exit status is 0 whenever the
/// file could be read.
pub fn run(args: Args) -> Result<()> {
    let mesh = super::load_mesh(args.mesh.as_deref())?;
    print_geometry(&mesh);
    let topology = Topology::new(&mesh)?;
    print_topology(&mesh, &topology);
    let (_, orient) = repair::orient(&mesh);
    if orient.flipped_faces.is_empty() {
        println!(
            "orientation consistent ({} components, {} closed)",
            orient.components, orient.closed_components
        );
    } else {
        println!(
            "orientation: the other commands flip {} faces ({} components, {} closed; first: {})",
            orient.flipped_faces.len(),
            orient.components,
            orient.closed_components,
            super::first_few(&orient.flipped_faces)
        );
    }
    print_findings(&findings(&mesh, &topology, &orient));
    Ok(())
}

/// Counts, area and bounding box.
fn print_geometry(mesh: &TriMesh) {
    println!("vertices {}", mesh.vertex_count());
    println!("faces {}", mesh.face_count());
    let area = beltrami::curvature::surface_area(mesh);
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
}

/// Edges, Euler characteristic, boundary loops and the valence histogram.
fn print_topology(mesh: &TriMesh, topology: &Topology) {
    let loops = topology.boundary_loops();
    // Each edge is in the rings of both its ends; faces left out as duplicates do not count.
    let edges = topology.edge_count();
    let faces = mesh.face_count() - topology.dropped_faces().len();
    let chi = mesh.vertex_count() as i64 - edges as i64 + faces as i64;
    println!("edges {edges}");
    println!("euler characteristic {chi}");
    println!("boundary loops {}", loops.len());
    for (k, l) in loops.iter().enumerate() {
        println!("  loop {k}: {} vertices", l.len());
    }
    let mut histogram = BTreeMap::new();
    for i in 0..mesh.vertex_count() {
        let kind = if topology.is_non_manifold(i) {
            "non-manifold"
        } else if topology.is_boundary(i) {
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

/// Findings, grouped by kind in a fixed order: each kind with its elements.
fn findings(
    mesh: &TriMesh,
    topology: &Topology,
    orient: &repair::OrientReport,
) -> Vec<(String, Vec<String>)> {
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    let mut add = |kind: &str, item: String| match groups.iter_mut().find(|g| g.0 == kind) {
        Some(g) => g.1.push(item),
        None => groups.push((kind.to_string(), vec![item])),
    };
    for d in topology.defects() {
        add(d.kind(), defect_item(d));
    }
    for f in 0..mesh.face_count() {
        if mesh.is_degenerate(f) {
            add("zero-area face", format!("face {f}"));
        }
    }
    for &v in topology.isolated() {
        add("isolated vertex", format!("vertex {v}"));
    }
    for &f in &orient.non_orientable {
        add(
            "non-orientable component",
            format!("the component of face {f}"),
        );
    }
    groups
}

/// The elements a defect names.
fn defect_item(d: &Defect) -> String {
    match *d {
        Defect::NonManifoldVertex { vertex, fans } => format!("vertex {vertex} ({fans} fans)"),
        Defect::NonManifoldEdge { a, b, faces } => format!("({a}, {b}) with {faces} faces"),
        Defect::InconsistentEdge { a, b, faces } => {
            format!("({a}, {b}) in faces {} and {}", faces[0], faces[1])
        }
        Defect::DuplicateFace { face, first } | Defect::OppositeFace { face, first } => {
            format!("face {face} of {first}")
        }
        _ => d.to_string(),
    }
}

/// Each kind of finding with its count and first few elements.
fn print_findings(groups: &[(String, Vec<String>)]) {
    if groups.is_empty() {
        println!("findings none");
        return;
    }
    let total: usize = groups.iter().map(|g| g.1.len()).sum();
    println!("findings {total}");
    for (kind, items) in groups {
        let more = if items.len() > FIRST_FEW { ", …" } else { "" };
        println!(
            "  {kind}: {} ({}{more})",
            items.len(),
            items[..items.len().min(FIRST_FEW)].join("; ")
        );
    }
    println!("  (each is confined to the vertices it touches; see the operators' statuses)");
}
