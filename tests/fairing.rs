//! Hole filling and fairing on holes built in code: a non-convex loop, a curved saddle loop, an
//! island, a hole next to a sharp crease, a sphere cap, a plane, a 10,000-vertex hole. Each fill
//! is checked for folded or degenerate triangles and for original vertices kept bit for bit.

use beltrami::fairing::{
    fair_region, fill_holes, fill_holes_report, Continuity, FairOptions, Hole, HoleOutcome,
};
use beltrami::flow::Flow;
use beltrami::geometry::{dot, norm, sub, triangle_area, unit_normal};
use beltrami::{shapes, Error, Topology, TriMesh};
use std::collections::HashMap;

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

/// A `k × k`-cell grid over [−1, 1]² lifted to `z = height(x, y)`, alternating diagonals.
fn grid(k: usize, height: impl Fn(f64, f64) -> f64) -> TriMesh {
    let mut positions = Vec::new();
    for j in 0..=k {
        for i in 0..=k {
            let (x, y) = (
                -1.0 + 2.0 * i as f64 / k as f64,
                -1.0 + 2.0 * j as f64 / k as f64,
            );
            positions.push([x, y, height(x, y)]);
        }
    }
    let id = |i: usize, j: usize| (j * (k + 1) + i) as u32;
    let mut faces = Vec::new();
    for j in 0..k {
        for i in 0..k {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                faces.push([a, b, c]);
                faces.push([a, c, d]);
            } else {
                faces.push([a, b, d]);
                faces.push([b, c, d]);
            }
        }
    }
    TriMesh::new(positions, faces).unwrap()
}

fn assert_originals_kept(before: &TriMesh, after: &TriMesh) {
    assert!(after.vertex_count() >= before.vertex_count());
    for (i, (p, q)) in before.positions().iter().zip(after.positions()).enumerate() {
        assert_eq!(
            p.map(f64::to_bits),
            q.map(f64::to_bits),
            "original vertex {i} moved"
        );
    }
    assert_eq!(&after.faces()[..before.face_count()], before.faces());
}

/// Largest angle between the normals of two faces sharing an edge, over the edges of the new
/// faces (from `first_face` on), and the smallest new face's area relative to its longest edge².
fn fold_and_degeneracy(mesh: &TriMesh, first_face: usize) -> (f64, f64) {
    let p = |v: u32| mesh.positions()[v as usize];
    let mut by_edge: HashMap<(u32, u32), [f64; 3]> = HashMap::new();
    for t in mesh.faces() {
        let n = unit_normal(p(t[0]), p(t[1]), p(t[2]));
        for e in 0..3 {
            by_edge.insert((t[e], t[(e + 1) % 3]), n);
        }
    }
    let mut worst: f64 = 0.0;
    let mut thinnest = f64::INFINITY;
    for t in &mesh.faces()[first_face..] {
        let n = unit_normal(p(t[0]), p(t[1]), p(t[2]));
        let longest = (0..3)
            .map(|e| norm(sub(p(t[(e + 1) % 3]), p(t[e]))))
            .fold(0.0, f64::max);
        thinnest = thinnest.min(triangle_area(p(t[0]), p(t[1]), p(t[2])) / (longest * longest));
        for e in 0..3 {
            if let Some(&m) = by_edge.get(&(t[(e + 1) % 3], t[e])) {
                worst = worst.max(dot(n, m).clamp(-1.0, 1.0).acos().to_degrees());
            }
        }
    }
    (worst, thinnest)
}

/// Fills every hole and checks the common properties: every hole filled, the result manifold and
/// consistently oriented, originals kept, no edge of the patch bent past 90°, no sliver.
/// Only the holes not through vertex `skip` (a grid's border passes through its corner 0) when
/// `skip` is given.
fn fill_and_check(holed: &TriMesh, options: &FairOptions) -> TriMesh {
    fill_and_check_except(holed, options, None)
}

