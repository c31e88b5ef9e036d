//! Xu's operators ∇ᴬ, ∇ᴸ, Δᴬ, Δᴸ, Δᴰ, Δᶠ (one- and two-ring) and `auto`: exactness on planar meshes,
//! convergence on spheres, the paper's Table 5.2 constants, irregular meshes, fallbacks and flags.

use beltrami::operator::{fitting, gradient};
use beltrami::{assemble, curvature, shapes, Operator, Scheme, Topology, TriMesh, VertexStatus};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const LAPLACIANS: [Scheme; 6] = [
    Scheme::AveragedGradient,
    Scheme::LoopGradient,
    Scheme::Direct,
    Scheme::Fitting,
    Scheme::Fitting2Ring,
    Scheme::Auto,
];

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// An orthonormal frame (u, v, n) of a generic plane, and the map of plane coordinates into it.
struct Plane {
    u: [f64; 3],
    v: [f64; 3],
    n: [f64; 3],
    origin: [f64; 3],
}

impl Plane {
    fn generic() -> Self {
        let (a, b) = (0.7f64, 0.4f64);
        let u = [a.cos(), a.sin() * b.cos(), a.sin() * b.sin()];
        let w = [0.2, -0.5, 0.9];
        let t = sub(w, [u[0] * dot(w, u), u[1] * dot(w, u), u[2] * dot(w, u)]);
        let v = [t[0] / norm(t), t[1] / norm(t), t[2] / norm(t)];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        Plane {
            u,
            v,
            n,
            origin: [3.0, -2.0, 5.0],
        }
    }
    fn map(&self, m: &TriMesh) -> TriMesh {
        let pos = m
            .positions()
            .iter()
            .map(|p| {
                let mut q = self.origin;
                for c in 0..3 {
                    q[c] += p[0] * self.u[c] + p[1] * self.v[c];
                }
                q
            })
            .collect();
        TriMesh::new(pos, m.faces().to_vec()).unwrap()
    }
    fn coords(&self, p: [f64; 3]) -> (f64, f64) {
        let d = sub(p, self.origin);
        (dot(d, self.u), dot(d, self.v))
    }
}

/// A planar fan of `valence` neighbours with jittered radii and angles (centre 0, interior).
fn jittered_fan(valence: usize, seed: u64) -> TriMesh {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let step = std::f64::consts::TAU / valence as f64;
    let mut pos = vec![[0.0, 0.0, 0.0]];
    for k in 0..valence {
        let a = step * (k as f64 + rng.gen_range(-0.3..0.3));
        let r = rng.gen_range(0.6..1.4);
        pos.push([r * a.cos(), r * a.sin(), 0.0]);
    }
    let faces = (0..valence)
        .map(|k| [0, 1 + k as u32, 1 + ((k + 1) % valence) as u32])
        .collect();
    TriMesh::new(pos, faces).unwrap()
}

/// A square grid of `(2r+1)²` vertices with spacing `h` around `q`, lifted by `f`. `four`: every
/// square split by both diagonals through an added centre vertex (the paper's Fig. 5.1(b)); else
/// along one diagonal (three-directional, Fig. 5.1(a)). Returns the mesh and the centre vertex.
fn patch(
    q: (f64, f64),
    h: f64,
    r: i32,
    four: bool,
    f: &dyn Fn(f64, f64) -> f64,
) -> (TriMesh, usize) {
    let side = 2 * r + 1;
    let idx = |i: i32, j: i32| ((j + r) * side + (i + r)) as u32;
    let mut pos = vec![];
    for j in -r..=r {
        for i in -r..=r {
            let (x, y) = (q.0 + h * i as f64, q.1 + h * j as f64);
            pos.push([x, y, f(x, y)]);
        }
    }
    let mut faces = vec![];
    for j in -r..r {
        for i in -r..r {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            if four {
                let (x, y) = (q.0 + h * (i as f64 + 0.5), q.1 + h * (j as f64 + 0.5));
                pos.push([x, y, f(x, y)]);
                let m = (pos.len() - 1) as u32;
                faces.extend_from_slice(&[[a, b, m], [b, c, m], [c, d, m], [d, a, m]]);
            } else {
                faces.extend_from_slice(&[[a, b, c], [a, c, d]]);
            }
        }
    }
    (TriMesh::new(pos, faces).unwrap(), idx(0, 0) as usize)
}

fn ops(mesh: &TriMesh, t: &Topology) -> Vec<Operator> {
    LAPLACIANS
        .iter()
        .map(|&s| assemble(mesh, t, s).unwrap())
        .collect()
}

#[test]
fn gradients_are_exact_for_linear_functions_on_planes() {
    let plane = Plane::generic();
    for seed in 0..3 {
        let mesh = plane.map(&shapes::jittered_grid(8, 8, 0.3, seed));
        let t = Topology::new(&mesh).unwrap();
        let a = [1.5, -2.0, 0.7];
        let f: Vec<f64> = mesh.positions().iter().map(|&p| dot(a, p) + 4.0).collect();
        // The exact surface gradient: a's tangential part.
        let an = dot(a, plane.n);
        let exact = [
            a[0] - an * plane.n[0],
            a[1] - an * plane.n[1],
            a[2] - an * plane.n[2],
        ];
        let grads = [
            gradient::averaged_gradient(&mesh, &t).unwrap(),
            gradient::loop_gradient(&mesh, &t).unwrap(),
        ];
        for (g, boundary_valid) in grads.iter().zip([true, false]) {
            let v = g.apply(&f).unwrap();
            let mut checked = 0;
            for i in 0..mesh.vertex_count() {
                assert_eq!(
                    g.is_valid(i),
                    boundary_valid || !t.is_boundary(i),
                    "vertex {i}"
                );
                if g.is_valid(i) {
                    let e = norm(sub([v[3 * i], v[3 * i + 1], v[3 * i + 2]], exact));
                    assert!(e <= 1e-12 * norm(exact), "vertex {i}: error {e}");
                    checked += 1;
                }
            }
            assert!(checked >= 49);
        }
    }
}

