//! Curvature against closed forms: mean curvature of icospheres (H = 1/r) and of a torus
//! (`shapes::torus_mean_curvature`) from Δ³ and Δ⁴, Gaussian curvature by the angle defect on
//! both, and Gauss–Bonnet. Errors are printed (`cargo test --test curvature -- --nocapture`).

mod common;

use beltrami::{assemble, curvature, operator::meyer::mixed_area, shapes, Scheme, Topology};

/// (max, median) relative error of H against 1/r on icospheres of levels 2..=6, for one scheme.
/// (At level 1 every one-ring is symmetric enough for H to be exact to rounding.)
fn icosphere_h_errors(scheme: Scheme, r: f64) -> Vec<(f64, f64)> {
    (2..=6)
        .map(|level| {
            let mesh = shapes::icosphere(r, level);
            let t = Topology::new(&mesh).unwrap();
            let op = assemble(&mesh, &t, scheme).unwrap();
            let h = curvature::mean_curvature(&mesh, &t, &op).unwrap();
            assert!(op.status().iter().all(|s| s.is_valid()));
            let errors: Vec<f64> = h.iter().map(|&x| (x * r - 1.0).abs()).collect();
            let max = errors.iter().fold(0.0f64, |m, &e| m.max(e));
            (max, common::median(&errors))
        })
        .collect()
}

#[test]
fn icosphere_mean_curvature_converges_to_one_over_r() {
    for r in [0.5, 2.0] {
        for scheme in [Scheme::Meyer, Scheme::Desbrun] {
            let errors = icosphere_h_errors(scheme, r);
            let shown: Vec<String> = errors
                .iter()
                .map(|(m, d)| format!("{m:.3e}/{d:.3e}"))
                .collect();
            println!(
                "{scheme} r={r}: |H·r − 1| max/median by level 2..6: {}",
                shown.join(", ")
            );
            let medians: Vec<f64> = errors.iter().map(|e| e.1).collect();
            for w in medians.windows(2) {
                assert!(
                    w[1] < w[0],
                    "{scheme}: median error did not fall: {errors:?}"
                );
            }
            // Inside each icosahedron face the subdivision is a three-directional grid mapped
            // smoothly onto the sphere (Theorem 2.1), so the typical error is O(h²): 1e-3 at
            // level 6 (h ≈ 0.02 r) is generous.
            assert!(medians[4] < 1e-3, "{scheme}: {errors:?}");
        }
        // Meyer converges everywhere, also on the icosahedron's edges and its valence-5 vertices.
        let meyer = icosphere_h_errors(Scheme::Meyer, r);
        for w in meyer.windows(2) {
            assert!(w[1].0 < w[0].0, "meyer: max error did not fall: {meyer:?}");
        }
        assert!(meyer[4].0 < 1e-5);
    }
    // Desbrun's max does not fall: it sits at the twelve valence-5 vertices, where the barycentric
    // third of five faces is not the Voronoi area (≈ 15% off at every level).
    let mesh = shapes::icosphere(1.0, 5);
    let t = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &t, Scheme::Desbrun).unwrap();
    let h = curvature::mean_curvature(&mesh, &t, &op).unwrap();
    let worst = (0..h.len())
        .max_by(|&a, &b| (h[a] - 1.0).abs().total_cmp(&(h[b] - 1.0).abs()))
        .unwrap();
    assert_eq!(t.valence(worst), 5);
    assert!((h[worst] - 1.0).abs() > 0.1);
}

/// How the torus's quads are cut into triangles.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Cut {
    /// Alternating diagonals (a checkerboard of cuts): valences 4 and 8.
    Alternating,
    /// Every quad along the same diagonal: a three-directional grid, valence 6 everywhere
    /// (Theorem 2.1's condition).
    ThreeDirectional,
    /// `shapes::jittered_torus` with jitter 0.3 and random diagonals.
    Jittered,
}

/// The torus (R, r) = (1, 0.4) with `nu × nv` cells cut as `cut` (the cut is built here, so the test
/// does not depend on how `shapes::torus` cuts), with each vertex's tube angle.
fn torus(nu: usize, nv: usize, cut: Cut) -> (beltrami::TriMesh, Vec<f64>) {
    let (big, small) = (1.0, 0.4);
    match cut {
        Cut::Jittered => (
            shapes::jittered_torus(big, small, nu, nv, 0.3, 3),
            shapes::torus_parameters(nu, nv, 0.3, Some(3))
                .iter()
                .map(|p| p.1)
                .collect(),
        ),
        Cut::ThreeDirectional | Cut::Alternating => {
            let base = shapes::torus(big, small, nu, nv);
            let idx = |i: usize, j: usize| ((i % nu) * nv + j % nv) as u32;
            let mut faces = Vec::with_capacity(2 * nu * nv);
            for i in 0..nu {
                for j in 0..nv {
                    let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
                    if cut == Cut::Alternating && (i + j) % 2 == 1 {
                        faces.extend_from_slice(&[[a, b, d], [b, c, d]]);
                    } else {
                        faces.extend_from_slice(&[[a, b, c], [a, c, d]]);
                    }
                }
            }
            let mesh = beltrami::TriMesh::new(base.positions().to_vec(), faces).unwrap();
            let v = shapes::torus_parameters(nu, nv, 0.0, None)
                .iter()
                .map(|p| p.1)
                .collect();
            (mesh, v)
        }
    }
}