fn fill_and_check_except(holed: &TriMesh, options: &FairOptions, skip: Option<u32>) -> TriMesh {
    let topology = Topology::new(holed).unwrap();
    let holes: Vec<Hole> = (0..topology.boundary_loops().len())
        .filter(|&l| skip.map_or(true, |v| !topology.boundary_loops()[l].contains(&v)))
        .map(Hole::new)
        .collect();
    let (filled, reports) = fill_holes_report(holed, Some(&holes), options).unwrap();
    for r in &reports {
        assert!(
            matches!(r.outcome, HoleOutcome::Filled { .. }),
            "hole {}: {:?}",
            r.hole,
            r.outcome
        );
    }
    Topology::new(&filled).unwrap();
    assert_originals_kept(holed, &filled);
    let (fold, thin) = fold_and_degeneracy(&filled, holed.face_count());
    println!("largest bend {fold:.1}°, thinnest face area/longest² {thin:.2e}");
    assert!(fold < 90.0, "an edge bends by {fold}°");
    assert!(thin > 1e-4, "a sliver: area/longest² = {thin}");
    filled
}

fn loops(mesh: &TriMesh) -> usize {
    Topology::new(mesh).unwrap().boundary_loops().len()
}

/// A star-shaped, strongly non-convex hole in a plane: filled flat, the new vertices on the plane
/// to 1e-12 (the steady state of a planar rim is the plane).
#[test]
fn non_convex_hole_in_a_plane_stays_planar() {
    let holed = remove_vertices(&grid(40, |_, _| 0.0), |p| {
        let (r, t) = (p[0].hypot(p[1]), p[1].atan2(p[0]));
        r < 0.35 + 0.25 * (5.0 * t).cos()
    });
    assert_eq!(loops(&holed), 2);
    for continuity in [Continuity::G0, Continuity::G1, Continuity::G2] {
        let mut o = FairOptions::default();
        o.continuity = continuity;
        let filled = fill_and_check_except(&holed, &o, Some(0));
        let off = filled.positions()[holed.vertex_count()..]
            .iter()
            .map(|p| p[2].abs())
            .fold(0.0, f64::max);
        println!("{continuity:?}: largest |z| of the patch {off:.1e}");
        assert!(off < 1e-12, "{continuity:?}: off the plane by {off}");
        assert!(filled.vertex_count() > holed.vertex_count() + 20);
    }
}

/// A hole in the saddle z = x² − y²: the patch is within 2 % of the hole's diameter of the true
/// surface (a saddle is not biharmonic, so not exact), and nothing folds.
#[test]
fn curved_saddle_hole() {
    let saddle = |x: f64, y: f64| x * x - y * y;
    let holed = remove_vertices(&grid(40, saddle), |p| p[0].hypot(p[1] - 0.1) < 0.45);
    for continuity in [Continuity::G1, Continuity::G2] {
        let mut o = FairOptions::default();
        o.continuity = continuity;
        let filled = fill_and_check_except(&holed, &o, Some(0));
        let err = filled.positions()[holed.vertex_count()..]
            .iter()
            .map(|p| (p[2] - saddle(p[0], p[1])).abs())
            .fold(0.0, f64::max);
        println!("saddle {continuity:?}: largest |z − (x² − y²)| {err:.2e}");
        assert!(err < 0.02 * 0.9, "{continuity:?}: {err}");
    }
}

/// An annulus cut out of a plane leaves a disc floating inside the hole: filled with the disc as
/// an island, one connected planar patch joins both loops.
#[test]
fn hole_with_an_island() {
    let holed = remove_vertices(&grid(40, |_, _| 0.0), |p| {
        let r = p[0].hypot(p[1]);
        r > 0.2 && r < 0.55
    });
    let topology = Topology::new(&holed).unwrap();
    let radius = |l: &Vec<u32>| {
        l.iter()
            .map(|&v| norm(holed.positions()[v as usize]))
            .fold(0.0, f64::max)
    };
    let mut order: Vec<usize> = (0..3).collect();
    order.sort_by(|&a, &b| {
        radius(&topology.boundary_loops()[a]).total_cmp(&radius(&topology.boundary_loops()[b]))
    });
    let (island, outer) = (order[0], order[1]);
    let hole = Hole {
        outer,
        islands: vec![island],
    };
    let (filled, reports) =
        fill_holes_report(&holed, Some(&[hole]), &FairOptions::default()).unwrap();
    assert!(
        matches!(reports[0].outcome, HoleOutcome::Filled { .. }),
        "{:?}",
        reports[0]
    );
    assert_originals_kept(&holed, &filled);
    let topology = Topology::new(&filled).unwrap();
    assert_eq!(
        topology.boundary_loops().len(),
        1,
        "only the grid's border remains"
    );
    let (fold, thin) = fold_and_degeneracy(&filled, holed.face_count());
    assert!(fold < 90.0 && thin > 1e-4, "bend {fold}°, sliver {thin}");
    let off = filled.positions()[holed.vertex_count()..]
        .iter()
        .map(|p| p[2].abs())
        .fold(0.0, f64::max);
    assert!(off < 1e-12, "off the plane by {off}");
}