#[test]
fn gradients_are_tangent_and_first_order_on_spheres() {
    let a = [1.0, 2.0, -1.0];
    let mut previous = [f64::INFINITY; 2];
    for level in 2..=4 {
        let mesh = shapes::icosphere(1.0, level);
        let t = Topology::new(&mesh).unwrap();
        let f: Vec<f64> = mesh.positions().iter().map(|&p| dot(a, p)).collect();
        let grads = [
            gradient::averaged_gradient(&mesh, &t).unwrap(),
            gradient::loop_gradient(&mesh, &t).unwrap(),
        ];
        for (k, g) in grads.iter().enumerate() {
            let v = g.apply(&f).unwrap();
            let (mut normal, mut error) = (0.0f64, 0.0f64);
            for (i, &n) in mesh.positions().iter().enumerate() {
                let gi = [v[3 * i], v[3 * i + 1], v[3 * i + 2]];
                let an = dot(a, n);
                let exact = [a[0] - an * n[0], a[1] - an * n[1], a[2] - an * n[2]];
                normal = normal.max(dot(gi, n).abs() / norm(a));
                error = error.max(norm(sub(gi, exact)) / norm(a));
            }
            // Measured: normal part 1.4e-2 / 6.2e-3 (∇ᴬ), 1.1e-2 / 5.7e-3 (∇ᴸ) at levels 3 / 4.
            let h = 1.1 / 2f64.powi(level as i32); // icosphere edge length, about
            assert!(normal < 0.15 * h, "level {level}: normal part {normal}");
            assert!(error < 0.15 * h, "level {level}: error {error}");
            assert!(
                error < 0.7 * previous[k],
                "first order: {error} after {}",
                previous[k]
            );
            previous[k] = error;
        }
    }
}

#[test]
fn loop_tangents_are_the_cos_sin_masks() {
    // Regular unit hexagon: (2/6) Σ cos²(2πk/6) = 1, so the tangents are the unit axes.
    let mesh = shapes::fan(6, 0.0);
    let t = Topology::new(&mesh).unwrap();
    let (t1, t2) = gradient::loop_tangents(&mesh, &t, 0).unwrap();
    assert!(norm(sub(t1, [1.0, 0.0, 0.0])) < 1e-14, "{t1:?}");
    assert!(norm(sub(t2, [0.0, 1.0, 0.0])) < 1e-14, "{t2:?}");
    assert!(gradient::loop_tangents(&mesh, &t, 1).is_none()); // boundary
    assert!(gradient::loop_tangents(&mesh, &t, 99).is_none()); // out of range
}

#[test]
fn loop_gradient_ignores_the_centre_vertex() {
    // (4.6): ∇ᴸ depends neither on p_i nor on f(p_i).
    let base = jittered_fan(7, 3);
    let mut lifted = base.positions().to_vec();
    lifted[0] = [0.1, -0.05, 0.3];
    let moved = TriMesh::new(lifted, base.faces().to_vec()).unwrap();
    let rows = |m: &TriMesh| {
        let t = Topology::new(m).unwrap();
        let g = gradient::loop_gradient(m, &t).unwrap();
        (0..3)
            .map(|r| {
                let (c, v) = g.matrix().row(r);
                (c.to_vec(), v.to_vec())
            })
            .collect::<Vec<_>>()
    };
    let (a, b) = (rows(&base), rows(&moved));
    for r in 0..3 {
        assert!(!a[r].0.contains(&0), "row {r} has a centre entry");
        assert_eq!(a[r].0, b[r].0);
        for (x, y) in a[r].1.iter().zip(&b[r].1) {
            assert!((x - y).abs() < 1e-14);
        }
    }
}

#[test]
fn laplacians_annihilate_constants_and_linear_functions_on_planes() {
    let plane = Plane::generic();
    for seed in 0..3 {
        let mesh = plane.map(&shapes::jittered_grid(9, 9, 0.3, seed));
        let t = Topology::new(&mesh).unwrap();
        let f: Vec<f64> = mesh
            .positions()
            .iter()
            .map(|&p| dot([0.3, -1.1, 2.0], p) - 1.0)
            .collect();
        for op in ops(&mesh, &t) {
            let lf = op.apply(&f).unwrap();
            let l1 = op.apply(&vec![1.0; mesh.vertex_count()]).unwrap();
            let mut valid = 0;
            for i in 0..mesh.vertex_count() {
                if !op.is_valid(i) {
                    continue;
                }
                valid += 1;
                let scale: f64 = op.matrix().row(i).1.iter().map(|v| v.abs()).sum();
                assert!(
                    lf[i].abs() < 1e-12 * scale * 20.0,
                    "{}: {}",
                    op.scheme(),
                    lf[i]
                );
                assert!(
                    l1[i].abs() < 1e-13 * scale,
                    "{}: L·1 = {}",
                    op.scheme(),
                    l1[i]
                );
            }
            assert!(valid >= 25, "{}: only {valid} valid rows", op.scheme());
        }
    }
}

/// A scalar function of the plane's coordinates.
type PlaneFunction<'a> = &'a dyn Fn(f64, f64) -> f64;

