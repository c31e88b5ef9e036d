//! Geometric flows against closed forms and invariants: the shrinking sphere of mean curvature flow,
//! volume conservation of the averaged and fourth-order flows, spheres as fixed points, monotone
//! Willmore energy, denoising, constraints, the divergence guard and cancellation.

use beltrami::flow::{
    evolve, stable_time_step, Constraint, Factorization, Flow, FlowOptions, StepControl, Stepping,
};
use beltrami::geometry::{norm, sub};
use beltrami::operator::assemble_with_pair;
use beltrami::{shapes, Error, Scheme, Topology, TriMesh};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn options(flow: Flow, scheme: Scheme, stepping: Stepping, dt: f64, steps: usize) -> FlowOptions {
    let mut o = FlowOptions::default();
    o.flow = flow;
    o.scheme = scheme;
    o.stepping = stepping;
    o.dt = dt;
    o.steps = steps;
    o
}

fn centroid(m: &TriMesh) -> [f64; 3] {
    let n = m.vertex_count() as f64;
    let s = m
        .positions()
        .iter()
        .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]]);
    [s[0] / n, s[1] / n, s[2] / n]
}

fn mean_radius(m: &TriMesh) -> f64 {
    let c = centroid(m);
    m.positions().iter().map(|&p| norm(sub(p, c))).sum::<f64>() / m.vertex_count() as f64
}

fn volume(m: &TriMesh) -> f64 {
    beltrami::curvature::enclosed_volume(m)
}

fn area(m: &TriMesh) -> f64 {
    beltrami::curvature::surface_area(m)
}

/// 36πV²/A³: 1 for a sphere, below for anything else.
fn isoperimetric(m: &TriMesh) -> f64 {
    36.0 * std::f64::consts::PI * volume(m).powi(2) / area(m).powi(3)
}

/// Under `∂x/∂t = Δx = −(κ₁+κ₂)n` a sphere stays round with `r(t)² = r₀² − 4t`. Checked at every
/// step until `r = r₀/2`, within 1 %.
fn sphere_shrinks(scheme: Scheme, stepping: Stepping) -> f64 {
    let mut mesh = shapes::icosphere(1.0, 3);
    let topology = Topology::new(&mesh).unwrap();
    let probe = options(Flow::MeanCurvature, scheme, Stepping::Explicit, 1.0, 1);
    // The stability bound falls like r²; 0.2 of the initial one stays below it down to r₀/2.
    let dt = match stepping {
        Stepping::Explicit => 0.2 * stable_time_step(&mesh, &topology, &probe).unwrap(),
        _ => 5e-4,
    };
    let o = options(Flow::MeanCurvature, scheme, stepping, dt, 1);
    let r0 = mean_radius(&mesh);
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    loop {
        let exact = (r0 * r0 - 4.0 * (t + dt)).sqrt();
        if exact.is_nan() || exact <= 0.5 * r0 {
            break;
        }
        evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
        t += dt;
        let err = (mean_radius(&mesh) - exact).abs() / exact;
        worst = worst.max(err);
        assert!(
            err < 0.01,
            "{scheme} {stepping:?}: r = {} vs {exact} at t = {t}",
            mean_radius(&mesh)
        );
    }
    assert!(t > 0.18, "ran to t = {t}");
    println!("{scheme} {stepping:?}: dt {dt:.2e}, worst radius error {worst:.3e}");
    worst
}

#[test]
fn sphere_radius_follows_closed_form_explicit() {
    sphere_shrinks(Scheme::Meyer, Stepping::Explicit);
    sphere_shrinks(Scheme::Desbrun, Stepping::Explicit);
}

#[test]
fn sphere_radius_follows_closed_form_semi_implicit() {
    sphere_shrinks(Scheme::Meyer, Stepping::SemiImplicit);
    sphere_shrinks(Scheme::Desbrun, Stepping::SemiImplicit);
    // Xu's Δᶠ: non-symmetric, solved by LU.
    sphere_shrinks(Scheme::Fitting, Stepping::SemiImplicit);
}

