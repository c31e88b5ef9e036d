//! The test catalogue checks itself: every mesh is what its entry claims (manifold, closed or not,
//! planar or not, Euler characteristic), the sliver has the stated relative area, and the bow-tie
//! is a valid `TriMesh` that only `Topology` rejects.

mod common;

use beltrami::{Error, Topology};

#[test]
fn catalogue_entries_are_what_they_claim() {
    let cases = common::catalogue();
    assert!(cases.len() >= 25);
    for case in &cases {
        let t = case.topology();
        assert_eq!(t.is_closed(), case.closed, "{}", case.name);
        let planar = case.mesh.positions().iter().all(|p| p[2] == 0.0);
        assert_eq!(planar, case.planar, "{}", case.name);
        assert!(case.mesh.check_geometry().is_ok(), "{}", case.name);
        let edges: usize = (0..case.mesh.vertex_count())
            .map(|i| t.valence(i))
            .sum::<usize>()
            / 2;
        let boundary_edges: usize = t.boundary_loops().iter().map(Vec::len).sum();
        // Both ends of every edge (boundary edges included) list it in their rings.
        let chi = case.mesh.vertex_count() as i64 - edges as i64 + case.mesh.face_count() as i64;
        let expected = match case.name.as_str() {
            "torus" | "jittered torus" => 0,
            _ if case.closed => 2,
            _ => 1, // discs: fans, grids, the cone
        };
        assert_eq!(
            chi, expected,
            "{} (boundary edges {boundary_edges})",
            case.name
        );
    }
}

#[test]
fn the_sliver_has_the_stated_relative_area() {
    for relative in [1e-6, 1e-10] {
        let mesh = common::near_degenerate(relative);
        let sliver = mesh.face_area(common::SLIVER_FACE);
        // The split face's three parts add up to the original face.
        let n = mesh.face_count();
        let whole = sliver + mesh.face_area(n - 2) + mesh.face_area(n - 1);
        let ratio = sliver / whole;
        assert!(
            (ratio / relative - 1.0).abs() < 1e-4,
            "ratio {ratio:e} for {relative:e}"
        );
    }
}

#[test]
fn the_bow_tie_is_a_valid_mesh_with_a_non_manifold_vertex() {
    let mesh = common::non_manifold_vertex();
    assert!(mesh.check_geometry().is_ok());
    assert!(matches!(
        Topology::strict(&mesh),
        Err(Error::NonManifoldVertex { vertex: 0, .. })
    ));
}
