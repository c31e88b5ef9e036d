//! The paper's Section 5 experiment: the patterns of Tables 5.1–5.3, the constants against the
//! paper's, and the machinery under it (exact curvature, domain builders, law fitting).
//!
//! Tests named `xu_*` need Xu's operators (averaged-gradient, loop-gradient, direct, fitting, auto);
//! they fail, not skip, when one of those is not available.

use std::collections::HashMap;
use std::sync::OnceLock;

use beltrami::{Scheme, Topology};
use beltrami_paper::domains::{
    longest_edge, unstructured_evaluation_vertices, unstructured_h0, unstructured_mesh,
};
use beltrami_paper::law;
use beltrami_paper::*;

// ---------------------------------------------------------------------------------------------
// The paper's tables, from tests/data (a transcription of Tables 5.1–5.4).

#[derive(Debug, Clone)]
struct PaperEntry {
    constant: f64,
    law: String,
}

fn paper() -> &'static HashMap<(String, String, String, String), PaperEntry> {
    static PAPER: OnceLock<HashMap<(String, String, String, String), PaperEntry>> = OnceLock::new();
    PAPER.get_or_init(|| {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/xu-tables-5.1-5.4.csv"
        );
        let text = std::fs::read_to_string(path).expect("the paper's tables are in tests/data");
        text.lines()
            .skip(1)
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                (
                    (c[0].into(), c[1].into(), c[2].into(), c[3].into()),
                    PaperEntry {
                        constant: c[4].parse().expect("a number"),
                        law: c[5].into(),
                    },
                )
            })
            .collect()
    })
}

fn paper_entry(table: &str, d: Domain, f: TestFunction, s: Scheme) -> PaperEntry {
    paper()
        .get(&(
            table.into(),
            d.name().into(),
            f.name().into(),
            s.name().into(),
        ))
        .unwrap_or_else(|| panic!("no paper entry for table {table} {d} {f} {s}"))
        .clone()
}

fn table_of(d: Domain) -> &'static str {
    match d {
        Domain::ThreeDirectional => "5.1",
        Domain::FourDirectional => "5.2",
        _ => "5.3",
    }
}

// ---------------------------------------------------------------------------------------------
// Measured laws, computed once per domain and scheme.