/// The symmetric schemes use Cholesky, reuse one symbolic analysis across steps; Δ² uses LU.
#[test]
fn semi_implicit_solver_choice_and_reuse() {
    let mut mesh = shapes::icosphere(1.0, 2);
    let topology = Topology::new(&mesh).unwrap();
    let o = options(
        Flow::MeanCurvature,
        Scheme::Meyer,
        Stepping::SemiImplicit,
        1e-3,
        5,
    );
    let r = evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
    assert_eq!(r.factorization, Some(Factorization::Cholesky));
    assert_eq!(r.symbolic_factorizations, 1);
    let mut mesh = shapes::icosphere(1.0, 2);
    let o = options(
        Flow::MeanCurvature,
        Scheme::Mayer,
        Stepping::SemiImplicit,
        1e-3,
        5,
    );
    let r = evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
    assert_eq!(r.factorization, Some(Factorization::Lu));
    assert_eq!(r.symbolic_factorizations, 1);
    let mut mesh = shapes::icosphere(1.0, 2);
    let o = options(
        Flow::SurfaceDiffusion,
        Scheme::Meyer,
        Stepping::SemiImplicit,
        1e-4,
        3,
    );
    let r = evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
    assert_eq!(r.factorization, Some(Factorization::Lu));
    assert_eq!(r.symbolic_factorizations, 1);
}

/// `max_i |((M − dt·C) x⁺ − M x)_i| / max_i |(M x)_i|` over the rows of the vertices that moved,
/// with `C` and `M` from `assemble_with_pair` on the previous positions.
fn pair_residual(before: &TriMesh, after: &TriMesh, scheme: Scheme, dt: f64) -> (f64, usize) {
    let topology = Topology::new(before).unwrap();
    let op = assemble_with_pair(before, &topology, scheme, None).unwrap();
    let (c, m) = (
        op.stiffness().unwrap(),
        op.mass().unwrap().diagonal().unwrap(),
    );
    let (x, y) = (before.positions(), after.positions());
    let (mut worst, mut top, mut moving) = (0.0f64, 0.0f64, 0);
    for i in (0..x.len()).filter(|&i| op.is_valid(i)) {
        moving += 1;
        let (cols, vals) = c.row(i);
        for k in 0..3 {
            let cy: f64 = cols
                .iter()
                .zip(vals)
                .map(|(&j, &v)| v * y[j as usize][k])
                .sum();
            let r = m[i] * y[i][k] - dt * cy - m[i] * x[i][k];
            worst = worst.max(r.abs());
            top = top.max((m[i] * x[i][k]).abs());
        }
    }
    (worst / top, moving)
}

/// A 12 × 12 grid lifted into a Gaussian bump of height 2 at its centre.
fn bumped(grid: &TriMesh) -> TriMesh {
    let positions = grid
        .positions()
        .iter()
        .map(|p| {
            let d2 = (p[0] - 6.0).powi(2) + (p[1] - 6.0).powi(2);
            [p[0], p[1], 2.0 * (-d2 / 8.0).exp()]
        })
        .collect();
    TriMesh::new(positions, grid.faces().to_vec()).unwrap()
}

