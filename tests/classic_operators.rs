//! The classic schemes (umbrella Δ¹ family, Polthier, Mayer Δ², Desbrun Δ³, Meyer Δ⁴) over the
//! catalogue: identities every Laplacian must satisfy, the scaling law each one's formula implies,
//! and Δ⁴ against an independent per-face assembly written here from the formula (libigl's
//! `cotmatrix` and `massmatrix(VORONOI)`).

#![allow(clippy::type_complexity)]

mod common;

use beltrami::geometry::{dot, sub};
use beltrami::{assemble, shapes, Operator, Scheme, Topology, TriMesh, VertexStatus};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Every classic scheme, with the power `p` such that scaling the mesh by `s` scales the operator by
/// `s^p`. Normalised umbrellas divide weights by their sum, and cotangents are angles: both are
/// unit-free, so `p = 0` (Polthier's unnormalised cotangents too). Mayer's length ratio is unit-free
/// over an area, and Desbrun's and Meyer's cotangents are over an area: `p = −2`.
const SCHEMES: [(Scheme, i32); 9] = [
    (Scheme::UmbrellaUniform, 0),
    (Scheme::UmbrellaArea, 0),
    (Scheme::UmbrellaEdge { alpha: -1.0 }, 0),
    (Scheme::UmbrellaEdge { alpha: 2.0 }, 0),
    (Scheme::UmbrellaCot, 0),
    (Scheme::Polthier, 0),
    (Scheme::Mayer, -2),
    (Scheme::Desbrun, -2),
    (Scheme::Meyer, -2),
];

fn op(mesh: &TriMesh, scheme: Scheme) -> Operator {
    let t = Topology::new(mesh).unwrap();
    assemble(mesh, &t, scheme).unwrap()
}

/// Largest absolute entry of row `i` (0 for an empty row).
fn row_max(o: &Operator, i: usize) -> f64 {
    o.matrix().row(i).1.iter().fold(0.0, |m, v| m.max(v.abs()))
}

#[test]
fn rows_sum_to_zero_and_invalid_rows_are_empty() {
    for case in common::catalogue() {
        for (scheme, _) in SCHEMES {
            let o = op(&case.mesh, scheme);
            let ones = vec![1.0; case.mesh.vertex_count()];
            let l1 = o.apply(&ones).unwrap();
            for (i, &v) in l1.iter().enumerate() {
                let (cols, vals) = o.matrix().row(i);
                if o.is_valid(i) {
                    let abs: f64 = vals.iter().map(|v| v.abs()).sum();
                    assert!(abs > 0.0, "{} {scheme} v{i}: valid but empty", case.name);
                    assert!(
                        v.abs() <= 1e-12 * abs,
                        "{} {scheme} v{i}: L·1 = {v:e}",
                        case.name
                    );
                } else {
                    assert!(
                        vals.iter().all(|&x| x == 0.0),
                        "{} {scheme} v{i}: invalid row {:?} holds values",
                        case.name,
                        o.status()[i]
                    );
                    assert!(cols.len() == vals.len());
                }
            }
        }
    }
}

#[test]
fn boundary_rows_are_zero_and_flagged_boundary() {
    for case in common::catalogue().into_iter().filter(|c| !c.closed) {
        let t = case.topology();
        for (scheme, _) in SCHEMES {
            let o = op(&case.mesh, scheme);
            for i in 0..case.mesh.vertex_count() {
                if t.is_boundary(i) {
                    assert_eq!(o.status()[i], VertexStatus::Boundary, "{} v{i}", case.name);
                    assert_eq!(row_max(&o, i), 0.0, "{} {scheme} v{i}", case.name);
                } else {
                    assert!(o.is_valid(i), "{} {scheme} interior v{i}", case.name);
                }
            }
        }
    }
}

