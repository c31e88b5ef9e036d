//! The jet (`operator::jet`, `Scheme::Jet`): principal curvatures and directions against closed forms
//! on the sphere, cylinder, ellipsoid and torus, its order of convergence on an irregular torus, its
//! Laplace–Beltrami rows, and finite outputs with statuses on bad fans.

use beltrami::operator::jet::{self, JetOptions};
use beltrami::{assemble, curvature, shapes, Scheme, Topology, TriMesh, VertexStatus};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn max(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, f64::max)
}
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
/// Angle in degrees between two lines.
fn line_angle(a: [f64; 3], b: [f64; 3]) -> f64 {
    (dot(a, b).abs() / (norm(a) * norm(b)))
        .min(1.0)
        .acos()
        .to_degrees()
}

fn field(mesh: &TriMesh) -> jet::PrincipalCurvatureField {
    let topology = Topology::new(mesh).unwrap();
    jet::principal_curvatures(mesh, &topology).unwrap()
}

#[test]
fn sphere_has_equal_curvatures_one_over_r_and_the_radial_normal() {
    let r = 2.0;
    let mesh = shapes::icosphere(r, 4);
    let pc = field(&mesh);
    for (i, p) in mesh.positions().iter().enumerate() {
        assert_eq!(pc.status[i], VertexStatus::Valid, "vertex {i}");
        assert!((pc.k1[i] * r - 1.0).abs() < 1e-3, "k1 {i}: {}", pc.k1[i]);
        assert!((pc.k2[i] * r - 1.0).abs() < 1e-3, "k2 {i}: {}", pc.k2[i]);
        assert!(pc.k1[i] >= pc.k2[i]);
        assert!((pc.mean[i] - 0.5 * (pc.k1[i] + pc.k2[i])).abs() < 1e-15);
        assert!((pc.gaussian[i] - pc.k1[i] * pc.k2[i]).abs() < 1e-15);
        assert!(
            dot(pc.normal[i], scale(*p, 1.0 / r)) > 1.0 - 1e-6,
            "normal {i}"
        );
    }
}