/// One semi-implicit mean-curvature step solves `(M − dt·C) x⁺ = M x` on the moving rows, by
/// Cholesky, for Δ⁴ (`C`, `M` libigl's cotmatrix and mixed mass) and for the umbrellas (their
/// weights and weight sums), on a closed sphere and on a bump with a held boundary.
#[test]
fn semi_implicit_step_solves_the_stiffness_mass_system() {
    let bump = bumped(&shapes::jittered_grid(12, 12, 0.2, 4));
    let sphere = shapes::scaled(&shapes::icosphere(1.0, 3), [1.3, 1.0, 0.8]);
    for (name, mesh, dt_meyer) in [("ellipsoid", sphere, 1e-2), ("bump", bump, 0.5)] {
        for (scheme, dt) in [
            (Scheme::Meyer, dt_meyer),
            (Scheme::UmbrellaUniform, 0.3),
            (Scheme::UmbrellaArea, 0.3),
            (Scheme::UmbrellaEdge { alpha: -1.0 }, 0.3),
        ] {
            let topology = Topology::new(&mesh).unwrap();
            let mut after = mesh.clone();
            let o = options(Flow::MeanCurvature, scheme, Stepping::SemiImplicit, dt, 1);
            let r = evolve(&mut after, &topology, &o, None, &mut |_, _| true).unwrap();
            assert_eq!(
                r.factorization,
                Some(Factorization::Cholesky),
                "{name} {scheme}"
            );
            let (residual, moving) = pair_residual(&mesh, &after, scheme, dt);
            assert!(moving > 0 && moving <= mesh.vertex_count());
            assert!(residual <= 1e-10, "{name} {scheme}: residual {residual:e}");
            let moved = mesh
                .positions()
                .iter()
                .zip(after.positions())
                .map(|(p, q)| norm(sub(*p, *q)))
                .fold(0.0, f64::max);
            assert!(moved > 1e-3, "{name} {scheme}: moved only {moved:e}");
        }
    }
}

fn ellipsoid() -> TriMesh {
    shapes::scaled(&shapes::icosphere(1.0, 3), [1.4, 1.0, 0.8])
}

/// Averaged MCF and surface diffusion on an ellipsoid: volume within 0.5 %, area falls, the
/// isoperimetric ratio rises toward the sphere's 1.
#[test]
fn volume_preserving_flows_on_ellipsoid() {
    for (flow, dt, steps) in [
        (Flow::AveragedMeanCurvature, 2e-3, 50),
        (Flow::SurfaceDiffusion, 2e-3, 50),
    ] {
        for scheme in [Scheme::Meyer, Scheme::Desbrun] {
            let mut mesh = ellipsoid();
            let topology = Topology::new(&mesh).unwrap();
            let (v0, a0, q0) = (volume(&mesh), area(&mesh), isoperimetric(&mesh));
            let o = options(flow, scheme, Stepping::SemiImplicit, dt, steps);
            let report = evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
            let drift = report
                .volume
                .iter()
                .map(|v| (v - v0).abs() / v0)
                .fold(0.0, f64::max);
            let (a1, q1) = (area(&mesh), isoperimetric(&mesh));
            println!(
                "{} {scheme}: max volume drift {drift:.2e}, area {a0:.4} -> {a1:.4}, Q {q0:.4} -> {q1:.4}",
                flow.name()
            );
            assert!(drift < 5e-3, "{}: volume drift {drift}", flow.name());
            assert!(a1 < a0 * 0.995, "{}: area {a0} -> {a1}", flow.name());
            assert!(
                q1 > q0 + 0.3 * (1.0 - q0),
                "{}: isoperimetric ratio {q0} -> {q1}",
                flow.name()
            );
            assert!(q1 <= 1.0 + 1e-3);
        }
    }
}

/// Explicit surface diffusion (small steps, coarse mesh) keeps the volume too.
#[test]
fn explicit_surface_diffusion_keeps_volume() {
    let mut mesh = shapes::scaled(&shapes::icosphere(1.0, 2), [1.4, 1.0, 0.8]);
    let topology = Topology::new(&mesh).unwrap();
    let mut o = options(
        Flow::SurfaceDiffusion,
        Scheme::Meyer,
        Stepping::Explicit,
        1.0,
        1,
    );
    o.dt = 0.5 * stable_time_step(&mesh, &topology, &o).unwrap();
    o.steps = 200;
    let (v0, q0) = (volume(&mesh), isoperimetric(&mesh));
    evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
    let drift = (volume(&mesh) - v0).abs() / v0;
    println!("explicit sdf: dt {:.2e}, drift {drift:.2e}", o.dt);
    assert!(drift < 5e-3, "drift {drift}");
    assert!(isoperimetric(&mesh) > q0);
}