/// (max, median) error of H on a torus against the closed form, relative to max |H|.
fn torus_h_errors(scheme: Scheme, nu: usize, nv: usize, cut: Cut) -> (f64, f64) {
    let (big, small) = (1.0, 0.4);
    let (mesh, tube) = torus(nu, nv, cut);
    let t = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &t, scheme).unwrap();
    let h = curvature::mean_curvature(&mesh, &t, &op).unwrap();
    // Relative to the largest |H| on the torus (H vanishes on two circles).
    let hmax = shapes::torus_mean_curvature(big, small, 0.0);
    let errors: Vec<f64> = h
        .iter()
        .zip(&tube)
        .map(|(&x, &v)| (x - shapes::torus_mean_curvature(big, small, v)).abs() / hmax)
        .collect();
    let max = errors.iter().fold(0.0f64, |m, &e| m.max(e));
    (max, common::median(&errors))
}

#[test]
fn torus_mean_curvature_matches_the_closed_form() {
    let sizes = [(48, 24), (96, 48), (192, 96)];
    let mut finest = std::collections::HashMap::new();
    for scheme in [Scheme::Meyer, Scheme::Desbrun] {
        for cut in [Cut::ThreeDirectional, Cut::Alternating] {
            let mut previous = f64::INFINITY;
            for (nu, nv) in sizes {
                let (max, median) = torus_h_errors(scheme, nu, nv, cut);
                println!(
                    "{scheme} torus {cut:?} {nu}x{nv}: H error max {max:.3e}, median {median:.3e}"
                );
                if !(scheme == Scheme::Desbrun && cut == Cut::Alternating) {
                    assert!(max < previous, "{scheme} {cut:?}: error did not fall");
                }
                previous = max;
            }
            finest.insert((scheme.name(), format!("{cut:?}")), previous);
        }
    }
    // Three-directional grids meet Theorem 2.1: both converge, second order (1% at 192×96).
    assert!(finest[&("meyer", "ThreeDirectional".to_string())] < 1e-2);
    assert!(finest[&("desbrun", "ThreeDirectional".to_string())] < 1e-2);
    // Alternating diagonals give valences 4 and 8. Meyer's mixed area is still the Voronoi area of
    // the underlying square grid, so it converges; Desbrun's barycentric area 𝒜/3 is 4/3 and 2/3 of
    // it, so Δ³ is off by factors 3/4 and 3/2 however fine the mesh: error → ½ max |H|.
    assert!(finest[&("meyer", "Alternating".to_string())] < 1e-2);
    let d = finest[&("desbrun", "Alternating".to_string())];
    assert!((d - 0.5).abs() < 0.05, "desbrun alternating: {d:e}");
    // Irregular: the classic schemes do not converge (the paper's Tables 5.1–5.3). Reported, with
    // only a sanity bound on the median.
    for scheme in [Scheme::Meyer, Scheme::Desbrun] {
        let (max, median) = torus_h_errors(scheme, 96, 48, Cut::Jittered);
        println!("{scheme} torus Jittered 96x48: H error max {max:.3e}, median {median:.3e}");
        assert!(median.is_finite() && median < 0.5, "{scheme}: {median:e}");
    }
}

#[test]
fn gaussian_curvature_by_angle_defect_matches_sphere_and_torus() {
    let r = 2.0;
    let mut previous = f64::INFINITY;
    for level in 1..=5 {
        let mesh = shapes::icosphere(r, level);
        let t = Topology::new(&mesh).unwrap();
        let (k, valid) = curvature::gaussian_curvature(&mesh, &t).unwrap();
        assert!(valid.iter().all(|&v| v));
        let err = k
            .iter()
            .fold(0.0f64, |m, &x| m.max((x * r * r - 1.0).abs()));
        println!("icosphere level {level}: max |K·r² − 1| = {err:.3e}");
        assert!(err < previous);
        previous = err;
    }
    assert!(previous < 1e-2);

    let (big, small) = (1.0, 0.4);
    let kmax = shapes::torus_gaussian_curvature(big, small, 0.0).abs();
    let mut previous = f64::INFINITY;
    for (nu, nv) in [(48, 24), (96, 48), (192, 96)] {
        let mesh = shapes::torus(big, small, nu, nv);
        let uv = shapes::torus_parameters(nu, nv, 0.0, None);
        let t = Topology::new(&mesh).unwrap();
        let (k, _) = curvature::gaussian_curvature(&mesh, &t).unwrap();
        let errors: Vec<f64> = k
            .iter()
            .zip(&uv)
            .map(|(&x, &(_, v))| (x - shapes::torus_gaussian_curvature(big, small, v)).abs() / kmax)
            .collect();
        let max = errors.iter().fold(0.0f64, |m, &e| m.max(e));
        println!(
            "torus {nu}x{nv}: K error max {max:.3e}, median {:.3e} (relative to max |K|)",
            common::median(&errors)
        );
        assert!(max < previous);
        previous = max;
    }
    assert!(previous < 2e-2);
}