#[test]
fn fitting_reproduces_quadratics_on_planar_patches() {
    let plane = Plane::generic();
    // (f, Δf) in the plane's coordinates.
    let cases: [(PlaneFunction, f64); 4] = [
        (&|u, v| u * u + v * v, 4.0),
        (&|u, _| u * u, 2.0),
        (&|u, v| u * v + 3.0 * u - v, 0.0),
        (&|u, v| 3.0 * u * u - 2.0 * u * v + v * v + u + 7.0, 8.0),
    ];
    let check = |mesh: &TriMesh, op: &Operator, i: usize| {
        for (f, lap) in &cases {
            let vals: Vec<f64> = mesh
                .positions()
                .iter()
                .map(|&p| {
                    let (u, v) = plane.coords(p);
                    f(u, v)
                })
                .collect();
            let got = op.apply(&vals).unwrap()[i];
            assert!((got - lap).abs() < 1e-9, "{}: {got} vs {lap}", op.scheme());
        }
    };
    for valence in 5..=10 {
        for seed in 0..4 {
            let mesh = plane.map(&jittered_fan(valence, seed));
            let t = Topology::new(&mesh).unwrap();
            let op = assemble(&mesh, &t, Scheme::Fitting).unwrap();
            assert_eq!(op.status()[0], VertexStatus::Valid);
            check(&mesh, &op, 0);
        }
    }
    // Two-ring: every valence, including 3 and 4.
    let mesh = plane.map(&shapes::jittered_grid(8, 8, 0.3, 5));
    let t = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &t, Scheme::Fitting2Ring).unwrap();
    let mut low_valence = 0;
    for i in 0..mesh.vertex_count() {
        if op.status()[i] == VertexStatus::Valid {
            check(&mesh, &op, i);
            low_valence += usize::from(t.valence(i) <= 4);
        }
    }
    assert!(low_valence > 0, "the grid should have valence 3–4 vertices");
}

#[test]
fn curvature_sum_approaches_two_over_r_on_icospheres() {
    // r = 2: κ₁ + κ₂ = 1. Measured max errors, levels 3 → 5: Δᶠ 6.6e-3 → 4.3e-4, Δᶠ two-ring
    // 2.8e-2 → 1.9e-3 (both O(h²)). Δᴬ, Δᴸ, Δᴰ converge only where the sphere's parameterisation by the
    // icosahedron's faces is smooth: their medians fall (Δᴬ 1.3e-2 → 3.7e-3, Δᴸ 7.2e-3 → 3.3e-3,
    // Δᴰ 4.5e-3 → 1.7e-3) while the maxima stall near the icosahedron's edges (6.4e-2, 6.4e-2, 2.2e-2).
    let mut previous: Vec<(f64, f64)> = vec![(f64::INFINITY, f64::INFINITY); LAPLACIANS.len()];
    let mut first_median = vec![f64::INFINITY; LAPLACIANS.len()];
    for level in 3..=5 {
        let mesh = shapes::icosphere(2.0, level);
        let t = Topology::new(&mesh).unwrap();
        for (k, op) in ops(&mesh, &t).iter().enumerate() {
            assert!(op.status().iter().all(|s| s.is_valid()));
            let err: Vec<f64> = curvature::curvature_sum(&mesh, op)
                .unwrap()
                .iter()
                .map(|c| (c - 1.0).abs())
                .collect();
            let max = err.iter().cloned().fold(0.0, f64::max);
            let med = median(err);
            match op.scheme() {
                Scheme::Fitting | Scheme::Fitting2Ring | Scheme::Auto => {
                    assert!(
                        max < 3.5 * previous[k].0 / 4.0 + 1e-12,
                        "{}: {max}",
                        op.scheme()
                    );
                    if level == 5 {
                        assert!(max < 2.5e-3, "{}: {max}", op.scheme());
                    }
                }
                _ => {
                    // Δᴸ's median is not monotone level to level (7.2e-3, 7.8e-3, 3.3e-3).
                    if level == 5 {
                        assert!(med < 0.6 * first_median[k], "{}: median {med}", op.scheme());
                    }
                    assert!(max < 0.08, "{}: {max}", op.scheme());
                    if level == 5 {
                        assert!(med < 5e-3, "{}: median {med}", op.scheme());
                    }
                }
            }
            previous[k] = (max, med);
            if level == 3 {
                first_median[k] = med;
            }
        }
    }
}

#[test]
fn principal_curvatures_on_sphere_and_torus() {
    // Sphere r = 2: k1 = k2 = 1/2, normal outward. Measured max error 8.5e-4 at level 4.
    let mesh = shapes::icosphere(2.0, 4);
    let t = Topology::new(&mesh).unwrap();
    for (pc, &p) in fitting::principal_curvatures(&mesh, &t)
        .unwrap()
        .iter()
        .zip(mesh.positions())
    {
        assert_eq!(pc.status, VertexStatus::Valid);
        assert!(pc.k1 >= pc.k2);
        assert!(
            (pc.k1 - 0.5).abs() < 2e-3 && (pc.k2 - 0.5).abs() < 2e-3,
            "{pc:?}"
        );
        assert!(dot(pc.normal, p) / 2.0 > 0.999);
    }
    // Regular torus R = 1, r = 0.4: κ_tube = 1/r, κ_axis = cos v / (R + r cos v), directions along
    // the tube's meridian and along the parallels.
    let (big, small, nu, nv) = (1.0, 0.4, 120, 60);
    let mesh = shapes::torus(big, small, nu, nv);
    let t = Topology::new(&mesh).unwrap();
    let uv = shapes::torus_parameters(nu, nv, 0.0, None);
    for (pc, &(u, v)) in fitting::principal_curvatures(&mesh, &t)
        .unwrap()
        .iter()
        .zip(&uv)
    {
        let (tube, axis) = (1.0 / small, v.cos() / (big + small * v.cos()));
        assert!((pc.k1 - tube).abs() < 0.05 * tube, "k1 {} vs {tube}", pc.k1);
        assert!((pc.k2 - axis).abs() < 0.05, "k2 {} vs {axis}", pc.k2);
        // d2 (of k2) runs along the parallel: (−sin u, cos u, 0).
        assert!(dot(pc.d2, [-u.sin(), u.cos(), 0.0]).abs() > 0.99, "{pc:?}");
        let outward = [v.cos() * u.cos(), v.cos() * u.sin(), v.sin()];
        assert!(dot(pc.normal, outward) > 0.99);
    }
}