/// Spheres are fixed points of surface diffusion and Willmore flow: max displacement below
/// 1e-3·r over 100 steps.
#[test]
fn fourth_order_flows_leave_sphere_in_place() {
    for flow in [Flow::SurfaceDiffusion, Flow::Willmore] {
        for (stepping, level) in [(Stepping::SemiImplicit, 3), (Stepping::Explicit, 2)] {
            let r = 2.0;
            let mut mesh = shapes::icosphere(r, level);
            let start = mesh.positions().to_vec();
            let topology = Topology::new(&mesh).unwrap();
            let mut o = options(flow, Scheme::Meyer, stepping, 5e-4 * r.powi(4), 100);
            if stepping == Stepping::Explicit {
                o.dt = 0.5 * stable_time_step(&mesh, &topology, &o).unwrap();
            }
            evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
            let moved = start
                .iter()
                .zip(mesh.positions())
                .map(|(p, q)| norm(sub(*p, *q)))
                .fold(0.0, f64::max);
            println!(
                "{} {stepping:?}: max displacement {:.2e} r",
                flow.name(),
                moved / r
            );
            assert!(
                moved < 1e-3 * r,
                "{} {stepping:?}: moved {moved}",
                flow.name()
            );
        }
    }
}

/// A torus whose quads are all cut along the same diagonal: valence 6 everywhere and the
/// three-directional parameter grid of Theorem 2.1, so Δ⁴'s H has no mesh-scale oscillation (the
/// alternating cut of `shapes::torus` has valences 4 and 8, whose oscillating discrete H relaxes
/// in the first steps and makes the discrete energy rise although the surface gets fairer).
fn three_directional_torus(big_r: f64, small_r: f64, nu: usize, nv: usize) -> TriMesh {
    let tau = 2.0 * std::f64::consts::PI;
    let mut positions = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (u, v) = (tau * i as f64 / nu as f64, tau * j as f64 / nv as f64);
            let rr = big_r + small_r * v.cos();
            positions.push([rr * u.cos(), rr * u.sin(), small_r * v.sin()]);
        }
    }
    let idx = |i: usize, j: usize| ((i % nu) * nv + j % nv) as u32;
    let mut faces = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    TriMesh::new(positions, faces).unwrap()
}

/// Xu's Δᶠ drives the fourth-order flows too (sparse LU): a sphere stays, an ellipsoid's volume too.
#[test]
fn fitting_drives_surface_diffusion() {
    let mut mesh = shapes::icosphere(1.0, 3);
    let start = mesh.positions().to_vec();
    let topology = Topology::new(&mesh).unwrap();
    let o = options(
        Flow::SurfaceDiffusion,
        Scheme::Fitting,
        Stepping::SemiImplicit,
        1e-3,
        100,
    );
    let r = evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
    assert_eq!(r.factorization, Some(Factorization::Lu));
    let moved = start
        .iter()
        .zip(mesh.positions())
        .map(|(p, q)| norm(sub(*p, *q)))
        .fold(0.0, f64::max);
    println!("fitting sdf sphere: max displacement {moved:.2e}");
    assert!(moved < 1e-3, "moved {moved}");
    let mut mesh = ellipsoid();
    let v0 = volume(&mesh);
    let o = options(
        Flow::SurfaceDiffusion,
        Scheme::Fitting,
        Stepping::SemiImplicit,
        2e-3,
        50,
    );
    evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
    let drift = (volume(&mesh) - v0).abs() / v0;
    println!("fitting sdf ellipsoid: volume drift {drift:.2e}");
    assert!(drift < 5e-3, "drift {drift}");
}

