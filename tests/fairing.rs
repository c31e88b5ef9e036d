//! Hole filling and fairing: a spherical cap removed and refilled by G¹ surface diffusion comes back
//! spherical; several holes are all filled; original vertices never move; G⁰ really differs from G¹.

use beltrami::fairing::{fair_region, fill_holes, initial_patch, Continuity, FairOptions};
use beltrami::flow::Flow;
use beltrami::geometry::norm;
use beltrami::{shapes, Error, Topology, TriMesh};

/// `mesh` without the vertices for which `cut` holds (and their faces), re-indexed compactly.
fn remove_vertices(mesh: &TriMesh, cut: impl Fn([f64; 3]) -> bool) -> TriMesh {
    let keep: Vec<bool> = mesh.positions().iter().map(|&p| !cut(p)).collect();
    let mut index = vec![u32::MAX; mesh.vertex_count()];
    let mut positions = Vec::new();
    for (i, &p) in mesh.positions().iter().enumerate() {
        if keep[i] {
            index[i] = positions.len() as u32;
            positions.push(p);
        }
    }
    let faces = mesh
        .faces()
        .iter()
        .filter(|f| f.iter().all(|&v| keep[v as usize]))
        .map(|f| f.map(|v| index[v as usize]))
        .collect();
    TriMesh::new(positions, faces).unwrap()
}

/// Largest `| |p| − r |` over the vertices from `first` on.
fn patch_error(mesh: &TriMesh, first: usize, r: f64) -> f64 {
    mesh.positions()[first..]
        .iter()
        .map(|&p| (norm(p) - r).abs())
        .fold(0.0, f64::max)
}

fn assert_originals_kept(before: &TriMesh, after: &TriMesh) {
    assert!(after.vertex_count() >= before.vertex_count());
    assert_eq!(
        &after.positions()[..before.vertex_count()],
        before.positions()
    );
    assert_eq!(&after.faces()[..before.face_count()], before.faces());
}

fn options(flow: Flow, continuity: Continuity) -> FairOptions {
    let mut o = FairOptions::default();
    o.flow = flow;
    o.continuity = continuity;
    o
}

/// A unit sphere with the cap z > 0.7 removed, filled by G¹ surface diffusion: the patch lies
/// within 1 % of r of the sphere; the result is closed and consistently oriented.
#[test]
fn spherical_cap_refilled_by_g1_surface_diffusion() {
    let r = 1.0;
    let holed = remove_vertices(&shapes::icosphere(r, 4), |p| p[2] > 0.7);
    assert_eq!(Topology::new(&holed).unwrap().boundary_loops().len(), 1);
    let (initial, original) = initial_patch(&holed).unwrap();
    let before = patch_error(&initial, original, r);
    let filled = fill_holes(&holed, &options(Flow::SurfaceDiffusion, Continuity::G1)).unwrap();
    let topology = Topology::new(&filled).unwrap();
    assert!(topology.is_closed());
    assert_originals_kept(&holed, &filled);
    let err = patch_error(&filled, original, r);
    println!(
        "cap: {} new vertices, initial patch error {before:.3e}, faired {err:.3e} (r = {r})",
        filled.vertex_count() - original
    );
    assert!(err < 0.01 * r, "patch error {err}");
    assert!(before > 0.05, "the initial patch is flat, error {before}");
}

/// Two holes, both filled; the outside does not move at all.
#[test]
fn two_holes_both_filled() {
    let r = 2.0;
    let holed = remove_vertices(&shapes::icosphere(r, 4), |p| {
        p[2] > 0.75 * r || p[0] < -0.8 * r
    });
    assert_eq!(Topology::new(&holed).unwrap().boundary_loops().len(), 2);
    let filled = fill_holes(&holed, &options(Flow::SurfaceDiffusion, Continuity::G1)).unwrap();
    assert!(Topology::new(&filled).unwrap().is_closed());
    assert_originals_kept(&holed, &filled);
    let err = patch_error(&filled, holed.vertex_count(), r);
    println!("two holes: faired patch error {:.3e} r", err / r);
    assert!(err < 0.01 * r, "patch error {err}");
}

/// G⁰ (H = 0 on the rim) gives a flatter patch than G¹ on the same hole: the condition is used.
#[test]
fn g0_differs_from_g1() {
    let holed = remove_vertices(&shapes::icosphere(1.0, 4), |p| p[2] > 0.7);
    let n = holed.vertex_count();
    let g1 = fill_holes(&holed, &options(Flow::SurfaceDiffusion, Continuity::G1)).unwrap();
    let g0 = fill_holes(&holed, &options(Flow::SurfaceDiffusion, Continuity::G0)).unwrap();
    assert_originals_kept(&holed, &g0);
    let (e1, e0) = (patch_error(&g1, n, 1.0), patch_error(&g0, n, 1.0));
    println!("G1 error {e1:.3e}, G0 error {e0:.3e}");
    assert!(g0.positions().iter().flatten().all(|c| c.is_finite()));
    assert!(e0 > 2.0 * e1, "G0 {e0} vs G1 {e1}");
}