/// Linear precision on planar meshes. For a planar interior vertex, `Σ_j (cot α_ij + cot β_ij)
/// (p_j − p_i) = −2 ∇_{p_i} 𝒜 = 0` (moving `p_i` in the plane does not change the fan's area), so
/// every scheme whose weights are cotangents times a per-vertex factor is exact on linear functions:
/// Desbrun, Meyer, Polthier, and the normalised cotangent umbrella. The other normalised Δ¹
/// (uniform, area, edge-length) weights are not the cotangent ones, so on an irregular planar mesh
/// `Σ w_ij (p_j − p_i) ≠ 0`; Mayer's weights are not either. Those are checked to fail below, so the
/// claim is tested both ways.
#[test]
fn cotangent_schemes_reproduce_linear_functions_on_planar_meshes() {
    let exact = [
        Scheme::Desbrun,
        Scheme::Meyer,
        Scheme::Polthier,
        Scheme::UmbrellaCot,
    ];
    for case in common::catalogue().into_iter().filter(|c| c.planar) {
        let f: Vec<f64> = case
            .mesh
            .positions()
            .iter()
            .map(|p| 2.0 * p[0] - 3.0 * p[1] + 0.7)
            .collect();
        let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for scheme in exact {
            let o = op(&case.mesh, scheme);
            let lf = o.apply(&f).unwrap();
            for (i, v) in lf.iter().enumerate() {
                assert!(
                    v.abs() <= 1e-12 * row_max(&o, i) * fmax.max(1.0) * 10.0,
                    "{} {scheme} v{i}: L·f = {v:e}",
                    case.name
                );
            }
        }
    }
    let irregular = shapes::jittered_grid(8, 8, 0.3, 11);
    let f: Vec<f64> = irregular.positions().iter().map(|p| p[0]).collect();
    for scheme in [
        Scheme::UmbrellaUniform,
        Scheme::UmbrellaArea,
        Scheme::UmbrellaEdge { alpha: -1.0 },
        Scheme::UmbrellaEdge { alpha: 2.0 },
        Scheme::Mayer,
    ] {
        let lf = op(&irregular, scheme).apply(&f).unwrap();
        let worst = lf.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            worst > 1e-3,
            "{scheme} unexpectedly linear-exact ({worst:e})"
        );
    }
}

/// Compares two operators entry by entry, relative to each row's largest entry.
fn assert_same(a: &Operator, b: &Operator, factor: f64, tol: f64, what: &str) {
    assert_eq!(a.status(), b.status(), "{what}: statuses differ");
    for i in 0..a.status().len() {
        let (ca, va) = a.matrix().row(i);
        let (cb, vb) = b.matrix().row(i);
        assert_eq!(ca, cb, "{what} v{i}: pattern differs");
        let scale = row_max(a, i);
        for k in 0..va.len() {
            let d = (va[k] - vb[k] * factor).abs();
            assert!(
                d <= tol * scale,
                "{what} v{i} col {}: {:e} vs {:e}",
                ca[k],
                va[k],
                vb[k] * factor
            );
        }
    }
}

#[test]
fn operators_are_invariant_under_rigid_motions() {
    let axis = {
        let a: [f64; 3] = [0.3, -0.5, 0.8];
        let l = dot(a, a).sqrt();
        a.map(|x| x / l)
    };
    for case in common::catalogue() {
        let moved = common::rigid_motion(&case.mesh, axis, 1.1, [3.0, -7.0, 0.25]);
        // The sliver's cotangents (~1e10) come from differences of nearly equal numbers, which
        // a rotation perturbs by rounding: the relative tolerance is wider there.
        let tol = if case.name == "sliver" { 1e-4 } else { 1e-10 };
        for (scheme, _) in SCHEMES {
            assert_same(
                &op(&case.mesh, scheme),
                &op(&moved, scheme),
                1.0,
                tol,
                &format!("{} {scheme}", case.name),
            );
        }
    }
}

#[test]
fn scaling_the_mesh_scales_each_operator_by_its_power() {
    for case in common::catalogue() {
        if case.name == "sliver" {
            continue; // rounding of 1e±8 × coordinates moves the sliver's cotangents (see above)
        }
        for s in [1e8, 1e-8] {
            let big = common::scaled(&case.mesh, s);
            for (scheme, p) in SCHEMES {
                // L(s·M) = s^p L(M), so L(M) = s^−p L(s·M).
                assert_same(
                    &op(&case.mesh, scheme),
                    &op(&big, scheme),
                    s.powi(-p),
                    1e-10,
                    &format!("{} {scheme} s={s:e}", case.name),
                );
            }
        }
    }
}

#[test]
fn polthier_is_symmetric() {
    for case in common::catalogue() {
        let o = op(&case.mesh, Scheme::Polthier);
        for i in 0..case.mesh.vertex_count() {
            let (cols, vals) = o.matrix().row(i);
            for (&j, &v) in cols.iter().zip(vals) {
                let j = j as usize;
                if o.is_valid(j) {
                    // Exact: both corners of a shared angle compute it from the same products
                    // (see `fan_face`), so L is symmetric bit for bit, sliver included.
                    let w = o.matrix().get(j, i);
                    assert!(
                        v == w,
                        "{} L[{i}][{j}] = {v:e}, L[{j}][{i}] = {w:e}",
                        case.name
                    );
                }
            }
        }
    }
}