/// Willmore energy ∫H² dA never increases from step to step, on an ellipsoid and on a torus.
#[test]
fn willmore_energy_decreases() {
    let cases = [
        ("ellipsoid", ellipsoid(), 1e-3),
        ("torus", three_directional_torus(1.0, 0.45, 48, 24), 1e-4),
    ];
    for (name, mesh, dt) in cases {
        let mut mesh = mesh;
        let topology = Topology::new(&mesh).unwrap();
        let o = options(
            Flow::Willmore,
            Scheme::Meyer,
            Stepping::SemiImplicit,
            dt,
            40,
        );
        let report = evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
        let e = &report.energy;
        for w in e.windows(2) {
            assert!(
                w[1] <= w[0],
                "{name}: Willmore energy rose {} -> {}",
                w[0],
                w[1]
            );
        }
        println!("{name}: W {:.4} -> {:.4}", e[0], e[e.len() - 1]);
        assert!(e[e.len() - 1] < e[0]);
    }
}

/// A unit icosphere with seeded Gaussian noise of σ = 1 % of r along the normals.
fn noisy_sphere() -> TriMesh {
    let clean = shapes::icosphere(1.0, 4);
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let positions = clean
        .positions()
        .iter()
        .map(|&p| {
            // Box–Muller.
            let (u1, u2): (f64, f64) = (rng.gen_range(1e-12..1.0), rng.gen());
            let g = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            let s = 1.0 + 0.01 * g;
            [p[0] * s, p[1] * s, p[2] * s]
        })
        .collect();
    TriMesh::new(positions, clean.faces().to_vec()).unwrap()
}

fn rms_to_unit_sphere(m: &TriMesh) -> f64 {
    (m.positions()
        .iter()
        .map(|&p| (norm(p) - 1.0).powi(2))
        .sum::<f64>()
        / m.vertex_count() as f64)
        .sqrt()
}

/// Denoising: RMS distance to the true sphere at least 3× smaller; the volume-preserving flows keep
/// the volume within 1 %.
#[test]
fn denoising_noisy_sphere() {
    let cases = [
        (Flow::MeanCurvature, 1e-3, 4, false),
        (Flow::MeanCurvature, 1e-3, 4, true),
        (Flow::AveragedMeanCurvature, 1e-3, 4, false),
        (Flow::SurfaceDiffusion, 2e-5, 4, false),
    ];
    for (flow, dt, steps, adaptive) in cases {
        // Mean curvature flow shrinks the sphere; smoothing with it restores the volume after each
        // step (Desbrun et al.'s rescaling), the other two keep it by themselves.
        let mut mesh = noisy_sphere();
        let topology = Topology::new(&mesh).unwrap();
        let (before, v0) = (rms_to_unit_sphere(&mesh), volume(&mesh));
        let mut o = options(flow, Scheme::Meyer, Stepping::SemiImplicit, dt, steps);
        o.adaptive = adaptive;
        o.preserve_volume = flow == Flow::MeanCurvature;
        evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
        let after = rms_to_unit_sphere(&mesh);
        let drift = (volume(&mesh) - v0).abs() / v0;
        println!(
            "{} adaptive={adaptive}: RMS {before:.2e} -> {after:.2e} (gain {:.1}), volume drift {drift:.2e}",
            flow.name(),
            before / after
        );
        assert!(before > 0.008, "noise level {before}");
        assert!(
            after * 3.0 < before,
            "{}: RMS {before} -> {after}",
            flow.name()
        );
        assert!(drift < 0.01, "{}: volume drift {drift}", flow.name());
    }
}