#[test]
fn fitting_beats_meyer_on_an_irregular_torus() {
    let (big, small, nu, nv, jitter, seed) = (1.0, 0.4, 120, 60, 0.3, 11);
    let mesh = shapes::jittered_torus(big, small, nu, nv, jitter, seed);
    let t = Topology::new(&mesh).unwrap();
    let uv = shapes::torus_parameters(nu, nv, jitter, Some(seed));
    let median_error = |scheme| {
        let op = assemble(&mesh, &t, scheme).unwrap();
        let h = curvature::mean_curvature(&mesh, &t, &op).unwrap();
        median(
            h.iter()
                .zip(&uv)
                .zip(op.status())
                .filter(|(_, s)| s.is_valid())
                .map(|((h, &(_, v)), _)| (h - shapes::torus_mean_curvature(big, small, v)).abs())
                .collect(),
        )
    };
    // Measured: Δ⁴ 1.19e-1, Δᶠ 1.52e-2, two-ring 2.1e-2, auto 1.42e-2.
    let meyer = median_error(Scheme::Meyer);
    for scheme in [Scheme::Fitting, Scheme::Fitting2Ring, Scheme::Auto] {
        let e = median_error(scheme);
        assert!(
            3.0 * e < meyer,
            "{scheme}: median |H| error {e} vs Δ⁴ {meyer}"
        );
    }
}

#[test]
fn table_5_2_constants_for_f1_on_the_four_directional_domain() {
    // The paper's Table 5.2, F₁: asymptotic max error / h² over q = (i/20, j/20), i, j = 1…19.
    // Measured at h = 2⁻⁵: Δᴬ 3.125e-2, Δᴸ 5.07e-2, Δᶠ 5.50e-2, Δᴰ 1.562e-2.
    let f1 = |x: f64, y: f64| (4.0 - (x - 0.5).powi(2) - (y - 0.5).powi(2)).sqrt();
    let h = 1.0 / 32.0;
    for (scheme, paper, tolerance) in [
        (Scheme::AveragedGradient, 3.12e-2, 0.02),
        (Scheme::Direct, 1.56e-2, 0.02),
        (Scheme::Fitting, 5.57e-2, 0.03),
        (Scheme::LoopGradient, 5.55e-2, 0.12),
    ] {
        let mut worst: f64 = 0.0;
        for i in 1..20 {
            for j in 1..20 {
                let (mesh, c) = patch((i as f64 / 20.0, j as f64 / 20.0), h, 3, true, &f1);
                let t = Topology::new(&mesh).unwrap();
                let op = assemble(&mesh, &t, scheme).unwrap();
                assert!(op.is_valid(c));
                // Exact κ₁ + κ₂ = 1 on the sphere of radius 2.
                let k = curvature::curvature_sum(&mesh, &op).unwrap()[c];
                worst = worst.max((k - 1.0).abs());
            }
        }
        let constant = worst / (h * h);
        assert!(
            (constant - paper).abs() < tolerance * paper,
            "{scheme}: {constant:.4e} vs the paper's {paper:.2e}"
        );
    }
}

#[test]
fn table_5_1_constants_for_f3_on_the_three_directional_domain() {
    // Table 5.1, F₃: every scheme converges as h² on domain (a). Max error / h² over
    // q = (i/20, j/20), measured at h = 2⁻⁵ → 2⁻⁷: Δᴬ 6.10e2 → 6.64e2 (paper 7.12e2), Δᴸ 5.05e2 →
    // 5.36e2 (5.77e2), Δᴰ 4.49e2 → 4.74e2 (5.07e2), Δᶠ 4.83e1 → 5.00e1 (4.90e1).
    let f3 = |x: f64, y: f64| (1.25 + (5.4 * y).cos()) / (6.0 + 6.0 * (3.0 * x - 1.0).powi(2));
    let exact = |x: f64, y: f64| {
        // κ₁ + κ₂ of the graph z = F₃ by central differences of the exact function (step 1e-4).
        let e = 1e-4;
        let (fx, fy) = (
            (f3(x + e, y) - f3(x - e, y)) / (2.0 * e),
            (f3(x, y + e) - f3(x, y - e)) / (2.0 * e),
        );
        let fxx = (f3(x + e, y) - 2.0 * f3(x, y) + f3(x - e, y)) / (e * e);
        let fyy = (f3(x, y + e) - 2.0 * f3(x, y) + f3(x, y - e)) / (e * e);
        let fxy = (f3(x + e, y + e) - f3(x + e, y - e) - f3(x - e, y + e) + f3(x - e, y - e))
            / (4.0 * e * e);
        ((1.0 + fy * fy) * fxx - 2.0 * fx * fy * fxy + (1.0 + fx * fx) * fyy)
            / (1.0 + fx * fx + fy * fy).powf(1.5)
    };
    for (scheme, paper) in [
        (Scheme::AveragedGradient, 7.12e2),
        (Scheme::LoopGradient, 5.77e2),
        (Scheme::Direct, 5.07e2),
        (Scheme::Fitting, 4.90e1),
    ] {
        let constant = |h: f64| {
            let mut worst: f64 = 0.0;
            for i in 1..20 {
                for j in 1..20 {
                    let q = (i as f64 / 20.0, j as f64 / 20.0);
                    let (mesh, c) = patch(q, h, 3, false, &f3);
                    let t = Topology::new(&mesh).unwrap();
                    let op = assemble(&mesh, &t, scheme).unwrap();
                    let k = curvature::curvature_sum(&mesh, &op).unwrap()[c];
                    worst = worst.max((k.abs() - exact(q.0, q.1).abs()).abs());
                }
            }
            worst / (h * h)
        };
        let (coarse, fine) = (constant(1.0 / 32.0), constant(1.0 / 128.0));
        assert!(
            (fine / coarse - 1.0).abs() < 0.12,
            "{scheme}: error/h² {coarse:.3e} → {fine:.3e}"
        );
        assert!(
            (fine / paper - 1.0).abs() < 0.1,
            "{scheme}: error/h² {fine:.3e} vs the paper's {paper:.2e}"
        );
    }
}