#[test]
fn gauss_bonnet_sum_of_angle_defects_is_two_pi_chi() {
    let tau = 2.0 * std::f64::consts::PI;
    let meshes = [
        ("tetrahedron", shapes::tetrahedron(), 2.0),
        ("icosphere", shapes::icosphere(1.7, 3), 2.0),
        ("uv sphere", shapes::uv_sphere(1.0, 16, 10), 2.0),
        (
            "ellipsoid",
            shapes::scaled(&shapes::icosphere(1.0, 3), [1.0, 2.0, 0.5]),
            2.0,
        ),
        ("torus", shapes::torus(1.0, 0.4, 24, 12), 0.0),
        (
            "jittered torus",
            shapes::jittered_torus(1.0, 0.4, 40, 20, 0.3, 5),
            0.0,
        ),
        ("sliver", common::near_degenerate(1e-10), 2.0),
    ];
    for (name, mesh, chi) in meshes {
        // χ from the counts, as an independent check of the expected value.
        let t = Topology::new(&mesh).unwrap();
        let edges: usize = (0..mesh.vertex_count())
            .map(|i| t.valence(i))
            .sum::<usize>()
            / 2;
        let euler = mesh.vertex_count() as f64 - edges as f64 + mesh.face_count() as f64;
        assert_eq!(euler, chi, "{name}");
        let (k, valid) = curvature::gaussian_curvature(&mesh, &t).unwrap();
        let total: f64 = (0..mesh.vertex_count())
            .map(|i| {
                assert!(valid[i], "{name} v{i}");
                k[i] * mixed_area(mesh.positions(), i, t.one_ring(i))
            })
            .sum();
        assert!(
            (total - tau * chi).abs() < 1e-9,
            "{name}: Σ K·A = {total}, 2πχ = {}",
            tau * chi
        );
    }
}

/// Mean curvature is `1/length`: on the same mesh scaled by `s`, every row either gives `H/s` (to
/// 1e-12 relative) or is [`beltrami::VertexStatus::Degenerate`] because the scheme's weights (1/area)
/// or the powers of edge lengths behind them leave the doubles; no face of the scaled mesh is ever
/// called degenerate ("zero area"), and between 1e-50 and 1e50 every row is valid.
#[test]
fn mean_curvature_scales_inversely_with_the_mesh_up_to_huge_coordinates() {
    let base = shapes::jittered_torus(1.0, 0.4, 24, 16, 0.2, 7);
    let t = Topology::new(&base).unwrap();
    for scheme in [Scheme::Meyer, Scheme::Fitting] {
        let op = assemble(&base, &t, scheme).unwrap();
        let h = curvature::mean_curvature(&base, &t, &op).unwrap();
        assert!(op.status().iter().all(|s| s.is_valid()));
        for s in [
            1e-300, 1e-200, 1e-100, 1e-50, 1e50, 1e100, 1e160, 1e200, 1e300,
        ] {
            let positions: Vec<[f64; 3]> =
                base.positions().iter().map(|p| p.map(|x| x * s)).collect();
            let scaled = beltrami::TriMesh::new(positions, base.faces().to_vec()).unwrap();
            scaled
                .check_geometry()
                .unwrap_or_else(|e| panic!("scale {s:e}: {e}"));
            // The area itself is s² times the base one: 0 or ∞ only where that leaves the doubles.
            let area = curvature::surface_area(&scaled);
            assert!(area > 0.0 || s < 1e-154, "scale {s:e}: area {area}");
            let op = assemble(&scaled, &t, scheme).unwrap();
            let hs = curvature::mean_curvature(&scaled, &t, &op).unwrap();
            let mut valid = 0;
            for (i, (&h0, &h1)) in h.iter().zip(&hs).enumerate() {
                let status = op.status()[i];
                if status.is_valid() {
                    valid += 1;
                    let relative = (h1 * s - h0).abs() / h0.abs();
                    assert!(
                        relative < 1e-12,
                        "{scheme} scale {s:e} vertex {i}: H·s {} vs H {h0} ({relative:.2e})",
                        h1 * s
                    );
                } else {
                    assert_eq!(
                        status,
                        beltrami::VertexStatus::Degenerate,
                        "{scheme} scale {s:e} vertex {i}"
                    );
                    assert_eq!(
                        h1, 0.0,
                        "{scheme} scale {s:e} vertex {i}: an invalid row gives 0"
                    );
                }
            }
            println!(
                "{scheme} scale {s:e}: {valid} of {} rows valid ({:?})",
                h.len(),
                op.status().iter().find(|s| !s.is_valid())
            );
            if (1e-50..=1e50).contains(&s) {
                assert_eq!(
                    valid,
                    h.len(),
                    "{scheme} scale {s:e}: weights are representable"
                );
            }
        }
    }
}