/// A bumped open grid: boundary vertices never move (their rows are invalid); under the G¹
/// constraint their one-ring stays too; nothing becomes non-finite.
#[test]
fn constraints_and_invalid_rows_hold_vertices() {
    let bumped = bumped(&shapes::grid(12, 12));
    let topology = Topology::new(&bumped).unwrap();
    let mut ring = vec![false; bumped.vertex_count()];
    for i in 0..bumped.vertex_count() {
        if topology.is_boundary(i) {
            ring[i] = true;
            for &j in topology.one_ring(i) {
                ring[j as usize] = true;
            }
        }
    }
    let mut caller_fixed = vec![false; bumped.vertex_count()];
    caller_fixed[6 * 13 + 6] = true; // the bump's top
    for flow in Flow::ALL {
        for constraint in [
            Constraint::Free,
            Constraint::FixedBoundary,
            Constraint::FixedBoundaryRing,
        ] {
            let mut mesh = bumped.clone();
            let mut o = options(flow, Scheme::Meyer, Stepping::SemiImplicit, 1e-2, 5);
            o.constraint = constraint;
            evolve(
                &mut mesh,
                &topology,
                &o,
                Some(&caller_fixed),
                &mut |_, _| true,
            )
            .unwrap();
            let mut moved_any = false;
            for (i, (p, q)) in bumped.positions().iter().zip(mesh.positions()).enumerate() {
                assert!(q.iter().all(|c| c.is_finite()));
                let held = topology.is_boundary(i)
                    || caller_fixed[i]
                    || (constraint == Constraint::FixedBoundaryRing && ring[i]);
                if held {
                    assert_eq!(
                        p,
                        q,
                        "{} {constraint:?}: held vertex {i} moved",
                        flow.name()
                    );
                } else if p != q {
                    moved_any = true;
                }
            }
            assert!(moved_any, "{} {constraint:?}: nothing moved", flow.name());
        }
    }
}

/// Every scheme of the crate can drive the flow; one not yet available reports `Unsupported` and
/// leaves the mesh alone.
#[test]
fn every_scheme_is_selectable() {
    let base = shapes::icosphere(1.0, 2);
    let topology = Topology::new(&base).unwrap();
    for scheme in Scheme::ALL {
        let mut mesh = base.clone();
        let o = options(Flow::MeanCurvature, scheme, Stepping::SemiImplicit, 1e-3, 2);
        match evolve(&mut mesh, &topology, &o, None, &mut |_, _| true) {
            Ok(r) => {
                assert!(mesh.positions().iter().flatten().all(|c| c.is_finite()));
                assert!(r.area[2] < r.area[0], "{scheme}: area did not fall");
            }
            Err(Error::Unsupported(_)) => assert_eq!(mesh, base, "{scheme}"),
            Err(e) => panic!("{scheme}: {e}"),
        }
    }
}

/// An explicit dt far above the bound stops before the first step; one that becomes too large as
/// the sphere shrinks stops later, with the mesh at the last good step.
#[test]
fn divergence_guard_keeps_last_good_mesh() {
    let start = shapes::icosphere(1.0, 3);
    let topology = Topology::new(&start).unwrap();
    let probe = options(
        Flow::MeanCurvature,
        Scheme::Meyer,
        Stepping::Explicit,
        1.0,
        1,
    );
    let bound = stable_time_step(&start, &topology, &probe).unwrap();

    let mut mesh = start.clone();
    let o = options(
        Flow::MeanCurvature,
        Scheme::Meyer,
        Stepping::Explicit,
        10.0 * bound,
        5,
    );
    match evolve(&mut mesh, &topology, &o, None, &mut |_, _| true) {
        Err(Error::Diverged {
            step, suggested_dt, ..
        }) => {
            assert_eq!(step, 0);
            assert!(suggested_dt <= bound && suggested_dt > 0.5 * bound);
        }
        other => panic!("expected Diverged, got {other:?}"),
    }
    assert_eq!(mesh, start);

    // Just below the bound: the bound falls like r² and the guard trips part-way.
    let mut mesh = start.clone();
    let o = options(
        Flow::MeanCurvature,
        Scheme::Meyer,
        Stepping::Explicit,
        0.95 * bound,
        200,
    );
    let step = match evolve(&mut mesh, &topology, &o, None, &mut |_, _| true) {
        Err(Error::Diverged { step, .. }) => step,
        other => panic!("expected Diverged, got {other:?}"),
    };
    assert!(step > 0);
    assert!(mesh.positions().iter().flatten().all(|c| c.is_finite()));
    let mut replay = start.clone();
    let o2 = options(
        Flow::MeanCurvature,
        Scheme::Meyer,
        Stepping::Explicit,
        0.95 * bound,
        step,
    );
    evolve(&mut replay, &topology, &o2, None, &mut |_, _| true).unwrap();
    assert_eq!(mesh, replay, "not the mesh after step {}", step - 1);

    // Non-positive dt is an option error, not a divergence.
    let o3 = options(
        Flow::MeanCurvature,
        Scheme::Meyer,
        Stepping::Explicit,
        -1.0,
        1,
    );
    assert!(matches!(
        evolve(&mut mesh, &topology, &o3, None, &mut |_, _| true),
        Err(Error::InvalidOption { name: "dt", .. })
    ));
}