#[test]
fn low_valence_and_singular_fits_fall_back_with_finite_rows() {
    // Valence 3 and 4: reduced basis, which still reproduces x² + y² on a plane (Δ = 4).
    for valence in [3, 4] {
        let mesh = jittered_fan(valence, 1);
        let t = Topology::new(&mesh).unwrap();
        let op = assemble(&mesh, &t, Scheme::Fitting).unwrap();
        assert_eq!(op.status()[0], VertexStatus::ReducedBasis);
        let f: Vec<f64> = mesh
            .positions()
            .iter()
            .map(|p| p[0] * p[0] + p[1] * p[1])
            .collect();
        assert!((op.apply(&f).unwrap()[0] - 4.0).abs() < 1e-10);
        // The two-ring of a lone fan leaves the mesh.
        let two = assemble(&mesh, &t, Scheme::Fitting2Ring).unwrap();
        assert_eq!(two.status()[0], VertexStatus::NearBoundary);
    }
    // Valence 6 whose samples lie on the conic y(x − 1) = 0: the centre and two neighbours on the
    // x axis, four neighbours on the line x = 1. The normal equations are singular.
    let pts = [
        [0.0, 0.0, 0.0],
        [0.8, 0.0, 0.0],
        [1.0, 0.5, 0.0],
        [1.0, 1.5, 0.0],
        [-0.9, 0.0, 0.0],
        [1.0, -1.2, 0.0],
        [1.0, -0.4, 0.0],
    ];
    let faces = (0..6u32).map(|k| [0, 1 + k, 1 + (k + 1) % 6]).collect();
    let mesh = TriMesh::new(pts.to_vec(), faces).unwrap();
    let t = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &t, Scheme::Fitting).unwrap();
    assert_eq!(op.status()[0], VertexStatus::MinimumNorm);
    assert!(op.matrix().values().iter().all(|v| v.is_finite()));
    // The fit is linear in the data, so linear functions are fitted by the same linear function of
    // the (planar) fitted surface and still have Δ = 0; constants too.
    let lin: Vec<f64> = pts.iter().map(|p| 2.0 * p[0] - p[1] + 1.0).collect();
    assert!(op.apply(&lin).unwrap()[0].abs() < 1e-8);
    assert!(op.apply(&[1.0; 7]).unwrap()[0].abs() < 1e-10);
    let pc = fitting::principal_curvatures(&mesh, &t).unwrap();
    assert_eq!(pc[0].status, VertexStatus::MinimumNorm);
    assert!(pc[0].k1.abs() < 1e-8 && pc[0].k2.abs() < 1e-8);
    // A fan with a zero-area face is degenerate for every scheme, with a zero row.
    let pts = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
    ];
    let faces = vec![[0, 1, 3], [0, 3, 4], [0, 4, 5], [0, 5, 1], [1, 2, 3]];
    let mut positions = pts.to_vec();
    positions[1] = [0.0, 0.0, 0.0 + 1e-300]; // p_1 on top of p_0: faces (0, 1, ·) have zero area
    let mesh = TriMesh::new(positions, faces).unwrap();
    let t = Topology::new(&mesh).unwrap();
    for op in ops(&mesh, &t) {
        assert_eq!(op.status()[0], VertexStatus::Degenerate, "{}", op.scheme());
        assert_eq!(op.matrix().row(0).0.len(), 0);
    }
}

#[test]
fn invalid_rows_are_zero_and_nothing_is_nan() {
    let meshes = [
        shapes::grid(6, 6),
        shapes::cone(8, 3, 1.0),
        shapes::fan(6, 0.2),
        shapes::jittered_grid(7, 5, 0.3, 2),
        shapes::uv_sphere(1.0, 12, 8),
        shapes::tetrahedron(),
    ];
    for mesh in &meshes {
        let t = Topology::new(mesh).unwrap();
        let mut all = ops(mesh, &t);
        all.push(gradient::averaged_gradient(mesh, &t).unwrap());
        all.push(gradient::loop_gradient(mesh, &t).unwrap());
        for op in &all {
            let rows = op.matrix().nrows() / mesh.vertex_count();
            assert!(op.matrix().values().iter().all(|v| v.is_finite()));
            for i in 0..mesh.vertex_count() {
                let s = op.status()[i];
                if t.is_boundary(i) && !(rows == 3 && op.scheme() == Scheme::AveragedGradient) {
                    assert_eq!(s, VertexStatus::Boundary, "{} at {i}", op.scheme());
                }
                if !s.is_valid() {
                    for r in 0..rows {
                        assert!(op.matrix().row(rows * i + r).1.iter().all(|&v| v == 0.0));
                    }
                }
            }
        }
        // Δᴬ, Δᴸ flag vertices with a boundary neighbour; Δᴰ those with a boundary edge in the link.
        for op in &all[..3] {
            for i in 0..mesh.vertex_count() {
                let near = !t.is_boundary(i)
                    && if op.scheme() == Scheme::Direct {
                        t.opposite(i).contains(&beltrami::mesh::NO_VERTEX)
                    } else {
                        t.one_ring(i).iter().any(|&j| t.is_boundary(j as usize))
                    };
                if near && op.status()[i] != VertexStatus::Degenerate {
                    assert_eq!(
                        op.status()[i],
                        VertexStatus::NearBoundary,
                        "{} at {i}",
                        op.scheme()
                    );
                }
            }
        }
    }
}