/// Willmore flow and the second-order flows fill too, without touching the original vertices.
#[test]
fn other_flows_fill() {
    let holed = remove_vertices(&shapes::icosphere(1.0, 3), |p| p[2] > 0.7);
    for flow in [
        Flow::Willmore,
        Flow::MeanCurvature,
        Flow::AveragedMeanCurvature,
    ] {
        let filled = fill_holes(&holed, &options(flow, Continuity::G1)).unwrap();
        assert!(
            Topology::new(&filled).unwrap().is_closed(),
            "{}",
            flow.name()
        );
        assert_originals_kept(&holed, &filled);
        assert!(filled.positions().iter().flatten().all(|c| c.is_finite()));
        if flow == Flow::Willmore {
            let err = patch_error(&filled, holed.vertex_count(), 1.0);
            println!("willmore: patch error {err:.3e}");
            assert!(err < 0.02, "willmore patch error {err}");
        }
    }
}

/// `fair_region` moves only the region: a dented patch of a sphere is pushed back out, the rest is
/// bit-for-bit unchanged.
#[test]
fn fair_region_moves_only_the_region() {
    let sphere = shapes::icosphere(1.0, 4);
    let region: Vec<bool> = sphere.positions().iter().map(|p| p[2] > 0.8).collect();
    let dented: Vec<[f64; 3]> = sphere
        .positions()
        .iter()
        .zip(&region)
        .map(|(&p, &r)| if r { [p[0], p[1], 0.8] } else { p })
        .collect();
    let mut mesh = TriMesh::new(dented, sphere.faces().to_vec()).unwrap();
    let before = mesh.clone();
    let topology = Topology::new(&mesh).unwrap();
    let mut calls = 0;
    fair_region(
        &mut mesh,
        &topology,
        &region,
        &FairOptions::default(),
        &mut |_, _| {
            calls += 1;
            true
        },
    )
    .unwrap();
    assert_eq!(calls, FairOptions::default().steps);
    for (i, (p, q)) in before.positions().iter().zip(mesh.positions()).enumerate() {
        if !region[i] {
            assert_eq!(p, q, "vertex {i} outside the region moved");
        }
    }
    let err = mesh
        .positions()
        .iter()
        .zip(&region)
        .filter(|(_, &r)| r)
        .map(|(&p, _)| (norm(p) - 1.0).abs())
        .fold(0.0, f64::max);
    println!("dent: faired error {err:.3e}");
    assert!(err < 0.01, "error {err}");
    // Wrong length: an error naming the array.
    assert!(matches!(
        fair_region(
            &mut mesh,
            &topology,
            &[true],
            &FairOptions::default(),
            &mut |_, _| true
        ),
        Err(Error::LengthMismatch { what: "region", .. })
    ));
}

/// A closed mesh has nothing to fill and comes back unchanged.
#[test]
fn closed_mesh_unchanged() {
    let sphere = shapes::icosphere(1.0, 2);
    assert_eq!(
        fill_holes(&sphere, &FairOptions::default()).unwrap(),
        sphere
    );
}

/// The base of an open cone (apex up, 45° slope): G⁰ surface diffusion (H = 0 on the rim) keeps
/// the planar patch flat, as ΔH = 0 with H = 0 gives H ≡ 0; G¹ continues the cone's slope, so the
/// patch first widens beyond the rim and closes below it.
#[test]
fn cone_base_filled() {
    let cone = shapes::cone(16, 4, 1.0);
    let n = cone.vertex_count();
    let g0 = fill_holes(&cone, &options(Flow::SurfaceDiffusion, Continuity::G0)).unwrap();
    assert!(Topology::new(&g0).unwrap().is_closed());
    assert_originals_kept(&cone, &g0);
    let flat = g0.positions()[n..]
        .iter()
        .map(|p| p[2].abs())
        .fold(0.0, f64::max);
    let g1 = fill_holes(&cone, &options(Flow::SurfaceDiffusion, Continuity::G1)).unwrap();
    assert_originals_kept(&cone, &g1);
    let patch = &g1.positions()[n..];
    let zmin = patch.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
    let rmax = patch.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
    println!("cone: G0 max |z| {flat:.2e}; G1 lowest z {zmin:.3}, widest {rmax:.3}");
    assert!(flat < 1e-9, "G0 patch not flat: {flat}");
    assert!(rmax > 1.05 && rmax < 2.0, "G1 widest {rmax}");
    assert!(zmin < -0.3 && zmin > -3.0, "G1 lowest z {zmin}");
}