/// The progress callback cancels; the mesh is the one after the last completed step.
#[test]
fn progress_cancels() {
    let start = shapes::icosphere(1.0, 2);
    let topology = Topology::new(&start).unwrap();
    let o = options(
        Flow::MeanCurvature,
        Scheme::Meyer,
        Stepping::SemiImplicit,
        1e-3,
        10,
    );
    let mut mesh = start.clone();
    let mut calls = Vec::new();
    let r = evolve(&mut mesh, &topology, &o, None, &mut |k, total| {
        calls.push((k, total));
        k < 3
    });
    assert!(matches!(r, Err(Error::Cancelled { step: 3 })));
    assert_eq!(calls, vec![(1, 10), (2, 10), (3, 10)]);
    let mut replay = start.clone();
    let o3 = options(
        Flow::MeanCurvature,
        Scheme::Meyer,
        Stepping::SemiImplicit,
        1e-3,
        3,
    );
    evolve(&mut replay, &topology, &o3, None, &mut |_, _| true).unwrap();
    assert_eq!(mesh, replay);
}

#[test]
fn bad_fixed_length_is_an_error() {
    let mut mesh = shapes::icosphere(1.0, 1);
    let topology = Topology::new(&mesh).unwrap();
    let r = evolve(
        &mut mesh,
        &topology,
        &FlowOptions::default(),
        Some(&[true; 3]),
        &mut |_, _| true,
    );
    assert!(matches!(
        r,
        Err(Error::LengthMismatch { what: "fixed", .. })
    ));
}