/// A hole beside a 90° crease (the roof z = −|x|), its rim one cell from the ridge: filled without
/// a fold, G⁰ through G², and the patch stays under the roof's ridge.
#[test]
fn hole_next_to_a_sharp_crease() {
    let holed = remove_vertices(&grid(40, |x, _| -x.abs()), |p| {
        (p[0] - 0.35).hypot(p[1]) < 0.25
    });
    for continuity in [Continuity::G0, Continuity::G1, Continuity::G2] {
        let mut o = FairOptions::default();
        o.continuity = continuity;
        let filled = fill_and_check_except(&holed, &o, Some(0));
        let top = filled.positions()[holed.vertex_count()..]
            .iter()
            .map(|p| p[2])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(top < 0.0, "{continuity:?}: the patch rises to {top}");
    }
}

/// A unit sphere with the cap z > 0.7 removed and refilled by the steady state. G² (`Δ³x = 0`)
/// reproduces the sphere to 1 % of r. G¹'s thin plate is not exact on a sphere (there
/// `Δ²x = 4x/r⁴`; a clamped plate on a cap of geodesic radius ρ sags by about ρ⁴/16 in the sphere's
/// own metric, 1.6 % here): it is held to 5 %.
#[test]
fn sphere_cap_refilled_to_one_percent() {
    let holed = remove_vertices(&shapes::icosphere(1.0, 4), |p| p[2] > 0.7);
    for (continuity, tolerance) in [(Continuity::G2, 0.01), (Continuity::G1, 0.05)] {
        let mut o = FairOptions::default();
        o.continuity = continuity;
        let filled = fill_and_check(&holed, &o);
        assert!(Topology::new(&filled).unwrap().is_closed());
        let err = filled.positions()[holed.vertex_count()..]
            .iter()
            .map(|&p| (norm(p) - 1.0).abs())
            .fold(0.0, f64::max);
        println!(
            "cap {continuity:?}: {} new vertices, largest | |p| − 1 | {err:.3e}",
            filled.vertex_count() - holed.vertex_count()
        );
        assert!(err < tolerance, "{continuity:?}: {err}");
    }
}

/// A hole of 10,000 vertices (an annulus of 20,000 thin triangles around it): filled, with at most
/// 8 new vertices per rim vertex (the rim's density would need about n²/12 ≈ 8·10⁶).
#[test]
fn ten_thousand_vertex_hole_stays_linear() {
    let n = 10_000;
    let mut positions = Vec::new();
    for (ring, r) in [1.0, 1.01].into_iter().enumerate() {
        for k in 0..n {
            let t = std::f64::consts::TAU * (k as f64 + 0.5 * ring as f64) / n as f64;
            positions.push([r * t.cos(), r * t.sin(), 0.0]);
        }
    }
    let mut faces = Vec::new();
    for k in 0..n {
        let (a, b) = (k as u32, ((k + 1) % n) as u32);
        let (c, d) = ((n + k) as u32, (n + (k + 1) % n) as u32);
        faces.push([a, c, b]);
        faces.push([b, c, d]);
    }
    let annulus = TriMesh::new(positions, faces).unwrap();
    let topology = Topology::new(&annulus).unwrap();
    let inner = topology
        .boundary_loops()
        .iter()
        .position(|l| l.contains(&0))
        .unwrap();
    let mut o = FairOptions::default();
    o.continuity = Continuity::G0;
    let (filled, reports) = fill_holes_report(&annulus, Some(&[Hole::new(inner)]), &o).unwrap();
    let HoleOutcome::Filled { new_vertices, .. } = reports[0].outcome else {
        panic!("{:?}", reports[0]);
    };
    println!("10,000-vertex hole: {new_vertices} new vertices");
    assert!(new_vertices <= 8 * n, "{new_vertices} new vertices");
    assert_originals_kept(&annulus, &filled);
    let (fold, _) = fold_and_degeneracy(&filled, annulus.face_count());
    assert!(fold < 90.0, "bend {fold}°");
}