#[test]
fn indirect_laplacian_is_the_divergence_of_the_gradient() {
    // Δᴬ f against (3.3) evaluated by hand from ∇ᴬ f, with n̄_j from the paper's formula (3.6).
    let mesh = shapes::jittered_torus(1.0, 0.4, 24, 12, 0.3, 4);
    let t = Topology::new(&mesh).unwrap();
    let pos = mesh.positions();
    let f: Vec<f64> = pos
        .iter()
        .map(|p| (3.0 * p[0]).sin() + p[1] * p[2])
        .collect();
    for (scheme, g) in [
        (
            Scheme::AveragedGradient,
            gradient::averaged_gradient(&mesh, &t).unwrap(),
        ),
        (
            Scheme::LoopGradient,
            gradient::loop_gradient(&mesh, &t).unwrap(),
        ),
    ] {
        let grad = g.apply(&f).unwrap();
        let lap = assemble(&mesh, &t, scheme).unwrap().apply(&f).unwrap();
        for i in 0..mesh.vertex_count() {
            let ring = t.one_ring(i);
            let n = ring.len();
            let (mut sum, mut area) = (0.0, 0.0);
            for k in 0..n {
                let (pi, pj, pn) = (
                    pos[i],
                    pos[ring[k] as usize],
                    pos[ring[(k + 1) % n] as usize],
                );
                let (e1, e2) = (sub(pj, pi), sub(pn, pi));
                let a2 = (dot(e1, e1) * dot(e2, e2) - dot(e1, e2).powi(2)).sqrt();
                area += a2 / 2.0;
                let (a, b) = (dot(sub(pi, pj), sub(pj, pn)), dot(sub(pi, pn), sub(pn, pj)));
                let nbar: Vec<f64> = (0..3)
                    .map(|c| -(a * (pn[c] - pi[c]) + b * (pj[c] - pi[c])) / a2)
                    .collect();
                for v in [ring[k] as usize, ring[(k + 1) % n] as usize] {
                    sum += (0..3).map(|c| nbar[c] * grad[3 * v + c]).sum::<f64>();
                }
            }
            let by_hand = sum / (2.0 * area);
            assert!(
                (lap[i] - by_hand).abs() < 1e-10 * (1.0 + by_hand.abs()),
                "{scheme} at {i}"
            );
        }
    }
}

#[test]
fn direct_matches_the_papers_formula() {
    // Δᴰ f against (3.5)–(3.9) transcribed literally, on every layout of a row: distinct columns
    // (icosahedron), valence-4 neighbours whose two opposite vertices share an entry (jittered torus;
    // octahedron, where all four coincide), and opposite vertices that are ring vertices, whose
    // repeated columns go through the general merge (tetrahedron).
    let tetrahedron = TriMesh::new(
        vec![
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, 1.0],
        ],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    )
    .unwrap();
    let meshes = [
        (
            "jittered torus",
            shapes::jittered_torus(1.0, 0.4, 24, 12, 0.3, 9),
        ),
        ("icosahedron", shapes::icosahedron(1.0)),
        ("octahedron", octahedron()),
        ("tetrahedron", tetrahedron),
    ];
    for (name, mesh) in &meshes {
        let t = Topology::new(mesh).unwrap();
        let pos = mesh.positions();
        let f: Vec<f64> = pos
            .iter()
            .map(|p| (2.0 * p[1]).cos() * p[0] + p[2])
            .collect();
        let op = assemble(mesh, &t, Scheme::Direct).unwrap();
        let lap = op.apply(&f).unwrap();
        let area2 = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
            let (u, v) = (sub(b, a), sub(c, a));
            (dot(u, u) * dot(v, v) - dot(u, v).powi(2)).sqrt()
        };
        for i in 0..mesh.vertex_count() {
            assert!(op.is_valid(i), "{name} vertex {i}");
            let (cols, _) = op.matrix().row(i);
            assert!(cols.windows(2).all(|w| w[0] < w[1]), "{name} row {i}");
            let (ring, opp) = (t.one_ring(i), t.opposite(i));
            let n = ring.len();
            let (mut sum, mut area) = (0.0, 0.0);
            for k in 0..n {
                let (j, jp, jo) = (
                    ring[k] as usize,
                    ring[(k + 1) % n] as usize,
                    opp[k] as usize,
                );
                let (pi, pj, pp, po) = (pos[i], pos[j], pos[jp], pos[jo]);
                area += area2(pi, pj, pp) / 2.0;
                let bar = |apex: [f64; 3], fa: f64| {
                    let (a, b) = (
                        dot(sub(apex, pj), sub(pj, pp)),
                        dot(sub(apex, pp), sub(pp, pj)),
                    );
                    let s = area2(apex, pj, pp);
                    let nv: Vec<f64> = (0..3)
                        .map(|c| -(a * (pp[c] - apex[c]) + b * (pj[c] - apex[c])) / s)
                        .collect();
                    (nv, -(a * (f[jp] - fa) + b * (f[j] - fa)) / s)
                };
                let ((n1, f1), (n2, f2)) = (bar(pi, f[i]), bar(po, f[jo]));
                let dn = ((0..3).map(|c| (n1[c] - n2[c]).powi(2)).sum::<f64>()).sqrt();
                sum += (f1 - f2) / dn * norm(sub(pj, pp));
            }
            let by_hand = sum / area;
            assert!(
                (lap[i] - by_hand).abs() < 1e-10 * (1.0 + by_hand.abs()),
                "{name} vertex {i}: {} against {by_hand}",
                lap[i]
            );
        }
    }
}

#[test]
fn auto_picks_the_operator_whose_theorem_applies() {
    let flat = |_: f64, _: f64| 0.0;
    let bump = |x: f64, y: f64| 0.3 * (x * x - 0.5 * y * y);
    for f in [&flat as &dyn Fn(f64, f64) -> f64, &bump] {
        // Three-directional grid: Theorem 2.1 holds at every interior vertex → Δ⁴ rows.
        let (mesh, c) = patch((0.0, 0.0), 0.05, 4, false, f);
        let t = Topology::new(&mesh).unwrap();
        let auto = assemble(&mesh, &t, Scheme::Auto).unwrap();
        let meyer = assemble(&mesh, &t, Scheme::Meyer).unwrap();
        for i in 0..mesh.vertex_count() {
            if !t.is_boundary(i) {
                assert_eq!(auto.status()[i], VertexStatus::AutoMeyer, "vertex {i}");
                assert_eq!(auto.matrix().row(i), meyer.matrix().row(i));
            }
        }
        assert!(auto.is_valid(c));
        // Four-directional grid: valences 8 and 4, symmetric (4.4) → Δᴬ rows where the neighbours are
        // interior; the valence-8 vertices fail Theorem 2.1.
        let (mesh, c) = patch((0.0, 0.0), 0.05, 4, true, f);
        let t = Topology::new(&mesh).unwrap();
        let auto = assemble(&mesh, &t, Scheme::Auto).unwrap();
        let averaged = assemble(&mesh, &t, Scheme::AveragedGradient).unwrap();
        assert_eq!(auto.status()[c], VertexStatus::AutoAveragedGradient);
        for i in 0..mesh.vertex_count() {
            if averaged.is_valid(i) {
                assert_eq!(
                    auto.status()[i],
                    VertexStatus::AutoAveragedGradient,
                    "vertex {i}"
                );
                assert_eq!(auto.matrix().row(i), averaged.matrix().row(i));
            }
        }
    }
    // Jittered grid: no symmetry → one-ring fitting at valence ≥ 5, two-ring fitting at 3–4.
    let mesh = shapes::jittered_grid(10, 10, 0.3, 8);
    let t = Topology::new(&mesh).unwrap();
    let auto = assemble(&mesh, &t, Scheme::Auto).unwrap();
    let two = assemble(&mesh, &t, Scheme::Fitting2Ring).unwrap();
    let (mut one_ring, mut two_ring) = (0, 0);
    for i in 0..mesh.vertex_count() {
        let s = auto.status()[i];
        if t.is_boundary(i) {
            assert_eq!(s, VertexStatus::Boundary);
        } else if t.valence(i) >= 5 {
            assert_eq!(s, VertexStatus::AutoFitting, "vertex {i}");
            one_ring += 1;
        } else if two.is_valid(i) {
            assert_eq!(s, VertexStatus::AutoFitting2Ring, "vertex {i}");
            two_ring += 1;
        } else {
            assert_eq!(s, VertexStatus::NearBoundary, "vertex {i}");
        }
    }
    assert!(one_ring > 40 && two_ring > 0, "{one_ring} {two_ring}");
}