type Laws = HashMap<TestFunction, Law>;
type LawCache = std::sync::Mutex<HashMap<(Domain, &'static str), Result<Laws, String>>>;

fn laws(d: Domain, scheme: Scheme) -> Result<Laws, String> {
    static CACHE: OnceLock<LawCache> = OnceLock::new();
    static SETUPS: OnceLock<[DomainSetup; 3]> = OnceLock::new();
    let setups = SETUPS.get_or_init(|| {
        Domain::ALL.map(|d| DomainSetup::new(d).expect("the default setups build"))
    });
    let setup = &setups[Domain::ALL.iter().position(|&x| x == d).unwrap()];
    let cache = CACHE.get_or_init(Default::default);
    if let Some(r) = cache.lock().unwrap().get(&(d, scheme.name())) {
        return r.clone();
    }
    let result = TestFunction::ALL
        .iter()
        .map(|&f| {
            let ms = measure_levels(setup, f, scheme).map_err(|e| e.to_string())?;
            Ok((f, law_of(&ms).map_err(|e| e.to_string())?))
        })
        .collect::<Result<Laws, String>>();
    cache
        .lock()
        .unwrap()
        .insert((d, scheme.name()), result.clone());
    result
}

/// The laws of one of Xu's operators; fails loudly when it is missing.
fn xu_laws(d: Domain, scheme: Scheme) -> Laws {
    laws(d, scheme).unwrap_or_else(|e| panic!("{scheme} on domain ({d}) is needed here: {e}"))
}

fn classic_laws(d: Domain, scheme: Scheme) -> Laws {
    laws(d, scheme).expect("classic schemes are built in")
}

fn assert_order(laws: &Laws, d: Domain, s: Scheme, lo: f64, hi: f64) {
    for f in TestFunction::ALL {
        let law = laws[&f];
        assert!(
            law.converges() && (lo..=hi).contains(&law.order()),
            "({d}) {f} {s}: expected order in [{lo}, {hi}], got {law} (k = {:.3})",
            law.order()
        );
    }
}

fn assert_bounded(laws: &Laws, d: Domain, s: Scheme, fs: &[TestFunction]) {
    for &f in fs {
        let law = laws[&f];
        assert!(
            matches!(law, Law::Constant { .. }),
            "({d}) {f} {s}: expected a bounded non-convergent error, got {law} (k = {:.3})",
            law.order()
        );
    }
}

/// Relative difference of the measured constant from the paper's, checking the law name too.
fn against_paper(laws: &Laws, d: Domain, f: TestFunction, s: Scheme) -> f64 {
    let ours = laws[&f];
    let theirs = paper_entry(table_of(d), d, f, s);
    assert_eq!(
        ours.law_name(),
        theirs.law,
        "({d}) {f} {s}: law {ours} vs paper {}",
        theirs.law
    );
    (ours.constant() - theirs.constant).abs() / theirs.constant
}

// ---------------------------------------------------------------------------------------------
// Table 5.1, domain (a).

#[test]
fn table_5_1_classic_pattern() {
    let d = Domain::ThreeDirectional;
    for s in [Scheme::Desbrun, Scheme::Meyer] {
        assert_order(&classic_laws(d, s), d, s, 1.8, 2.2);
    }
    let mayer = classic_laws(d, Scheme::Mayer);
    assert_bounded(&mayer, d, Scheme::Mayer, &TestFunction::ALL);
    // The paper's text quotes Δ²'s F1 errors 0.36362 … 0.36355 on (a).
    let a = mayer[&TestFunction::F1].constant();
    assert!((a - 0.3636).abs() / 0.3636 < 0.01, "Mayer F1 asymptote {a}");
}

#[test]
fn xu_table_5_1_pattern() {
    let d = Domain::ThreeDirectional;
    for s in [
        Scheme::AveragedGradient,
        Scheme::LoopGradient,
        Scheme::Direct,
        Scheme::Fitting,
    ] {
        assert_order(&xu_laws(d, s), d, s, 1.8, 2.2);
    }
}

// ---------------------------------------------------------------------------------------------
// Table 5.2, domain (b).

#[test]
fn table_5_2_classic_pattern() {
    let d = Domain::FourDirectional;
    assert_bounded(
        &classic_laws(d, Scheme::Mayer),
        d,
        Scheme::Mayer,
        &TestFunction::ALL,
    );
    assert_bounded(
        &classic_laws(d, Scheme::Desbrun),
        d,
        Scheme::Desbrun,
        &TestFunction::ALL,
    );
    let meyer = classic_laws(d, Scheme::Meyer);
    let f2 = meyer[&TestFunction::F2];
    assert!(
        f2.converges() && (1.8..=2.2).contains(&f2.order()),
        "Meyer F2 on (b): {f2}"
    );
    use TestFunction::*;
    assert_bounded(&meyer, d, Scheme::Meyer, &[F1, F3, F4]);
}

/// The Δ², Δ³, Δ⁴ columns of Table 5.2: the paper's setup (the grid vertex of the four-directional
/// partition, the 361 points) is unambiguous there. Tolerances: 1% for the F1 asymptotes of Δ² and
/// Δ³ (a sphere, no orientation left to choose), 10% for F2 and F3, 25% for Δ⁴'s F1 and every F4
/// entry — the measured differences are printed.
#[test]
fn table_5_2_classic_columns_match_the_paper() {
    use TestFunction::*;
    let d = Domain::FourDirectional;
    let tolerance = |f: TestFunction, s: Scheme| match (f, s) {
        (F1, Scheme::Mayer) | (F1, Scheme::Desbrun) => 0.01,
        (F2 | F3, _) => 0.10,
        _ => 0.25,
    };
    for s in [Scheme::Mayer, Scheme::Desbrun, Scheme::Meyer] {
        let laws = classic_laws(d, s);
        for f in TestFunction::ALL {
            let diff = against_paper(&laws, d, f, s);
            eprintln!("(b) {f} {s}: {} vs paper, {:.1}%", laws[&f], 100.0 * diff);
            assert!(
                diff <= tolerance(f, s),
                "(b) {f} {s}: {} differs from the paper by {:.1}%",
                laws[&f],
                100.0 * diff
            );
        }
    }
}

#[test]
fn xu_table_5_2_pattern() {
    let d = Domain::FourDirectional;
    for s in [
        Scheme::AveragedGradient,
        Scheme::LoopGradient,
        Scheme::Direct,
        Scheme::Fitting,
    ] {
        assert_order(&xu_laws(d, s), d, s, 1.8, 2.2);
    }
}

// ---------------------------------------------------------------------------------------------
// Table 5.3, domain (c).

#[test]
fn table_5_3_classic_pattern() {
    let d = Domain::Unstructured;
    for s in [Scheme::Desbrun, Scheme::Meyer] {
        assert_bounded(&classic_laws(d, s), d, s, &TestFunction::ALL);
    }
    let mayer = classic_laws(d, Scheme::Mayer);
    for f in TestFunction::ALL {
        let law = mayer[&f];
        assert!(
            matches!(law, Law::Growth { .. }) && (-1.2..=-0.8).contains(&law.order()),
            "Mayer {f} on (c) should grow like 1/h: {law} (k = {:.3})",
            law.order()
        );
    }
}

/// Nominal order at least one: the fitted slope is within [`law::ROUNDING`] of 1 or more. F2's
/// steep ridge keeps its slope on (c) pre-asymptotic (0.77 for Δᴰ over the last three sizes).
fn assert_first_order(laws: &Laws, d: Domain, s: Scheme) {
    for f in TestFunction::ALL {
        let law = laws[&f];
        assert!(
            law.converges() && law.order() >= 1.0 - law::ROUNDING,
            "({d}) {f} {s}: expected convergence of order >= 1, got {law} (k = {:.3})",
            law.order()
        );
    }
}

#[test]
fn xu_table_5_3_pattern() {
    let d = Domain::Unstructured;
    for s in [Scheme::Direct, Scheme::Fitting] {
        assert_first_order(&xu_laws(d, s), d, s);
    }
    for s in [Scheme::AveragedGradient, Scheme::LoopGradient] {
        assert_bounded(&xu_laws(d, s), d, s, &TestFunction::ALL);
    }
}

/// `auto` converges on all three domains, at order 2 on (a) and (b). There, on the meshes the law is
/// fitted on, it makes one choice at every point: Δ⁴ on (a), where Theorem 2.1 holds, and Δᴬ on (b),
/// where (4.4) does. A symmetry test that changed its answer with h (as a test of each valence-4
/// centre's own defects did) would mix two operators' constants and bend the fitted order.
#[test]
fn xu_auto_converges_on_every_domain() {
    for (d, chosen) in [
        (Domain::ThreeDirectional, Scheme::Meyer),
        (Domain::FourDirectional, Scheme::AveragedGradient),
    ] {
        let laws = xu_laws(d, Scheme::Auto);
        assert_order(&laws, d, Scheme::Auto, 1.8, 2.2);
        let theirs = match chosen {
            Scheme::Meyer => classic_laws(d, chosen),
            _ => xu_laws(d, chosen),
        };
        for f in TestFunction::ALL {
            let (ours, theirs) = (laws[&f], theirs[&f]);
            assert!(
                (ours.constant() / theirs.constant() - 1.0).abs() < 1e-12,
                "({d}) {f}: auto {ours} is not {chosen}'s {theirs}"
            );
        }
    }
    let d = Domain::Unstructured;
    assert_first_order(&xu_laws(d, Scheme::Auto), d, Scheme::Auto);
}

/// Constants of the paper's seven operators against Tables 5.1–5.3, printed; asserted only to
/// the order of magnitude (a factor 3), since the paper does not state at which h its constants
/// were read and (c) is our own triangulation.
#[test]
fn xu_constants_against_the_paper() {
    for d in Domain::ALL {
        for s in &SCHEMES[..7] {
            let laws = xu_laws(d, *s);
            for f in TestFunction::ALL {
                let ours = laws[&f];
                let theirs = paper_entry(table_of(d), d, f, *s);
                let ratio = ours.constant() / theirs.constant;
                eprintln!(
                    "({d}) {f} {s}: ours {ours} (k = {:.2}), paper {}*{}, ratio {ratio:.2}",
                    ours.order(),
                    sci(theirs.constant),
                    theirs.law
                );
                if d != Domain::Unstructured {
                    assert_eq!(ours.law_name(), theirs.law, "({d}) {f} {s}");
                    assert!(
                        (1.0 / 3.0..=3.0).contains(&ratio),
                        "({d}) {f} {s}: ratio {ratio}"
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Noise (Table 5.4).

/// With 0.1% relative noise at h = 2⁻⁶ every error is of order `0.001·|z|/h²`, the paper's scale
/// (Table 5.4's entries lie between 0.5 and 7.5; ours are 3–8 times larger, asserted within a
/// factor 10); the noisy errors are deterministic for a seed.
#[test]
fn noise_errors_have_the_paper_scale_and_are_reproducible() {
    let setup = DomainSetup::with_steps(Domain::ThreeDirectional, &[NOISE_STEP]).unwrap();
    for f in TestFunction::ALL {
        for s in [Scheme::Mayer, Scheme::Desbrun, Scheme::Meyer] {
            let m = measure(&setup, 0, f, s, NOISE).unwrap();
            let again = measure(&setup, 0, f, s, NOISE).unwrap();
            assert_eq!(m.max_error, again.max_error);
            let paper = paper_entry("5.4", Domain::ThreeDirectional, f, s).constant;
            eprintln!("5.4 {f} {s}: {:.3} (paper {paper:.3})", m.max_error);
            assert!(
                (paper / 10.0..=paper * 10.0).contains(&m.max_error),
                "{f} {s}: noisy error {} vs paper {paper}",
                m.max_error
            );
        }
    }
}

const NOISE: Option<Noise> = Some(Noise {
    fraction: 0.001,
    seed: 7,
});

/// The paper's point of Table 5.4: the operators with larger supports (Δᴬ, Δᴸ) are less sensitive
/// to noise than the one-ring cotangent schemes (asserted where the paper shows it: F1, F2, F4).
#[test]
fn xu_larger_supports_are_less_sensitive_to_noise() {
    let setup = DomainSetup::with_steps(Domain::ThreeDirectional, &[NOISE_STEP]).unwrap();
    for f in [TestFunction::F1, TestFunction::F2, TestFunction::F4] {
        let e = |s: Scheme| {
            measure(&setup, 0, f, s, NOISE)
                .unwrap_or_else(|e| panic!("{s} is needed here: {e}"))
                .max_error
        };
        let one_ring = e(Scheme::Desbrun).min(e(Scheme::Meyer));
        for s in [Scheme::AveragedGradient, Scheme::LoopGradient] {
            assert!(e(s) < one_ring, "{f}: {s} {} vs one-ring {one_ring}", e(s));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The machinery.

#[test]
fn derivatives_match_finite_differences() {
    let e = 1e-5;
    for f in TestFunction::ALL {
        for &(x, y) in &[(0.3, 0.7), (0.55, 0.45), (0.1, 0.9), (0.8, 0.2), (0.5, 0.5)] {
            let d = f.derivatives(x, y);
            assert!((d.f - f.value(x, y)).abs() < 1e-15);
            let fd = |g: &dyn Fn(f64, f64) -> f64, dx: f64, dy: f64| {
                (g(x + dx, y + dy) - g(x - dx, y - dy)) / (2.0 * e)
            };
            let v = |x: f64, y: f64| f.value(x, y);
            let fx = |x: f64, y: f64| f.derivatives(x, y).fx;
            let fy = |x: f64, y: f64| f.derivatives(x, y).fy;
            let checks = [
                ("fx", d.fx, fd(&v, e, 0.0)),
                ("fy", d.fy, fd(&v, 0.0, e)),
                ("fxx", d.fxx, fd(&fx, e, 0.0)),
                ("fxy", d.fxy, fd(&fx, 0.0, e)),
                ("fyx", d.fxy, fd(&fy, e, 0.0)),
                ("fyy", d.fyy, fd(&fy, 0.0, e)),
            ];
            for (name, exact, approx) in checks {
                // Central differences are O(e²) accurate; F2's derivatives reach ~1e3.
                let tol = 1e-6 * (1.0 + exact.abs());
                assert!(
                    (exact - approx).abs() < tol,
                    "{f} {name} at ({x}, {y}): {exact} vs {approx}"
                );
            }
        }
    }
}

#[test]
fn curvature_sum_closed_forms() {
    // F1 is a cap of the sphere of radius 2: κ₁ + κ₂ = −2/2 for the upward normal.
    for &(x, y) in &[(0.5, 0.5), (0.05, 0.95), (0.3, 0.1)] {
        assert!((TestFunction::F1.curvature_sum(x, y) + 1.0).abs() < 1e-14);
    }
    // F2 depends on y − x only: a cylinder over the curve z = tanh(9s), s = y − x, with
    // curvature g''/(1 + g'²)^{3/2} where g'(s) is taken along the unit direction (−1, 1)/√2.
    for &(x, y) in &[(0.4, 0.45), (0.2, 0.3), (0.5, 0.5)] {
        let s: f64 = y - x;
        let t = (9.0 * s).tanh();
        let g1 = 9.0 * (1.0 - t * t) * 2f64.sqrt();
        let g2 = -162.0 * t * (1.0 - t * t) * 2.0;
        let k = g2 / (1.0 + g1 * g1).powf(1.5);
        assert!((TestFunction::F2.curvature_sum(x, y) - k).abs() < 1e-10 * (1.0 + k.abs()));
    }
    // F4 at its peak: both principal curvatures are F_xx = −2c, c = 81/16.
    assert!((TestFunction::F4.curvature_sum(0.5, 0.5) + 4.0 * 81.0 / 16.0).abs() < 1e-12);
}

fn ring_offsets(p: &Patch) -> Vec<[f64; 2]> {
    p.topology()
        .one_ring(p.centre())
        .iter()
        .map(|&j| p.offsets()[j as usize])
        .collect()
}

fn same_set(mut a: Vec<[f64; 2]>, mut b: Vec<[f64; 2]>) -> bool {
    let key = |v: &[f64; 2]| (v[0].to_bits(), v[1].to_bits());
    a.sort_by_key(key);
    b.sort_by_key(key);
    a == b
}

#[test]
fn structured_patches_have_the_claimed_neighbours() {
    let a = Patch::three_directional(3);
    assert_eq!(a.centre_valence(), 6);
    assert!(same_set(
        ring_offsets(&a),
        vec![
            [1., 0.],
            [-1., 0.],
            [0., 1.],
            [0., -1.],
            [1., 1.],
            [-1., -1.]
        ]
    ));
    // Theorem 2.1's condition q_j = q_{j−} + q_{j+} − q_i (q_i = 0), in the ring's CCW order.
    let r = ring_offsets(&a);
    for k in 0..6 {
        let (prev, next) = (r[(k + 5) % 6], r[(k + 1) % 6]);
        assert_eq!(r[k], [prev[0] + next[0], prev[1] + next[1]]);
    }
    let b = Patch::four_directional(3);
    assert_eq!(b.centre_valence(), 8);
    assert!(same_set(
        ring_offsets(&b),
        vec![
            [1., 0.],
            [-1., 0.],
            [0., 1.],
            [0., -1.],
            [0.5, 0.5],
            [-0.5, 0.5],
            [0.5, -0.5],
            [-0.5, -0.5]
        ]
    ));
    // The symmetry (4.4): q_{k+m} = −q_k.
    let r = ring_offsets(&b);
    for k in 0..4 {
        assert_eq!(r[k + 4], [-r[k][0], -r[k][1]]);
    }
    // Consistently counter-clockwise, and the vertices two rings out are interior.
    for p in [&a, &b] {
        let o = p.offsets();
        for t in p.faces() {
            let [u, v, w] = t.map(|i| o[i as usize]);
            assert!((v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]) > 0.0);
        }
        let mut scratch = vec![false; o.len()];
        let mut near = Vec::new();
        p.topology().k_ring(p.centre(), 2, &mut scratch, &mut near);
        assert!(near.iter().all(|&v| !p.topology().is_boundary(v as usize)));
    }
}

#[test]
fn unstructured_domain_is_valid_and_refines_by_halving() {
    let mesh = unstructured_mesh();
    mesh.check_geometry().unwrap();
    let topology = Topology::new(&mesh).unwrap();
    assert_eq!(topology.boundary_loops().len(), 1);
    for t in mesh.faces() {
        let [u, v, w] = t.map(|i| mesh.positions()[i as usize]);
        let area2 = (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]);
        assert!(area2 > 1e-3, "face {t:?} is nearly degenerate or clockwise");
    }
    let h0 = unstructured_h0();
    assert_eq!(h0, longest_edge(&mesh));
    assert!(
        (h0 - 0.3354).abs() < 0.01,
        "h0 = {h0}, the paper's is 0.3354"
    );
    let vertices = unstructured_evaluation_vertices(&mesh, &topology);
    assert_eq!(vertices.len(), 16);
    let valences: Vec<usize> = vertices.iter().map(|&v| topology.valence(v)).collect();
    assert!(
        valences.contains(&4),
        "a valence-4 centre, as in the paper: {valences:?}"
    );
    assert!(valences.iter().any(|&v| v != 6));
    for &v in &vertices {
        let p = mesh.positions()[v];
        assert!((0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1]));
    }
    // Midpoint subdivision: a coarse vertex's ring at level l + 1 is its level-l ring, halved.
    let steps: Vec<f64> = (0..4).map(|l| h0 / f64::powi(2.0, l)).collect();
    let setup = DomainSetup::with_steps(Domain::Unstructured, &steps).unwrap();
    for (k, &valence) in valences.iter().enumerate() {
        let coarse = ring_offsets(&setup.levels()[1].samples[k].patch);
        for l in 2..4 {
            let sample = &setup.levels()[l].samples[k];
            assert_eq!(sample.patch.centre_valence(), valence);
            let scale = f64::powi(2.0, 1 - l as i32);
            let expect: Vec<[f64; 2]> = coarse
                .iter()
                .map(|o| [o[0] * scale, o[1] * scale])
                .collect();
            let got = ring_offsets(&sample.patch);
            for (e, g) in expect.iter().zip(&got) {
                assert!((e[0] - g[0]).abs() < 1e-15 && (e[1] - g[1]).abs() < 1e-15);
            }
        }
    }
    assert!(DomainSetup::with_steps(Domain::Unstructured, &[h0 / 3.0]).is_err());
}

#[test]
fn fitting_leaves_out_valence_3_and_4_only() {
    assert!(!is_measured(Scheme::Fitting, 4));
    assert!(!is_measured(Scheme::Fitting, 3));
    assert!(is_measured(Scheme::Fitting, 5));
    assert!(is_measured(Scheme::Fitting2Ring, 4));
    assert!(is_measured(Scheme::Auto, 4));
    let setup = DomainSetup::with_steps(Domain::Unstructured, &[unstructured_h0() / 2.0]).unwrap();
    let m = measure(&setup, 0, TestFunction::F1, Scheme::Meyer, None).unwrap();
    assert_eq!(m.points, 16);
}

#[test]
fn law_fitting_recovers_synthetic_laws() {
    let h: Vec<f64> = (3..10).map(|k| 0.5f64.powi(k)).collect();
    // C·h² with a higher-order term that the tail must see through.
    let e: Vec<f64> = h.iter().map(|h| 0.123 * h * h * (1.0 + 3.0 * h)).collect();
    let law = fit_law(&h, &e).unwrap();
    assert!(matches!(law, Law::Power { .. }));
    assert!((law.order() - 2.0).abs() < 0.05);
    assert!((law.constant() - 0.123).abs() / 0.123 < 0.02);
    assert_eq!(law.law_name(), "h^2");
    // C·h.
    let e: Vec<f64> = h.iter().map(|h| 8.99 * h).collect();
    let law = fit_law(&h, &e).unwrap();
    assert_eq!(law.to_string(), "8.99e+0*h");
    // A constant approached from above.
    let e: Vec<f64> = h.iter().map(|h| 0.36355 + 0.5 * h * h).collect();
    let law = fit_law(&h, &e).unwrap();
    assert!(matches!(law, Law::Constant { .. }), "{law}");
    assert!((law.constant() - 0.36355).abs() < 1e-4);
    assert_eq!(law.to_string(), "3.64e-1");
    // Growth like 1/h.
    let e: Vec<f64> = h.iter().map(|h| 1.01 / h).collect();
    let law = fit_law(&h, &e).unwrap();
    assert!(matches!(law, Law::Growth { .. }));
    assert_eq!(law.to_string(), "1.01e+0*h^-1");
    // A non-integer order is reported as fitted.
    let e: Vec<f64> = h.iter().map(|h| h.powf(1.5)).collect();
    let law = fit_law(&h, &e).unwrap();
    assert!((law.order() - 1.5).abs() < 1e-12);
    // Order of the input does not matter.
    let (mut hr, mut er) = (h.clone(), e.clone());
    hr.reverse();
    er.reverse();
    assert_eq!(fit_law(&hr, &er).unwrap(), law);
    // Bad input is a typed error.
    assert!(fit_law(&h, &e[1..]).is_err());
    assert!(fit_law(&h[..1], &e[..1]).is_err());
    let mut z = e.clone();
    z[6] = 0.0;
    assert!(fit_law(&h, &z).is_err());
    z[6] = f64::NAN;
    assert!(fit_law(&h, &z).is_err());
    assert_eq!(sci(434.0), "4.34e+2");
    assert_eq!(sci(0.0123), "1.23e-2");
}

#[test]
fn names_round_trip_and_bad_names_are_errors() {
    for d in Domain::ALL {
        assert_eq!(Domain::from_name(d.name()).unwrap(), d);
    }
    for f in TestFunction::ALL {
        assert_eq!(TestFunction::from_name(f.name()).unwrap(), f);
    }
    assert!(Domain::from_name("d").is_err());
    assert!(TestFunction::from_name("F5").is_err());
    assert!(DomainSetup::with_steps(Domain::ThreeDirectional, &[]).is_err());
    assert!(DomainSetup::with_steps(Domain::ThreeDirectional, &[-0.1]).is_err());
    let setup = DomainSetup::with_steps(Domain::ThreeDirectional, &[0.125]).unwrap();
    assert!(measure(&setup, 1, TestFunction::F1, Scheme::Mayer, None).is_err());
    let bad = Some(Noise {
        fraction: f64::NAN,
        seed: 0,
    });
    assert!(measure(&setup, 0, TestFunction::F1, Scheme::Mayer, bad).is_err());
}
