//! A topology belongs to the mesh it was built from: every entry point taking `(mesh, topology)`
//! refuses a topology of another mesh with the same vertex count (before, only the counts were
//! compared and such a pair gave wrong values), and accepts the same connectivity with moved
//! positions. [`Surface`] keeps the two together, and its methods equal the free functions.

use beltrami::flow::{self, Flow, FlowOptions, Stepping};
use beltrami::mesh::repair;
use beltrami::operator::jet;
use beltrami::{assemble, curvature, shapes, Error, Scheme, Surface, Topology, TriMesh};

/// The torus with the diagonal of one quad flipped: same vertex count, other faces.
fn flipped_diagonal(mesh: &TriMesh) -> TriMesh {
    let mut faces = mesh.faces().to_vec();
    // shapes::torus splits quad (a, b, c, d) into (a, b, c) and (a, c, d).
    let ([a, b, c], [a2, c2, d]) = (faces[0], faces[1]);
    assert_eq!(
        (a, c),
        (a2, c2),
        "the torus's first two faces share the diagonal"
    );
    faces[0] = [a, b, d];
    faces[1] = [b, c, d];
    TriMesh::new(mesh.positions().to_vec(), faces).unwrap()
}

fn is_topology_mismatch(e: &Error) -> bool {
    matches!(e, Error::InvalidOption { name: "topology", message } if message.contains("another mesh"))
}

#[test]
fn a_topology_of_another_mesh_with_the_same_vertex_count_is_refused_everywhere() {
    let mesh = shapes::torus(1.0, 0.4, 24, 12);
    let other = flipped_diagonal(&mesh);
    assert_eq!(mesh.vertex_count(), other.vertex_count());
    let wrong = Topology::new(&other).unwrap();
    assert!(!wrong.belongs_to(&mesh));
    for scheme in [
        Scheme::Meyer,
        Scheme::Fitting,
        Scheme::LoopGradient,
        Scheme::Jet,
    ] {
        let e = assemble(&mesh, &wrong, scheme).unwrap_err();
        assert!(is_topology_mismatch(&e), "{scheme}: {e}");
    }
    let op = assemble(&other, &wrong, Scheme::Meyer).unwrap();
    assert!(is_topology_mismatch(
        &curvature::mean_curvature(&mesh, &wrong, &op).unwrap_err()
    ));
    assert!(is_topology_mismatch(
        &curvature::gaussian_curvature(&mesh, &wrong).unwrap_err()
    ));
    assert!(is_topology_mismatch(
        &jet::principal_curvatures(&mesh, &wrong).unwrap_err()
    ));
    assert!(is_topology_mismatch(
        &flow::implicit_time_step(&mesh, &wrong, Flow::MeanCurvature).unwrap_err()
    ));
    assert!(is_topology_mismatch(
        &repair::split_non_manifold(&mesh, &wrong).unwrap_err()
    ));
    let mut moved = mesh.clone();
    let mut options = FlowOptions::default();
    options.stepping = Stepping::SemiImplicit;
    options.dt = 1e-3;
    options.steps = 1;
    let e = flow::evolve(&mut moved, &wrong, &options, None, &mut |_, _| true).unwrap_err();
    assert!(is_topology_mismatch(&e), "{e}");
    assert_eq!(moved, mesh, "a refused flow leaves the mesh as it was");
    assert!(is_topology_mismatch(
        &Surface::from_parts(mesh, wrong).unwrap_err()
    ));
}

#[test]
fn the_same_connectivity_is_accepted_with_moved_positions_and_when_built_anew() {
    let mesh = shapes::torus(1.0, 0.4, 24, 12);
    let topology = Topology::new(&mesh).unwrap();
    let scaled: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .map(|p| p.map(|c| 2.0 * c))
        .collect();
    let mut moved = mesh.clone();
    moved.set_positions(scaled.clone()).unwrap();
    let rebuilt = TriMesh::new(scaled, mesh.faces().to_vec()).unwrap();
    for m in [&mesh, &moved, &rebuilt] {
        assert!(topology.belongs_to(m));
        assert!(assemble(m, &topology, Scheme::Meyer).is_ok());
    }
    // The torus of radii (2, 0.8): H halves.
    let h = curvature::mean_curvature(
        &moved,
        &topology,
        &assemble(&moved, &topology, Scheme::Meyer).unwrap(),
    )
    .unwrap();
    let h1 = curvature::mean_curvature(
        &mesh,
        &topology,
        &assemble(&mesh, &topology, Scheme::Meyer).unwrap(),
    )
    .unwrap();
    for (a, b) in h.iter().zip(&h1) {
        assert!((2.0 * a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} {b}");
    }
}

#[test]
fn surface_methods_equal_the_free_functions() {
    let mesh = shapes::torus(1.0, 0.4, 24, 12);
    let topology = Topology::new(&mesh).unwrap();
    let surface = Surface::new(mesh.clone()).unwrap();
    for scheme in [Scheme::Meyer, Scheme::Jet, Scheme::AveragedGradient] {
        let a = surface.assemble(scheme).unwrap();
        let b = assemble(&mesh, &topology, scheme).unwrap();
        assert_eq!(a.matrix(), b.matrix(), "{scheme}");
        assert_eq!(a.status(), b.status(), "{scheme}");
        assert_eq!(
            surface.mean_curvature(&a).unwrap(),
            curvature::mean_curvature(&mesh, &topology, &b).unwrap()
        );
    }
    let pattern = surface.two_ring_pattern();
    assert_eq!(
        surface
            .assemble_with_pattern(Scheme::LoopGradient, &pattern)
            .unwrap()
            .matrix(),
        assemble(&mesh, &topology, Scheme::LoopGradient)
            .unwrap()
            .matrix()
    );
    assert_eq!(
        surface.gaussian_curvature(),
        curvature::gaussian_curvature(&mesh, &topology).unwrap()
    );
    let jet_field = surface.principal_curvatures().unwrap();
    let free = jet::principal_curvatures(&mesh, &topology).unwrap();
    assert_eq!(format!("{jet_field:?}"), format!("{free:?}"));

    // A flow moves the surface's positions and keeps its connectivity usable.
    let mut options = FlowOptions::default();
    options.stepping = Stepping::SemiImplicit;
    options.dt = 1e-3;
    options.steps = 2;
    let mut by_surface = surface.clone();
    by_surface.evolve(&options, None, &mut |_, _| true).unwrap();
    let mut by_free = mesh.clone();
    flow::evolve(&mut by_free, &topology, &options, None, &mut |_, _| true).unwrap();
    assert_eq!(by_surface.positions(), by_free.positions());
    assert_ne!(by_surface.positions(), mesh.positions());
    assert!(by_surface.assemble(Scheme::Meyer).is_ok());
    let (m, t) = by_surface.into_parts();
    assert!(t.belongs_to(&m));
}