/// `xᵀ L x = −∫ |∇x_h|²` for the piecewise-linear interpolant `x_h` (Polthier's operator is minus
/// the P1 stiffness matrix), hence ≤ 0. Checked against the Dirichlet energy computed per face
/// from gradients of the hat functions, for random `x` that vanish where rows are zero.
#[test]
fn polthier_is_negative_semi_definite_and_equals_minus_the_dirichlet_energy() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for case in common::catalogue() {
        let o = op(&case.mesh, Scheme::Polthier);
        let pos = case.mesh.positions();
        for _ in 0..5 {
            let x: Vec<f64> = (0..pos.len())
                .map(|i| {
                    if o.is_valid(i) {
                        rng.gen_range(-1.0..1.0)
                    } else {
                        0.0
                    }
                })
                .collect();
            let lx = o.apply(&x).unwrap();
            let quad: f64 = x.iter().zip(&lx).map(|(a, b)| a * b).sum();
            let mut energy = 0.0;
            for &[a, b, c] in case.mesh.faces() {
                let (pa, pb, pc) = (pos[a as usize], pos[b as usize], pos[c as usize]);
                // ∇x_h = Σ_k x_k (n × e_k)/(2A), e_k the edge opposite corner k; n × · is a rotation in
                // the face's plane, so A·|∇x_h|² = |Σ_k x_k e_k|² / (4A). No Gram determinant: it
                // would cancel catastrophically on the sliver.
                let (xa, xb, xc) = (x[a as usize], x[b as usize], x[c as usize]);
                let (ea, eb, ec) = (sub(pc, pb), sub(pa, pc), sub(pb, pa));
                let g = [0, 1, 2].map(|k| xa * ea[k] + xb * eb[k] + xc * ec[k]);
                let n = beltrami::geometry::cross(ec, sub(pc, pa));
                let area = 0.5 * dot(n, n).sqrt();
                energy += dot(g, g) / (4.0 * area);
            }
            assert!(quad <= 1e-12 * energy, "{}: xᵀLx = {quad:e} > 0", case.name);
            // The sliver's cotangents carry a relative rounding of ε/1e-10 ≈ 1e-6.
            let tol = if case.name == "sliver" { 1e-5 } else { 1e-9 };
            assert!(
                (quad + energy).abs() <= tol * energy.max(1e-300),
                "{}: xᵀLx = {quad:e}, −energy = {:e}",
                case.name,
                -energy
            );
        }
    }
}

#[test]
fn near_degenerate_mesh_gives_finite_rows_or_flags() {
    for relative in [1e-10, 1e-13, 1e-16] {
        let mesh = common::near_degenerate(relative);
        for (scheme, _) in SCHEMES {
            let o = op(&mesh, scheme);
            assert!(
                o.matrix().values().iter().all(|v| v.is_finite()),
                "{scheme} at {relative:e}: non-finite entry"
            );
            for i in 0..mesh.vertex_count() {
                if !o.is_valid(i) {
                    assert_eq!(row_max(&o, i), 0.0);
                }
            }
            let hn = o.apply_vec3(mesh.positions()).unwrap();
            assert!(hn.iter().flatten().all(|v| v.is_finite()));
            if relative < 1e-14 {
                // Below the degeneracy threshold the sliver's corners are flagged.
                let [a, b, m] = mesh.faces()[common::SLIVER_FACE];
                for v in [a, b, m] {
                    assert_eq!(o.status()[v as usize], VertexStatus::Degenerate, "{scheme}");
                }
            }
        }
    }
}

#[test]
fn umbrella_weights_follow_their_formulas() {
    // Uniform: 1/n. Edge: ‖p_j − p_i‖^α normalised, checked on an irregular vertex.
    for valence in 3..=10 {
        let o = op(&shapes::fan(valence, 0.3), Scheme::UmbrellaUniform);
        let (cols, vals) = o.matrix().row(0);
        assert_eq!(cols.len(), valence + 1);
        for (&c, &v) in cols.iter().zip(vals) {
            let expected = if c == 0 { -1.0 } else { 1.0 / valence as f64 };
            assert!((v - expected).abs() < 1e-15);
        }
    }
    let mesh = shapes::jittered_grid(6, 6, 0.3, 2);
    let t = Topology::new(&mesh).unwrap();
    let i = 3 * 7 + 3;
    assert!(!t.is_boundary(i));
    for alpha in [-1.0, 2.0, 0.5] {
        let o = op(&mesh, Scheme::UmbrellaEdge { alpha });
        let p = mesh.positions();
        let w: Vec<f64> = t
            .one_ring(i)
            .iter()
            .map(|&j| dot(sub(p[j as usize], p[i]), sub(p[j as usize], p[i])).powf(alpha / 2.0))
            .collect();
        let total: f64 = w.iter().sum();
        for (k, &j) in t.one_ring(i).iter().enumerate() {
            let got = o.matrix().get(i, j as usize);
            assert!((got - w[k] / total).abs() < 1e-14, "α={alpha} j={j}");
        }
    }
}