/// An open cylinder of radius `r` around the z axis, jittered in its parameters, with random
/// diagonals.
fn cylinder(r: f64, nu: usize, nz: usize, seed: u64) -> (TriMesh, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tau = std::f64::consts::TAU;
    let mut pos = Vec::new();
    let mut angle = Vec::new();
    for j in 0..=nz {
        for i in 0..nu {
            let (du, dz) = if j > 0 && j < nz {
                (rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3))
            } else {
                (0.0, 0.0)
            };
            let a = tau * (i as f64 + du) / nu as f64;
            pos.push([
                r * a.cos(),
                r * a.sin(),
                (j as f64 + dz) * tau * r / nu as f64,
            ]);
            angle.push(a);
        }
    }
    let idx = |i: usize, j: usize| (j * nu + i % nu) as u32;
    let mut faces = Vec::new();
    for j in 0..nz {
        for i in 0..nu {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            if rng.gen_bool(0.5) {
                faces.extend([[a, b, c], [a, c, d]]);
            } else {
                faces.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    (TriMesh::new(pos, faces).unwrap(), angle)
}

#[test]
fn cylinder_has_curvatures_one_over_r_and_zero_along_the_circle_and_the_axis() {
    let r = 0.5;
    let (mesh, angle) = cylinder(r, 64, 40, 3);
    let topology = Topology::new(&mesh).unwrap();
    let pc = jet::principal_curvatures(&mesh, &topology).unwrap();
    let nu = 64;
    let mut checked = 0;
    for i in 0..mesh.vertex_count() {
        let row = i / nu;
        if topology.is_boundary(i) {
            assert_eq!(pc.status[i], VertexStatus::Boundary);
            assert_eq!((pc.k1[i], pc.k2[i]), (0.0, 0.0));
            continue;
        }
        // Two rings from the boundary the fit is one-sided but still a fit of the cylinder.
        assert!(pc.status[i].is_valid(), "vertex {i}: {:?}", pc.status[i]);
        if !(3..=37).contains(&row) {
            continue;
        }
        let a = angle[i];
        assert!((pc.k1[i] * r - 1.0).abs() < 3e-3, "k1 {i}: {}", pc.k1[i]);
        assert!((pc.k2[i] * r).abs() < 3e-3, "k2 {i}: {}", pc.k2[i]);
        assert!(
            line_angle(pc.d1[i], [-a.sin(), a.cos(), 0.0]) < 1.0,
            "d1 {i}"
        );
        assert!(line_angle(pc.d2[i], [0.0, 0.0, 1.0]) < 1.0, "d2 {i}");
        assert!(dot(pc.normal[i], [a.cos(), a.sin(), 0.0]) > 1.0 - 1e-5);
        checked += 1;
    }
    assert!(checked > 1500, "{checked}");
}

/// Exact κ₁ ≥ κ₂ and the direction of κ₁ on Σ x_k²/a_k² = 1, from the implicit function.
fn ellipsoid_exact(a: [f64; 3], p: [f64; 3]) -> (f64, f64, [f64; 3]) {
    let g = [
        2.0 * p[0] / (a[0] * a[0]),
        2.0 * p[1] / (a[1] * a[1]),
        2.0 * p[2] / (a[2] * a[2]),
    ];
    let gl = norm(g);
    let n = scale(g, 1.0 / gl);
    let seed = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t = {
        let d = dot(seed, n);
        let t = [seed[0] - d * n[0], seed[1] - d * n[1], seed[2] - d * n[2]];
        scale(t, 1.0 / norm(t))
    };
    let t2 = [
        n[1] * t[2] - n[2] * t[1],
        n[2] * t[0] - n[0] * t[2],
        n[0] * t[1] - n[1] * t[0],
    ];
    let hess = |u: [f64; 3], v: [f64; 3]| {
        (0..3)
            .map(|k| 2.0 * u[k] * v[k] / (a[k] * a[k]))
            .sum::<f64>()
            / gl
    };
    let (s11, s12, s22) = (hess(t, t), hess(t, t2), hess(t2, t2));
    let half = 0.5 * (s11 + s22);
    let disc = (0.25 * (s11 - s22).powi(2) + s12 * s12).sqrt();
    let k1 = half + disc;
    let v = [s12, k1 - s11];
    let d = [
        v[0] * t[0] + v[1] * t2[0],
        v[0] * t[1] + v[1] * t2[1],
        v[0] * t[2] + v[1] * t2[2],
    ];
    (k1, half - disc, d)
}

#[test]
fn ellipsoid_matches_the_closed_form_curvatures_and_directions() {
    let axes = [1.0, 0.75, 0.5];
    let mesh = shapes::scaled(&shapes::icosphere(1.0, 5), axes);
    let pc = field(&mesh);
    let kmax = 1.0 / (0.5 * 0.5) * 1.0; // the largest curvature, a/c² at the ends of the long axis
    let mut e1 = Vec::new();
    let mut e2 = Vec::new();
    let mut angles = Vec::new();
    for (i, &p) in mesh.positions().iter().enumerate() {
        assert_eq!(pc.status[i], VertexStatus::Valid);
        let (k1, k2, d1) = ellipsoid_exact(axes, p);
        e1.push((pc.k1[i] - k1).abs() / kmax);
        e2.push((pc.k2[i] - k2).abs() / kmax);
        if k1 - k2 > 0.2 * kmax {
            angles.push(line_angle(pc.d1[i], d1));
        }
    }
    assert!(max(e1.iter().copied()) < 2e-3, "k1 {}", max(e1));
    assert!(max(e2.iter().copied()) < 2e-3, "k2 {}", max(e2));
    assert!(max(angles.iter().copied()) < 1.0, "angle {}", max(angles));
}

/// Errors of κ₁, κ₂ (relative to max |κ|) and of the directions on a jittered torus.
fn torus_errors(nu: usize, nv: usize, options: &JetOptions) -> (f64, f64, f64, f64) {
    let (big_r, r) = (1.0, 0.4);
    let mesh = shapes::jittered_torus(big_r, r, nu, nv, 0.3, 5);
    let uv = shapes::torus_parameters(nu, nv, 0.3, Some(5));
    let topology = Topology::new(&mesh).unwrap();
    let pc = jet::principal_curvatures_with(&mesh, &topology, options).unwrap();
    let kmax = 1.0 / r;
    let (mut e1, mut e2, mut a1) = (Vec::new(), Vec::new(), Vec::new());
    for (i, &(u, v)) in uv.iter().enumerate() {
        assert!(pc.status[i].is_valid());
        let k2 = v.cos() / (big_r + r * v.cos());
        e1.push((pc.k1[i] - 1.0 / r).abs() / kmax);
        e2.push((pc.k2[i] - k2).abs() / kmax);
        a1.push(line_angle(
            pc.d1[i],
            [-v.sin() * u.cos(), -v.sin() * u.sin(), v.cos()],
        ));
    }
    let worst = max(e1.iter().chain(&e2).copied());
    (median(e1), median(e2), worst, max(a1))
}

#[test]
fn torus_matches_the_closed_form_curvatures_and_directions() {
    let (k1, k2, worst, angle) = torus_errors(128, 64, &JetOptions::default());
    assert!(k1 < 1e-3 && k2 < 1e-3, "medians {k1} {k2}");
    assert!(worst < 1e-2, "max {worst}");
    assert!(angle < 3.0, "direction {angle}°");
}

#[test]
fn errors_fall_at_third_order_on_an_irregular_torus() {
    let sizes = [(32, 16), (64, 32), (128, 64)];
    let errs: Vec<(f64, f64, f64, f64)> = sizes
        .iter()
        .map(|&(nu, nv)| torus_errors(nu, nv, &JetOptions::default()))
        .collect();
    for w in errs.windows(2) {
        // h halves: order = log2 of the ratio.
        let o1 = (w[0].0 / w[1].0).log2();
        let o2 = (w[0].1 / w[1].1).log2();
        assert!(o1 > 2.5 && o2 > 2.5, "orders {o1} {o2} from {errs:?}");
    }
    // The quadric (degree 2) converges at first order only, which is why the default is quartic.
    let quadric = JetOptions {
        degree: 2,
        ..JetOptions::default()
    };
    let q: Vec<f64> = sizes
        .iter()
        .map(|&(nu, nv)| torus_errors(nu, nv, &quadric).1)
        .collect();
    assert!(
        q[2] > 2.0 * errs[2].1,
        "quadric {q:?} against quartic {errs:?}"
    );
}

#[test]
fn operator_rows_reproduce_the_jets_mean_curvature_and_sum_to_zero() {
    let mesh = shapes::jittered_torus(1.0, 0.4, 96, 48, 0.3, 11);
    let topology = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &topology, Scheme::Jet).unwrap();
    let pc = jet::principal_curvatures(&mesh, &topology).unwrap();
    let dx = op.apply_vec3(mesh.positions()).unwrap();
    let ones = op.apply(&vec![1.0; mesh.vertex_count()]).unwrap();
    for i in 0..mesh.vertex_count() {
        assert_eq!(op.status()[i], pc.status[i]);
        assert!(ones[i].abs() < 1e-9, "row sum {i}: {}", ones[i]);
        // Δx = −2H n on the fitted surface: the same H and normal as the principal curvatures.
        let expect = scale(pc.normal[i], -2.0 * pc.mean[i]);
        let diff = norm([
            dx[i][0] - expect[0],
            dx[i][1] - expect[1],
            dx[i][2] - expect[2],
        ]);
        assert!(diff < 1e-8 * (1.0 + norm(expect)), "vertex {i}: {diff}");
    }
    let h = curvature::mean_curvature(&mesh, &topology, &op).unwrap();
    for i in 0..mesh.vertex_count() {
        assert!((h[i] - pc.mean[i]).abs() < 1e-8);
    }
}

#[test]
fn operator_is_exact_for_cubics_on_a_jittered_plane() {
    let mesh = shapes::jittered_grid(20, 20, 0.3, 4);
    let topology = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &topology, Scheme::Jet).unwrap();
    let f: Vec<f64> = mesh
        .positions()
        .iter()
        .map(|p| p[0] * p[0] * p[1] - 2.0 * p[1] * p[1] + p[0] - 3.0)
        .collect();
    let lf = op.apply(&f).unwrap();
    let mut interior = 0;
    for (i, p) in mesh.positions().iter().enumerate() {
        if !op.status()[i].is_valid() {
            assert_eq!(op.status()[i], VertexStatus::Boundary);
            assert_eq!(lf[i], 0.0);
            continue;
        }
        let exact = 2.0 * p[1] - 4.0;
        assert!(
            (lf[i] - exact).abs() < 1e-8,
            "vertex {i}: {} vs {exact}",
            lf[i]
        );
        interior += 1;
    }
    assert_eq!(interior, 19 * 19);
}