/// The cube of side 2 as 12 triangles, counter-clockwise seen from outside.
fn cube() -> TriMesh {
    let v: Vec<[f64; 3]> = (0..8)
        .map(|k| {
            let c = |b: usize| if k >> b & 1 == 1 { 1.0 } else { -1.0 };
            [c(0), c(1), c(2)]
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let faces = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    TriMesh::new(v, faces).unwrap()
}

/// The explicit stability bound shrinks as mean curvature flow shrinks the cube: a dt of half the
/// first step's bound (the command line's old default) diverges, half of each step's own bound
/// completes.
#[test]
fn explicit_steps_adapted_to_each_steps_bound_complete() {
    let start = cube();
    assert!(volume(&start) > 0.0, "the cube is oriented outward");
    let topology = Topology::new(&start).unwrap();
    let mut o = options(
        Flow::MeanCurvature,
        Scheme::Meyer,
        Stepping::Explicit,
        1.0,
        10,
    );
    let bound = stable_time_step(&start, &topology, &o).unwrap();
    o.dt = 0.5 * bound;
    let mut mesh = start.clone();
    assert!(
        matches!(
            evolve(&mut mesh, &topology, &o, None, &mut |_, _| true),
            Err(Error::Diverged { .. })
        ),
        "a fixed dt of half the first bound is expected to diverge on the cube"
    );
    o.dt = f64::MAX;
    o.step_control = StepControl::StabilityFraction(0.5);
    let mut mesh = start.clone();
    let report = evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
    assert_eq!(report.steps_taken, 10);
    assert_eq!(report.time_steps.len(), 10);
    assert_eq!(report.time_steps[0], 0.5 * bound);
    assert!(
        report.time_steps.windows(2).all(|w| w[1] < w[0]),
        "{:?}",
        report.time_steps
    );
    assert!(
        report.volume.windows(2).all(|w| w[1] < w[0]),
        "the cube shrinks"
    );
    assert!(mesh.positions().iter().flatten().all(|c| c.is_finite()));
    // Each step's dt is half the bound on the surface it started from: replaying step by step
    // with the bound of each intermediate mesh gives the same meshes.
    let mut replay = start.clone();
    for &dt in &report.time_steps {
        let probe = options(
            Flow::MeanCurvature,
            Scheme::Meyer,
            Stepping::Explicit,
            1.0,
            1,
        );
        let b = stable_time_step(&replay, &topology, &probe).unwrap();
        assert_eq!(dt, 0.5 * b);
        let one = options(
            Flow::MeanCurvature,
            Scheme::Meyer,
            Stepping::Explicit,
            dt,
            1,
        );
        evolve(&mut replay, &topology, &one, None, &mut |_, _| true).unwrap();
    }
    assert_eq!(replay, mesh);
    // The fraction must keep steps below the bound.
    for bad in [0.0, 1.5, f64::NAN] {
        o.step_control = StepControl::StabilityFraction(bad);
        assert!(matches!(
            evolve(&mut mesh.clone(), &topology, &o, None, &mut |_, _| true),
            Err(Error::InvalidOption {
                name: "step_control",
                ..
            })
        ));
    }
}

/// Willmore flow needs H and K as curvatures: the schemes whose rows are not divided by an area
/// are refused before any step, with the reason; the others run.
#[test]
fn willmore_refuses_schemes_without_an_area_scale() {
    let start = noisy_sphere();
    let topology = Topology::new(&start).unwrap();
    for scheme in Scheme::ALL {
        let mut mesh = start.clone();
        let o = options(Flow::Willmore, scheme, Stepping::SemiImplicit, 1e-6, 1);
        let result = evolve(&mut mesh, &topology, &o, None, &mut |_, _| true);
        let unscaled = matches!(
            scheme,
            Scheme::UmbrellaUniform
                | Scheme::UmbrellaArea
                | Scheme::UmbrellaEdge { .. }
                | Scheme::UmbrellaCot
                | Scheme::Polthier
        );
        match result {
            Err(Error::InvalidOption {
                name: "scheme",
                message,
            }) if unscaled => {
                assert!(message.contains(scheme.name()), "{message}");
                assert!(message.contains("area"), "{message}");
                assert_eq!(mesh, start);
            }
            Ok(_) if !unscaled => {}
            // Refusal is the point here; whether Willmore flow converges with each is not.
            Err(Error::Unsupported(_) | Error::Diverged { .. }) if !unscaled => {}
            other => panic!("{scheme}: {other:?}"),
        }
    }
}

/// The semi-implicit steps give the same bytes whatever the number of threads: faer's dense
/// kernels split their work into a fixed number of parts, not one per thread (with one per thread
/// the LU of surface diffusion differed in the last bit between one and two threads).
#[test]
fn semi_implicit_flows_give_the_same_bytes_on_one_and_two_threads() {
    let start = shapes::jittered_torus(1.0, 0.4, 160, 80, 0.3, 7);
    let topology = Topology::new(&start).unwrap();
    let l = beltrami::flow::mean_edge_length(&start, &topology).unwrap();
    for (flow, dt) in [
        (Flow::SurfaceDiffusion, l.powi(4)),
        (Flow::MeanCurvature, l * l),
    ] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut mesh = start.clone();
                let o = options(flow, Scheme::Meyer, Stepping::SemiImplicit, dt, 2);
                evolve(&mut mesh, &topology, &o, None, &mut |_, _| true).unwrap();
                mesh
            })
        };
        let (one, two) = (run(1), run(2));
        let differing = one
            .positions()
            .iter()
            .flatten()
            .zip(two.positions().iter().flatten())
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        assert_eq!(
            differing, 0,
            "{flow:?}: coordinates differ between 1 and 2 threads"
        );
    }
}