/// libigl's construction, written from the formulas: per face, cotangents from edge lengths by the
/// law of cosines, `C_ij += ½ cot θ_k` for the corner `k` opposite edge `ij`, and the Voronoi/mixed
/// mass per corner (half the area at an obtuse corner, a quarter at the others of an obtuse face,
/// `(|e₁|² cot θ₁ + |e₂|² cot θ₂)/8` otherwise). Returns dense `C` (as rows of (col, val)) and `M`.
fn libigl_style(mesh: &TriMesh) -> (Vec<Vec<(usize, f64)>>, Vec<f64>, usize) {
    let n = mesh.vertex_count();
    let pos = mesh.positions();
    let mut c: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    let mut m = vec![0.0; n];
    let mut obtuse = 0;
    for &f in mesh.faces() {
        let v = f.map(|x| x as usize);
        // l2[k] = squared length of the edge opposite corner k.
        let l2 = [0, 1, 2].map(|k| {
            let d = sub(pos[v[(k + 1) % 3]], pos[v[(k + 2) % 3]]);
            dot(d, d)
        });
        let l = l2.map(f64::sqrt);
        let s = 0.5 * (l[0] + l[1] + l[2]);
        let area = (s * (s - l[0]) * (s - l[1]) * (s - l[2])).max(0.0).sqrt();
        let cot = [0, 1, 2].map(|k| (l2[(k + 1) % 3] + l2[(k + 2) % 3] - l2[k]) / (4.0 * area));
        for k in 0..3 {
            let (a, b) = (v[(k + 1) % 3], v[(k + 2) % 3]);
            let w = 0.5 * cot[k];
            c[a].push((b, w));
            c[b].push((a, w));
            c[a].push((a, -w));
            c[b].push((b, -w));
        }
        let obtuse_at = (0..3).find(|&k| l2[k] > l2[(k + 1) % 3] + l2[(k + 2) % 3]);
        match obtuse_at {
            Some(k) => {
                obtuse += 1;
                for q in 0..3 {
                    m[v[q]] += if q == k { 0.5 * area } else { 0.25 * area };
                }
            }
            None => {
                for q in 0..3 {
                    let (a, b) = ((q + 1) % 3, (q + 2) % 3);
                    // Edge q–a is opposite corner b and edge q–b opposite corner a.
                    m[v[q]] += (l2[b] * cot[b] + l2[a] * cot[a]) / 8.0;
                }
            }
        }
    }
    (c, m, obtuse)
}

#[test]
fn meyer_equals_inverse_voronoi_mass_times_cotmatrix_assembled_per_face() {
    for mesh in [
        shapes::jittered_torus(1.0, 0.4, 40, 20, 0.35, 9),
        shapes::icosphere(1.0, 3),
    ] {
        let (c, m, obtuse) = libigl_style(&mesh);
        let o = op(&mesh, Scheme::Meyer);
        let d = op(&mesh, Scheme::Desbrun);
        let pth = op(&mesh, Scheme::Polthier);
        let bary: Vec<f64> = {
            let mut a = vec![0.0; mesh.vertex_count()];
            for (f, tri) in mesh.faces().iter().enumerate() {
                for &v in tri {
                    a[v as usize] += mesh.face_area(f) / 3.0;
                }
            }
            a
        };
        if mesh.vertex_count() > 700 {
            assert!(
                obtuse > 50,
                "the irregular mesh should exercise the obtuse branch"
            );
        }
        for i in 0..mesh.vertex_count() {
            let mut dense = std::collections::BTreeMap::new();
            for &(j, w) in &c[i] {
                *dense.entry(j).or_insert(0.0) += w;
            }
            for (which, o, mass) in [
                ("meyer", &o, m[i]),
                ("desbrun", &d, bary[i]),
                ("polthier", &pth, 1.0),
            ] {
                let (cols, _) = o.matrix().row(i);
                assert_eq!(cols.len(), dense.len(), "{which} v{i}");
                let scale = row_max(o, i);
                for (&j, &w) in &dense {
                    let got = o.matrix().get(i, j);
                    assert!(
                        (got - w / mass).abs() <= 1e-10 * scale,
                        "{which} L[{i}][{j}] = {got:e}, expected {:e}",
                        w / mass
                    );
                }
            }
        }
    }
}