/// The symmetry (4.4) at a four-directional grid's valence-4 centres is judged from the two-ring,
/// so `auto`'s answer holds across the spacings the paper's experiment fits its laws on (h = 2⁻⁷ …
/// 2⁻⁹): Δᴬ at the valence-8 vertex next to the steep ridge of F2 = tanh(9(y − x)), where the
/// centres' own defects are mostly tangential, and never Δᴬ once one neighbouring centre is moved off
/// centre in the parameter domain (a first-order violation of (4.4)). Testing each centre's defects
/// alone gave Fitting at 2⁻⁷ and 2⁻⁸ and Δᴬ at 2⁻⁹.
#[test]
fn auto_judges_the_symmetry_alike_at_every_mesh_size() {
    let f = |x: f64, y: f64| (9.0 * (y - x)).tanh();
    let q = (0.45, 0.5);
    for h in [2f64.powi(-7), 2f64.powi(-8), 2f64.powi(-9)] {
        let (mesh, c) = patch(q, h, 3, true, &f);
        let t = Topology::new(&mesh).unwrap();
        let auto = assemble(&mesh, &t, Scheme::Auto).unwrap();
        assert_eq!(
            auto.status()[c],
            VertexStatus::AutoAveragedGradient,
            "h = {h}"
        );
        // The centre of the square up and to the right of c, moved by 0.15 h along x.
        let &moved = t
            .one_ring(c)
            .iter()
            .find(|&&j| {
                let [x, y, _] = mesh.positions()[j as usize];
                (x - q.0 - 0.5 * h).abs() < 1e-12 && (y - q.1 - 0.5 * h).abs() < 1e-12
            })
            .expect("the centre next to c");
        let mut pos = mesh.positions().to_vec();
        let (x, y) = (q.0 + 0.65 * h, q.1 + 0.5 * h);
        pos[moved as usize] = [x, y, f(x, y)];
        let skewed = TriMesh::new(pos, mesh.faces().to_vec()).unwrap();
        let t = Topology::new(&skewed).unwrap();
        let auto = assemble(&skewed, &t, Scheme::Auto).unwrap();
        assert_eq!(auto.status()[c], VertexStatus::AutoFitting, "h = {h}");
    }
}

#[test]
fn fused_indirect_assembly_equals_the_composition_on_every_path() {
    use beltrami::operator::{assemble_with_pattern, indirect, TwoRingPattern};
    // The fused Δᴬ/Δᴸ's first assembly writes rows at offsets bounded from valences: exactly on the
    // tori and the icosahedron, with rows moved up where a degenerate face empties rows (the
    // collapsed torus), rows of zero length on the open grid, and by its fallback where the bound is
    // too small (the octahedron, whose far vertex is across all four edges of each link).
    // Assemblies on a two-ring pattern share its rows, and copy and close them up where a row is
    // empty (the collapsed torus); rows longer than 256 entries (the bipyramid's) take two-byte
    // positions. The large jittered torus
    // spans several blocks of rows, so rows near block ends take neighbours' gradients from outside
    // their block.
    let torus = shapes::torus(1.0, 0.4, 24, 12);
    let mut collapsed = torus.positions().to_vec();
    collapsed[40] = collapsed[41];
    let collapsed = TriMesh::new(collapsed, torus.faces().to_vec()).unwrap();
    let meshes = [
        ("torus", torus),
        ("collapsed torus", collapsed),
        (
            "jittered torus",
            shapes::jittered_torus(1.0, 0.4, 20, 10, 0.3, 2),
        ),
        ("grid", shapes::jittered_grid(9, 9, 0.3, 1)),
        (
            "large jittered torus",
            shapes::jittered_torus(1.0, 0.4, 160, 128, 0.3, 5),
        ),
        ("icosahedron", shapes::icosahedron(1.0)),
        ("octahedron", octahedron()),
        ("bipyramid", shapes::bipyramid(300)),
        // The apex's ball (3,001 vertices) is too large; the first ring's rows next to it have
        // about 1,500 columns, sorted by comparison rather than counted.
        ("cone of valence 1500", shapes::cone(1500, 4, 1.0)),
    ];
    for (name, mesh) in &meshes {
        let t = Topology::new(mesh).unwrap();
        for (scheme, g) in [
            (
                Scheme::AveragedGradient,
                gradient::averaged_gradient(mesh, &t).unwrap(),
            ),
            (
                Scheme::LoopGradient,
                gradient::loop_gradient(mesh, &t).unwrap(),
            ),
        ] {
            let composed = indirect::divergence_of(mesh, &t, &g, scheme).unwrap();
            // Without a pattern every assembly merges its rows; on one, it only adds values, the
            // same on every reuse and on a clone of the topology.
            let fresh = Topology::new(mesh).unwrap();
            let pattern = TwoRingPattern::new(&fresh);
            let clone = fresh.clone();
            for call in [
                "merged",
                "merged again",
                "pattern",
                "pattern again",
                "clone",
            ] {
                let fused = match call {
                    "merged" | "merged again" => assemble(mesh, &fresh, scheme),
                    "clone" => assemble_with_pattern(mesh, &clone, scheme, &pattern),
                    _ => assemble_with_pattern(mesh, &fresh, scheme, &pattern),
                }
                .unwrap();
                assert_eq!(
                    fused.status(),
                    composed.status(),
                    "{name} {scheme:?} {call}"
                );
                assert_eq!(
                    fused.matrix(),
                    composed.matrix(),
                    "{name} {scheme:?} {call}"
                );
            }
            assert!(
                composed.status().iter().any(|s| s.is_valid()),
                "{name} {scheme:?}: no valid row"
            );
        }
    }
}