/// Per-hole control: fill one of two holes; skip one over the size limit; the lone triangle is
/// skipped with the reason, not refused as a duplicate face.
#[test]
fn per_hole_control_and_reports() {
    let holed = remove_vertices(&shapes::icosphere(1.0, 3), |p| p[2] > 0.8 || p[0] < -0.85);
    let topology = Topology::new(&holed).unwrap();
    assert_eq!(topology.boundary_loops().len(), 2);
    let (one, reports) =
        fill_holes_report(&holed, Some(&[Hole::new(1)]), &FairOptions::default()).unwrap();
    assert_eq!(reports.len(), 1);
    assert_eq!(reports[0].hole, 1);
    assert_eq!(loops(&one), 1);
    assert_originals_kept(&holed, &one);

    let smaller = topology
        .boundary_loops()
        .iter()
        .map(Vec::len)
        .min()
        .unwrap();
    let mut o = FairOptions::default();
    o.max_hole_vertices = smaller - 1;
    let (none, reports) = fill_holes_report(&holed, None, &o).unwrap();
    assert!(
        reports
            .iter()
            .all(|r| matches!(r.outcome, HoleOutcome::Skipped(_))),
        "{reports:?}"
    );
    assert_eq!(none, holed);

    let lone = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let (same, reports) = fill_holes_report(&lone, None, &FairOptions::default()).unwrap();
    assert_eq!(same, lone);
    let HoleOutcome::Skipped(why) = &reports[0].outcome else {
        panic!("{:?}", reports[0]);
    };
    assert!(why.contains("face 0"), "{why}");
    assert!(fill_holes(&lone, &FairOptions::default()).is_ok());
    assert!(matches!(
        fill_holes_report(&lone, Some(&[Hole::new(3)]), &FairOptions::default()),
        Err(Error::InvalidOption { name: "hole", .. })
    ));
}

/// The paper's flows still fair (`flow: Some(..)`), each hole with its own time step.
#[test]
fn flows_still_fill() {
    let holed = remove_vertices(&shapes::icosphere(1.0, 3), |p| p[2] > 0.7);
    for flow in [Flow::SurfaceDiffusion, Flow::Willmore, Flow::MeanCurvature] {
        let mut o = FairOptions::default();
        o.flow = Some(flow);
        let filled = fill_and_check(&holed, &o);
        let err = filled.positions()[holed.vertex_count()..]
            .iter()
            .map(|&p| (norm(p) - 1.0).abs())
            .fold(0.0, f64::max);
        println!("{}: largest | |p| − 1 | {err:.3e}", flow.name());
        // Mean curvature flow's steady state is a minimal surface, flatter than the cap.
        if flow != Flow::MeanCurvature {
            assert!(err < 0.01, "{}: {err}", flow.name());
        }
    }
}

/// `fair_region` by the steady state (G²) moves only the region: a dented patch of a sphere is
/// pushed back out to 1 %, the rest is bit-for-bit unchanged; a region of the wrong length is
/// refused.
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
    let mut g2 = FairOptions::default();
    g2.continuity = Continuity::G2;
    fair_region(&mut mesh, &topology, &region, &g2, &mut |_, _| true).unwrap();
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