#[test]
fn bad_fans_give_finite_outputs_and_statuses() {
    // Tetrahedron: four points cannot determine a quadric (six coefficients).
    let pc = field(&shapes::tetrahedron());
    assert!(
        pc.status.iter().all(|&s| s == VertexStatus::Degenerate),
        "{:?}",
        pc.status
    );
    // Octahedron: each vertex's opposite one projects onto it, so no height function fits.
    let pc = field(&shapes::bipyramid(4));
    assert!(
        pc.status.iter().all(|&s| s == VertexStatus::Degenerate),
        "{:?}",
        pc.status
    );
    // A degenerate face: its three vertices are degenerate, every other vertex fits.
    let mut pos = shapes::icosphere(1.0, 3).positions().to_vec();
    let faces = shapes::icosphere(1.0, 3).faces().to_vec();
    let [a, b, c] = faces[0];
    pos[c as usize] = scale(
        [
            pos[a as usize][0] + pos[b as usize][0],
            pos[a as usize][1] + pos[b as usize][1],
            pos[a as usize][2] + pos[b as usize][2],
        ],
        0.5,
    );
    let mesh = TriMesh::new(pos, faces).unwrap();
    let topology = Topology::new(&mesh).unwrap();
    let pc = jet::principal_curvatures(&mesh, &topology).unwrap();
    let op = assemble(&mesh, &topology, Scheme::Jet).unwrap();
    for v in [a, b, c] {
        assert_eq!(pc.status[v as usize], VertexStatus::Degenerate);
        assert_eq!(op.status()[v as usize], VertexStatus::Degenerate);
    }
    assert!(pc.status.iter().filter(|s| s.is_valid()).count() >= mesh.vertex_count() - 3);
    // A spike: a vertex pulled far out stays finite (its fit is bad, not broken).
    let mut pos = shapes::icosphere(1.0, 3).positions().to_vec();
    pos[10] = scale(pos[10], 50.0);
    let mesh = TriMesh::new(pos, shapes::icosphere(1.0, 3).faces().to_vec()).unwrap();
    for m in [
        mesh,
        shapes::fan(3, 0.5),
        shapes::fan(12, 0.2),
        shapes::cone(3, 4, 1.0),
        shapes::bipyramid(12),
    ] {
        let topology = Topology::new(&m).unwrap();
        let pc = jet::principal_curvatures(&m, &topology).unwrap();
        let op = assemble(&m, &topology, Scheme::Jet).unwrap();
        for i in 0..m.vertex_count() {
            let values = [pc.k1[i], pc.k2[i], pc.mean[i], pc.gaussian[i]];
            assert!(values.iter().all(|v| v.is_finite()), "vertex {i}");
            assert!(pc.k1[i] >= pc.k2[i]);
            if !pc.status[i].is_valid() {
                assert_eq!(values, [0.0; 4]);
            }
            assert_eq!(op.status()[i], pc.status[i]);
        }
        assert!(op
            .apply_vec3(m.positions())
            .unwrap()
            .iter()
            .flatten()
            .all(|v| v.is_finite()));
    }
}