fn octahedron() -> TriMesh {
    let v = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let f = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    TriMesh::new(v, f).unwrap()
}

#[test]
fn two_ring_rows_stop_at_the_support_bound_and_auto_falls_back_to_one_ring_rows() {
    use beltrami::operator::MAX_TWO_RING_SUPPORT;
    // A bipyramid of valence 10,000 at both apexes: every two-ring ball holds all 10,002
    // vertices. Without the bound the two-ring operators would have 10⁸ entries and cost
    // O(valence³) to fit and sort.
    let m = 10_000;
    let mesh = shapes::bipyramid(m);
    let t = Topology::new(&mesh).unwrap();
    let n = mesh.vertex_count();
    for scheme in [
        Scheme::Fitting2Ring,
        Scheme::AveragedGradient,
        Scheme::LoopGradient,
    ] {
        for call in ["first", "second", "third"] {
            let op = assemble(&mesh, &t, scheme).unwrap();
            assert!(
                op.status()
                    .iter()
                    .all(|&s| s == VertexStatus::SupportTooLarge),
                "{scheme:?} {call}"
            );
            assert_eq!(op.matrix().nnz(), 0, "{scheme:?} {call}");
        }
    }
    // `auto` gives every vertex a one-ring row: the apexes the fit, the rim vertices (valence 4)
    // its reduced basis; rows of the one-ring's length.
    let op = assemble(&mesh, &t, Scheme::Auto).unwrap();
    for (i, &s) in op.status().iter().enumerate() {
        let want = if i < m {
            VertexStatus::ReducedBasis
        } else {
            VertexStatus::AutoFitting
        };
        assert_eq!(s, want, "vertex {i}");
        assert_eq!(op.matrix().row(i).0.len(), t.valence(i) + 1, "vertex {i}");
    }
    // The rim is a unit circle in the plane between apexes at height ±1: the fit at an apex is
    // the paraboloid through the cone, finite.
    let h = curvature::mean_curvature(&mesh, &t, &op).unwrap();
    assert!(h.iter().all(|v| v.is_finite()));
    // Principal curvatures at valence 4 use the two-ring fit where it is allowed: here they fall
    // back to the one-ring fit, still finite.
    let pc = fitting::principal_curvatures(&mesh, &t).unwrap();
    assert!(pc.iter().all(|p| p.k1.is_finite() && p.k2.is_finite()));
    assert!(pc[..m]
        .iter()
        .all(|p| p.status == VertexStatus::ReducedBasis));

    assert_eq!(n, m + 2);

    // Just below the bound every row is there, with the whole mesh as its support.
    let m = MAX_TWO_RING_SUPPORT - 2;
    let mesh = shapes::bipyramid(m);
    let t = Topology::new(&mesh).unwrap();
    for scheme in [Scheme::Fitting2Ring, Scheme::LoopGradient] {
        let op = assemble(&mesh, &t, scheme).unwrap();
        assert!(op.status().iter().all(|s| s.is_valid()), "{scheme:?}");
        assert!(op.matrix().nnz() <= (m + 2) * (m + 2), "{scheme:?}");
        let ones = vec![1.0; m + 2];
        let l1 = op.apply(&ones).unwrap();
        let scale: f64 = op
            .matrix()
            .values()
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        assert!(
            l1.iter().all(|v| v.abs() <= 1e-9 * scale),
            "{scheme:?}: L·1 ≠ 0"
        );
    }
}

/// A rank-deficient fit (the lower apex of a three-segment bipyramid whose vertex 0 sits right
/// above it, so two of its samples share their tangent coordinates) falls back to the
/// minimum-norm solution; its row must still annihilate constants. Found by the `assemble` fuzz
/// target: the pseudo-inverse dropped the constant from the kept eigenspace.
#[test]
fn minimum_norm_rows_annihilate_constants() {
    let mut mesh = shapes::bipyramid(3);
    let mut p = mesh.positions().to_vec();
    p[0][0] = 0.0;
    mesh.set_positions(p).unwrap();
    let topology = Topology::new(&mesh).unwrap();
    let mut checked = 0;
    for scheme in [Scheme::Fitting, Scheme::Fitting2Ring] {
        let op = assemble(&mesh, &topology, scheme).unwrap();
        let ones = vec![1.0; mesh.vertex_count()];
        let l1 = op.apply(&ones).unwrap();
        for i in 0..mesh.vertex_count() {
            if op.status()[i] != VertexStatus::MinimumNorm {
                continue;
            }
            checked += 1;
            let (_, vals) = op.matrix().row(i);
            let abs: f64 = vals.iter().map(|v| v.abs()).sum();
            assert!(
                l1[i].abs() <= 1e-12 * abs,
                "{scheme} row {i}: L·1 = {:e} of {abs:e}",
                l1[i]
            );
        }
    }
    assert!(
        checked > 0,
        "no minimum-norm row: the case no longer tests the fallback"
    );
}