/// Two square holes in a plane touching at one corner, the touching point held by two vertices
/// (as meshes with holes cut out store it): one boundary loop that passes twice through that
/// point. Each side is closed on its own (a single disc would fold through the point), flat, and
/// two zero-area faces join the two copies of the point; the report says so.
#[test]
fn loop_pinched_at_a_doubled_vertex_is_closed_side_by_side() {
    let k = 8;
    let plane = grid(k, |_, _| 0.0);
    let id = |i: usize, j: usize| (j * (k + 1) + i) as u32;
    let removed = |i: usize, j: usize| {
        (2..4).contains(&i) && (2..4).contains(&j) || (4..6).contains(&i) && (4..6).contains(&j)
    };
    let mut positions = plane.positions().to_vec();
    let pinch = id(4, 4);
    let copy = positions.len() as u32;
    positions.push(positions[pinch as usize]);
    let mut faces = Vec::new();
    for (c, pair) in plane.faces().chunks(2).enumerate() {
        let (i, j) = (c % k, c / k);
        if removed(i, j) {
            continue;
        }
        for t in pair {
            // The cell above-left of the pinch takes the copy, so each vertex has one fan.
            faces.push(if (i, j) == (3, 4) {
                t.map(|v| if v == pinch { copy } else { v })
            } else {
                *t
            });
        }
    }
    let holed = TriMesh::new(positions, faces).unwrap();
    let topology = Topology::new(&holed).unwrap();
    let hole = topology
        .boundary_loops()
        .iter()
        .position(|l| l.contains(&pinch))
        .unwrap();
    assert!(
        topology.boundary_loops()[hole].contains(&copy),
        "one loop through both copies"
    );
    let (filled, reports) =
        fill_holes_report(&holed, Some(&[Hole::new(hole)]), &FairOptions::default()).unwrap();
    let HoleOutcome::Filled { note, .. } = &reports[0].outcome else {
        panic!("{:?}", reports[0]);
    };
    assert!(note.contains("zero-area"), "{note}");
    Topology::new(&filled).unwrap();
    assert_eq!(loops(&filled), loops(&holed) - 1);
    assert_originals_kept(&holed, &filled);
    let new_faces = &filled.faces()[holed.face_count()..];
    let p = |v: u32| filled.positions()[v as usize];
    let zero_area = new_faces
        .iter()
        .filter(|t| triangle_area(p(t[0]), p(t[1]), p(t[2])) == 0.0)
        .count();
    assert_eq!(zero_area, 2);
    for t in new_faces {
        for &v in t {
            assert!(
                p(v)[2].abs() < 1e-12,
                "vertex {v} off the plane: {:?}",
                p(v)
            );
        }
        let n = unit_normal(p(t[0]), p(t[1]), p(t[2]));
        assert!(n == [0.0; 3] || n[2] > 0.999, "a face turned over: {n:?}");
    }
}

/// A skew quadrilateral loop, two faces of a regular tetrahedron removed: every triangulation of
/// it bends its diagonal by 109.5° (the tetrahedron's), more than 90°, and no patch can do better.
/// The hole is filled, closing the tetrahedron, and the report says the loop forces the bend.
#[test]
fn loop_whose_every_triangulation_folds_is_filled_and_reported() {
    let positions = vec![
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let all = [[0u32, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];
    let holed = TriMesh::new(positions, all[..2].to_vec()).unwrap();
    let (filled, reports) = fill_holes_report(&holed, None, &FairOptions::default()).unwrap();
    let HoleOutcome::Filled { note, .. } = &reports[0].outcome else {
        panic!("{:?}", reports[0]);
    };
    assert!(note.contains("as the loop forces"), "{note}");
    assert!(Topology::new(&filled).unwrap().is_closed());
    assert_originals_kept(&holed, &filled);
    let sorted = |t: &[u32; 3]| {
        let mut t = *t;
        t.sort_unstable();
        t
    };
    let mut new: Vec<[u32; 3]> = filled.faces()[2..].iter().map(sorted).collect();
    let mut removed: Vec<[u32; 3]> = all[2..].iter().map(sorted).collect();
    new.sort_unstable();
    removed.sort_unstable();
    assert_eq!(
        new, removed,
        "the patch is the tetrahedron's two missing faces"
    );
    let (fold, _) = fold_and_degeneracy(&filled, 2);
    let tetrahedron = (1.0f64 / 3.0).acos().to_degrees();
    assert!((fold - (180.0 - tetrahedron)).abs() < 1e-9, "bend {fold}°");
}