#[test]
fn mismatched_topology_is_an_error() {
    let a = shapes::icosphere(1.0, 1);
    let b = shapes::icosphere(1.0, 2);
    let t = Topology::new(&a).unwrap();
    assert!(jet::principal_curvatures(&b, &t).is_err());
    assert!(jet::jet(&b, &t).is_err());
}

/// The noise choice (`JetOptions::noise_adaptive`, off by default): on a unit icosphere whose
/// vertices moved along the normal by 0.1% of the radius, the median |H − 1| falls at least
/// threefold with it (the quartic alone amplifies the noise; measured 0.23 against 0.013), and the
/// default is the quartic alone.
#[test]
fn the_noise_choice_takes_the_wide_fit_on_a_noisy_sphere() {
    let clean = shapes::icosphere(1.0, 4);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let noisy: Vec<[f64; 3]> = clean
        .positions()
        .iter()
        .map(|&p| scale(p, 1.0 + 1e-3 * rng.gen_range(-1.0..1.0)))
        .collect();
    let mesh = TriMesh::new(noisy, clean.faces().to_vec()).unwrap();
    let topology = Topology::new(&mesh).unwrap();
    let error = |options: &JetOptions| {
        let f = jet::principal_curvatures_with(&mesh, &topology, options).unwrap();
        median(f.mean.iter().map(|h| (h - 1.0).abs()).collect())
    };
    let quartic = error(&JetOptions::default());
    let chosen = error(&JetOptions {
        noise_adaptive: true,
        ..JetOptions::default()
    });
    println!("median |H − 1|: quartic {quartic:.3e}, with the choice {chosen:.3e}");
    assert!(!JetOptions::default().noise_adaptive);
    assert!(
        3.0 * chosen < quartic,
        "with the choice {chosen:.3e}, quartic {quartic:.3e}"
    );
}
