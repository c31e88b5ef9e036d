//! Stiffness and mass apart: the identities of every `(C, M)` pair, the robust (tufted cover) and
//! intrinsic Delaunay Laplacians on non-manifold and obtuse meshes, the Galerkin mass against closed
//! forms, the per-face gradient and divergence (`D·G = C`), and the heat method's geodesic distance.
//! (The side-by-side equality with robust_laplacian and libigl is `scripts/compare-robust-laplacian`.)

use beltrami::flow::SparseSolver;
use beltrami::operator::cotan_pair::{cotan_pair, cotan_stiffness, mass_matrix};
use beltrami::operator::face_gradient::{face_areas, face_divergence, face_gradient};
use beltrami::operator::intrinsic_delaunay::intrinsic_delaunay;
use beltrami::operator::robust::{robust_laplacian, DEFAULT_MOLLIFY_FACTOR};
use beltrami::operator::{assemble_pair, assemble_with_pair, MassKind, MassMatrix};
use beltrami::{assemble, shapes, Scheme, SparseMatrix, Topology, TriMesh, VertexStatus};
use rand::{Rng, SeedableRng};

fn dense(m: &SparseMatrix) -> Vec<Vec<f64>> {
    let mut d = vec![vec![0.0; m.ncols()]; m.nrows()];
    for r in 0..m.nrows() {
        let (c, v) = m.row(r);
        for (&c, &v) in c.iter().zip(v) {
            d[r][c as usize] += v;
        }
    }
    d
}

fn max_abs(m: &SparseMatrix) -> f64 {
    m.values().iter().fold(0.0, |a, v| a.max(v.abs()))
}

/// max |a − b| over all entries, over max |b|.
fn relative_difference(a: &SparseMatrix, b: &SparseMatrix) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let mut worst: f64 = 0.0;
    for r in 0..a.nrows() {
        let (ca, va) = a.row(r);
        let (cb, vb) = b.row(r);
        let mut row = std::collections::BTreeMap::new();
        for (&c, &v) in ca.iter().zip(va) {
            *row.entry(c).or_insert(0.0) += v;
        }
        for (&c, &v) in cb.iter().zip(vb) {
            *row.entry(c).or_insert(0.0) -= v;
        }
        worst = row.values().fold(worst, |w: f64, d: &f64| w.max(d.abs()));
    }
    worst / max_abs(b)
}

/// C symmetric, `C·1 = 0` and `xᵀCx ≤ 0` for random x, all to rounding.
fn check_stiffness(name: &str, c: &SparseMatrix) {
    let scale = max_abs(c);
    for r in 0..c.nrows() {
        let (cols, vals) = c.row(r);
        let sum: f64 = vals.iter().sum();
        assert!(
            sum.abs() <= 1e-12 * scale * cols.len().max(1) as f64,
            "{name}: row {r} sums to {sum}"
        );
        for (&k, &v) in cols.iter().zip(vals) {
            let w = c.get(k as usize, r);
            assert!(
                (v - w).abs() <= 1e-14 * scale,
                "{name}: C[{r},{k}] = {v} but C[{k},{r}] = {w}"
            );
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..8 {
        let x: Vec<f64> = (0..c.ncols()).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let cx = c.apply(&x).unwrap();
        let q: f64 = x.iter().zip(&cx).map(|(a, b)| a * b).sum();
        assert!(
            q <= 1e-10 * scale * x.len() as f64,
            "{name}: xᵀCx = {q} > 0"
        );
    }
}

fn total_area(mesh: &TriMesh) -> f64 {
    face_areas(mesh).iter().sum()
}

fn open_grid() -> TriMesh {
    shapes::jittered_grid(12, 9, 0.25, 5)
}

fn pair_meshes() -> Vec<(&'static str, TriMesh)> {
    vec![
        ("icosphere", shapes::icosphere(1.0, 3)),
        (
            "jittered torus",
            shapes::jittered_torus(1.0, 0.4, 24, 12, 0.3, 2),
        ),
        ("jittered grid", open_grid()),
    ]
}

#[test]
fn cotan_pairs_are_symmetric_negative_semidefinite_and_masses_sum_to_the_area() {
    for (name, mesh) in pair_meshes() {
        let c = cotan_stiffness(&mesh).unwrap();
        check_stiffness(name, &c);
        let area = total_area(&mesh);
        for kind in MassKind::ALL {
            let m = mass_matrix(&mesh, kind);
            assert!(
                (m.total() - area).abs() < 1e-12 * area,
                "{name} {kind}: {} vs {area}",
                m.total()
            );
        }
    }
}

/// At every valid row, `M⁻¹C` is the scheme's own Δ; the pair covers boundary rows too.
#[test]
fn the_pair_reproduces_each_cotangent_scheme_at_valid_rows() {
    for (name, mesh) in pair_meshes() {
        let topology = Topology::new(&mesh).unwrap();
        for scheme in [
            Scheme::UmbrellaCot,
            Scheme::Polthier,
            Scheme::Desbrun,
            Scheme::Meyer,
        ] {
            let op = assemble_with_pair(&mesh, &topology, scheme, None).unwrap();
            let (c, m) = (op.stiffness().unwrap(), op.mass().unwrap());
            let d = m.diagonal().unwrap();
            let scale = max_abs(op.matrix());
            for i in 0..mesh.vertex_count() {
                if !op.is_valid(i) {
                    continue;
                }
                let (cols, vals) = op.matrix().row(i);
                for (&k, &v) in cols.iter().zip(vals) {
                    let ours = c.get(i, k as usize) / d[i];
                    assert!(
                        (ours - v).abs() <= 1e-12 * scale,
                        "{name} {scheme}: row {i} col {k}: {ours} vs {v}"
                    );
                }
            }
        }
    }
}

/// Meshes for the one-ring pair: the pair meshes, the non-manifold soups, and a fan around a raised
/// centre with a needle (an angle of 1e-7 at the centre).
fn one_ring_meshes() -> Vec<(&'static str, TriMesh)> {
    let mut meshes = pair_meshes();
    meshes.extend(synthetic_soups());
    let mut p = vec![[0.0, 0.0, 0.3]];
    for a in [0.0, 1e-7, 120.0, 180.0, 240.0, 300.0] {
        let a = f64::to_radians(a);
        p.push([a.cos(), a.sin(), 0.0]);
    }
    let f = (1..=6u32).map(|k| [0, k, k % 6 + 1]).collect();
    meshes.push(("needle fan", TriMesh::new(p, f).unwrap()));
    meshes
}

/// `(C, M)` over the one-rings (what `assemble_with_pair` uses on a topology) equals the face-list
/// `C` and mass to 1e-12 of the largest entry, `C` is exactly symmetric (no edge there has three
/// faces but one), and `Δ = M⁻¹C` has Δ⁴'s (Δ³'s) statuses and rows to 1e-12 of each row's largest
/// entry.
#[test]
fn the_one_ring_pair_equals_the_face_list_pair_and_gives_the_schemes_rows() {
    for (name, mesh) in one_ring_meshes() {
        let topology = Topology::new(&mesh).unwrap();
        for (scheme, kind) in [
            (Scheme::Meyer, MassKind::Mixed),
            (Scheme::Desbrun, MassKind::Barycentric),
        ] {
            let op = assemble_with_pair(&mesh, &topology, scheme, None).unwrap();
            let c = op.stiffness().unwrap();
            let d = op.mass().unwrap().diagonal().unwrap();
            let rel = relative_difference(c, &cotan_stiffness(&mesh).unwrap());
            assert!(rel <= 1e-12, "{name} {scheme}: C differs by {rel:e}");
            let want = mass_matrix(&mesh, kind);
            let want = want.diagonal().unwrap();
            let top = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (i, (a, b)) in d.iter().zip(want).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-12 * top,
                    "{name} {scheme}: M[{i}] {a} vs {b}"
                );
            }
            if !name.starts_with("three faces") && !name.starts_with("repeated") {
                for r in 0..c.nrows() {
                    for (&k, &v) in c.row(r).0.iter().zip(c.row(r).1) {
                        assert_eq!(v, c.get(k as usize, r), "{name}: C[{r},{k}] not symmetric");
                    }
                }
            }
            check_stiffness(name, c);
            let reference = assemble(&mesh, &topology, scheme).unwrap();
            assert_eq!(op.status(), reference.status(), "{name} {scheme}: statuses");
            // Δ⁴ takes a needle's area from a cross product, libigl from the edge lengths: the two
            // roundings differ by up to the needle's condition, 1/sin(1e-7°) ≈ 6e8 ulps.
            let tolerance = if name == "needle fan" { 1e-8 } else { 1e-12 };
            for i in 0..mesh.vertex_count() {
                let (rc, rv) = reference.matrix().row(i);
                let (oc, ov) = op.matrix().row(i);
                assert_eq!(rc, oc, "{name} {scheme}: row {i}'s columns");
                let scale = rv.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for (k, (a, b)) in ov.iter().zip(rv).enumerate() {
                    assert!(
                        (a - b).abs() <= tolerance * scale,
                        "{name} {scheme}: row {i} entry {k}: {a} vs {b}"
                    );
                }
            }
        }
    }
}

/// The umbrellas' pairs: `C` their unnormalised weights, exactly symmetric and negative
/// semi-definite, `M` the weight sums, and `M⁻¹C` is Δ¹ at its valid rows.
#[test]
fn umbrella_pairs_are_symmetric_and_give_the_umbrella_rows() {
    for (name, mesh) in one_ring_meshes() {
        let topology = Topology::new(&mesh).unwrap();
        for scheme in [
            Scheme::UmbrellaUniform,
            Scheme::UmbrellaArea,
            Scheme::UmbrellaEdge { alpha: -1.0 },
            Scheme::UmbrellaEdge { alpha: 0.5 },
        ] {
            let op = assemble_with_pair(&mesh, &topology, scheme, None).unwrap();
            let c = op.stiffness().unwrap();
            let d = op.mass().unwrap().diagonal().unwrap();
            if !name.starts_with("three faces") && !name.starts_with("repeated") {
                for r in 0..c.nrows() {
                    for (&k, &v) in c.row(r).0.iter().zip(c.row(r).1) {
                        assert_eq!(v, c.get(k as usize, r), "{name} {scheme}: C[{r},{k}]");
                    }
                }
            }
            check_stiffness(name, c);
            let mut valid = 0;
            for i in (0..mesh.vertex_count()).filter(|&i| op.is_valid(i)) {
                valid += 1;
                let (cols, vals) = op.matrix().row(i);
                assert_eq!(cols, c.row(i).0, "{name} {scheme}: row {i}'s columns");
                for (&k, &v) in cols.iter().zip(vals) {
                    let ours = c.get(i, k as usize) / d[i];
                    assert!(
                        (ours - v).abs() <= 1e-14,
                        "{name} {scheme}: row {i} col {k}: {ours} vs {v}"
                    );
                }
            }
            // The soups may have every vertex on the boundary (the strips); the meshes do not.
            assert!(
                valid > 0 || !["icosphere", "jittered torus", "jittered grid"].contains(&name),
                "{name} {scheme}: no valid row"
            );
        }
        assert!(assemble_with_pair(
            &mesh,
            &topology,
            Scheme::UmbrellaUniform,
            Some(MassKind::Mixed)
        )
        .is_err());
    }
}

/// `∫ f g = fᵀ M g` exactly for f, g in the P1 space (here the coordinate functions), on the
/// rectangle [0, w] × [0, h]: ∫x² = h w³/3, ∫xy = w²h²/4, ∫x = w²h/2, ∫1 = wh.
#[test]
fn galerkin_mass_integrates_products_of_hat_functions_exactly() {
    let mesh = shapes::jittered_grid(9, 7, 0.3, 11);
    let (lo, hi) = mesh.bounding_box();
    assert_eq!((lo[0], lo[1], hi[0], hi[1]), (0.0, 0.0, 9.0, 7.0));
    let m = mass_matrix(&mesh, MassKind::Galerkin);
    let x: Vec<f64> = mesh.positions().iter().map(|p| p[0]).collect();
    let y: Vec<f64> = mesh.positions().iter().map(|p| p[1]).collect();
    let one = vec![1.0; x.len()];
    let inner = |a: &[f64], b: &[f64]| -> f64 {
        m.apply(b).unwrap().iter().zip(a).map(|(p, q)| p * q).sum()
    };
    let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-13 * b;
    assert!(close(inner(&x, &x), h * w.powi(3) / 3.0));
    assert!(close(inner(&x, &y), w * w * h * h / 4.0));
    assert!(close(inner(&x, &one), w * w * h / 2.0));
    assert!(close(inner(&one, &one), w * h));
    // One triangle: A/6 on the diagonal, A/12 off it.
    let tri = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.5, 1.5, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let MassMatrix::Full(g) = mass_matrix(&tri, MassKind::Galerkin) else {
        panic!("the Galerkin mass is a full matrix");
    };
    for i in 0..3 {
        for j in 0..3 {
            let expected = if i == j { 1.5 / 6.0 } else { 1.5 / 12.0 };
            assert!((g.get(i, j) - expected).abs() < 1e-15);
        }
    }
}

/// The lumped kinds on one obtuse triangle, against their definitions worked by hand.
#[test]
fn lumped_masses_of_an_obtuse_triangle() {
    // Angle at vertex 2 is obtuse; area 0.5.
    let tri = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.5, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let get = |k| mass_matrix(&tri, k).diagonal().unwrap().to_vec();
    let area = 0.5;
    assert!(get(MassKind::Barycentric)
        .iter()
        .all(|m| (m - area / 3.0).abs() < 1e-15));
    let mixed = get(MassKind::Mixed);
    assert!((mixed[2] - area / 2.0).abs() < 1e-15 && (mixed[0] - area / 4.0).abs() < 1e-15);
    // Voronoi: corner 0 gets (|p0p1|² cot∠2 + |p0p2|² cot∠1)/8; cot∠2 = −3/4, cot∠1 = 2.
    let voronoi = get(MassKind::Voronoi);
    let expected0 = (4.0 * -0.75 + 1.25 * 2.0) / 8.0;
    assert!((voronoi[0] - expected0).abs() < 1e-15, "{voronoi:?}");
    assert!((voronoi.iter().sum::<f64>() - area).abs() < 1e-15);
}

fn synthetic_soups() -> Vec<(&'static str, TriMesh)> {
    let mut cases = Vec::new();
    // Bow-tie: two fans sharing vertex 0.
    let mut p = vec![[0.0, 0.0, 0.0]];
    let mut f = Vec::new();
    for (s, z) in [(1.0, 0.0), (-1.0, 0.3)] {
        let base = p.len() as u32;
        for k in 0..6 {
            let a = std::f64::consts::TAU * k as f64 / 6.0;
            p.push([
                s * (1.0 + 0.5 * a.cos()),
                0.5 * a.sin(),
                z + 0.2 * (2.0 * a).cos(),
            ]);
        }
        for k in 0..6 {
            f.push([0, base + k, base + (k + 1) % 6]);
        }
    }
    cases.push(("bow-tie", TriMesh::new(p, f).unwrap()));
    // Three faces on one edge.
    cases.push((
        "three faces on an edge",
        TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 0.0, 0.3],
                [-0.5, 0.8, 0.6],
                [-0.4, -0.9, 0.5],
            ],
            vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        )
        .unwrap(),
    ));
    // Möbius strip.
    let n = 24;
    let mut p = Vec::new();
    let mut f = Vec::new();
    for i in 0..n {
        let t = std::f64::consts::TAU * i as f64 / n as f64;
        for s in [-0.3, 0.3] {
            let r = 1.0 + s * (t / 2.0).cos();
            p.push([r * t.cos(), r * t.sin(), s * (t / 2.0).sin()]);
        }
    }
    for i in 0..n as u32 {
        let (a, b) = (2 * i, 2 * i + 1);
        let (c, e) = if i + 1 < n as u32 {
            (2 * i + 2, 2 * i + 3)
        } else {
            (1, 0)
        };
        f.push([a, c, b]);
        f.push([b, c, e]);
    }
    cases.push(("Möbius strip", TriMesh::new(p, f).unwrap()));
    // A face repeated with both orientations, and a zero-area face.
    cases.push((
        "repeated face and zero area",
        TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.4, 0.9, 0.0],
                [1.2, 1.0, 0.2],
                [-0.6, 0.8, 0.1],
                [2.0, 0.0, 0.0],
            ],
            vec![[0, 1, 2], [1, 3, 2], [0, 2, 4], [0, 2, 1], [0, 1, 5]],
        )
        .unwrap(),
    ));
    cases
}

/// On any soup, every vertex of a face is usable, C is a symmetric negative semi-definite Laplacian
/// with non-negative edge weights (up to the flip tolerance), and M sums to the (mollified) area.
#[test]
fn robust_takes_any_soup() {
    for (name, mesh) in synthetic_soups().into_iter().chain(pair_meshes()) {
        let (c, m, status) =
            robust_laplacian(&mesh, MassKind::Barycentric, DEFAULT_MOLLIFY_FACTOR).unwrap();
        assert!(
            status.iter().all(|s| *s == VertexStatus::Valid),
            "{name}: {status:?}"
        );
        check_stiffness(name, &c);
        for r in 0..c.nrows() {
            let (cols, vals) = c.row(r);
            for (&k, &v) in cols.iter().zip(vals) {
                assert!(
                    k as usize == r || v >= -1e-6,
                    "{name}: weight C[{r},{k}] = {v}"
                );
            }
        }
        let d = m.diagonal().unwrap();
        assert!(d.iter().all(|&x| x > 0.0), "{name}: a vertex without mass");
        // Mollification lengthens every edge by about δ; a zero-area face then gains an area of
        // order √δ·l, hence the loose bound.
        let area = total_area(&mesh);
        assert!(
            (m.total() - area).abs() < 1e-2 * area,
            "{name}: {} vs {area}",
            m.total()
        );
        let op = assemble_pair(&mesh, Scheme::Robust, MassKind::Barycentric).unwrap();
        assert!(op.status().iter().all(|s| s.is_valid()), "{name}");
    }
    // An unreferenced vertex is isolated, with an empty row.
    let mut p = shapes::icosahedron(1.0).positions().to_vec();
    p.push([5.0, 5.0, 5.0]);
    let mesh = TriMesh::new(p, shapes::icosahedron(1.0).faces().to_vec()).unwrap();
    let (c, m, status) = robust_laplacian(&mesh, MassKind::Barycentric, 1e-5).unwrap();
    assert_eq!(status[12], VertexStatus::Isolated);
    assert!(c.row(12).0.is_empty() && m.diagonal().unwrap()[12] == 0.0);
}

/// A parallelogram lattice cut along its long diagonals: every interior diagonal faces two obtuse
/// angles, so plain cotangent weights are negative there.
fn obtuse_lattice(nx: usize, ny: usize) -> TriMesh {
    let mut p = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            p.push([i as f64 + 0.9 * j as f64, 0.5 * j as f64, 0.0]);
        }
    }
    let id = |i: usize, j: usize| (j * nx + i) as u32;
    let mut f = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(p, f).unwrap()
}

/// Solves the Dirichlet problem C_II u_I = −C_IB u_B (dense, the mesh is small).
fn harmonic(c: &SparseMatrix, boundary: &[bool], u_b: &[f64]) -> Vec<f64> {
    let inner: Vec<usize> = (0..c.nrows()).filter(|&i| !boundary[i]).collect();
    let full = dense(c);
    let a = nalgebra::DMatrix::from_fn(inner.len(), inner.len(), |r, k| full[inner[r]][inner[k]]);
    let rhs = nalgebra::DVector::from_fn(inner.len(), |r, _| {
        -(0..c.ncols())
            .filter(|&k| boundary[k])
            .map(|k| full[inner[r]][k] * u_b[k])
            .sum::<f64>()
    });
    let sol = a
        .lu()
        .solve(&rhs)
        .expect("the Dirichlet problem is regular");
    let mut u = u_b.to_vec();
    for (r, &i) in inner.iter().enumerate() {
        u[i] = sol[r];
    }
    u
}

/// Bobenko–Springborn: non-negative weights on every interior edge, and so the discrete maximum
/// principle, which plain cotangent weights break on the obtuse lattice.
#[test]
fn intrinsic_delaunay_keeps_the_maximum_principle_where_cotan_breaks_it() {
    let mesh = obtuse_lattice(9, 7);
    let topology = Topology::new(&mesh).unwrap();
    let boundary: Vec<bool> = (0..mesh.vertex_count())
        .map(|i| topology.is_boundary(i))
        .collect();
    let plain = cotan_stiffness(&mesh).unwrap();
    let (id, _, status) = intrinsic_delaunay(&mesh, MassKind::Barycentric, 0.0).unwrap();
    assert!(status.iter().all(|s| *s == VertexStatus::Valid));
    check_stiffness("intrinsic-delaunay", &id);
    let mut negative_plain = 0;
    for i in 0..mesh.vertex_count() {
        let (cols, vals) = id.row(i);
        for (&k, &v) in cols.iter().zip(vals) {
            if k as usize != i && !(boundary[i] && boundary[k as usize]) {
                assert!(v >= -1e-6, "intrinsic Delaunay weight C[{i},{k}] = {v}");
            }
        }
        let (cols, vals) = plain.row(i);
        negative_plain += cols
            .iter()
            .zip(vals)
            .filter(|(&k, &v)| k as usize != i && v < -0.1)
            .count();
    }
    assert!(
        negative_plain > 0,
        "the lattice was meant to have negative cotangent weights"
    );
    // Boundary data: 1 at one boundary vertex, 0 elsewhere; the harmonic extension must stay in [0, 1].
    let (mut plain_breaks, mut id_breaks) = (0, 0);
    for b in (0..mesh.vertex_count()).filter(|&i| boundary[i]) {
        let u_b: Vec<f64> = (0..mesh.vertex_count())
            .map(|i| f64::from(u8::from(i == b)))
            .collect();
        let out_of_range = |u: &[f64]| u.iter().any(|&x| !(-1e-12..=1.0 + 1e-12).contains(&x));
        plain_breaks += usize::from(out_of_range(&harmonic(&plain, &boundary, &u_b)));
        id_breaks += usize::from(out_of_range(&harmonic(&id, &boundary, &u_b)));
    }
    assert!(plain_breaks > 0, "plain cotan kept the maximum principle");
    assert_eq!(
        id_breaks, 0,
        "intrinsic Delaunay broke the maximum principle"
    );
}

/// On a closed manifold mesh the tufted cover is two copies of the mesh, so `robust` and
/// `intrinsic-delaunay` agree: to rounding with the same mollification, to its size without.
#[test]
fn intrinsic_delaunay_equals_robust_on_closed_manifold_meshes() {
    for (name, mesh) in [
        (
            "jittered torus",
            shapes::jittered_torus(1.0, 0.4, 30, 14, 0.4, 9),
        ),
        ("icosphere", shapes::icosphere(1.0, 3)),
    ] {
        let (cr, mr, _) = robust_laplacian(&mesh, MassKind::Barycentric, 1e-5).unwrap();
        let (ci, mi, _) = intrinsic_delaunay(&mesh, MassKind::Barycentric, 1e-5).unwrap();
        let e = relative_difference(&ci, &cr);
        assert!(e < 1e-12, "{name}: C differs by {e:e}");
        let em = relative_difference(&mi.to_sparse(), &mr.to_sparse());
        assert!(em < 1e-12, "{name}: M differs by {em:e}");
        let (c0, _, _) = intrinsic_delaunay(&mesh, MassKind::Barycentric, 0.0).unwrap();
        let e0 = relative_difference(&c0, &cr);
        assert!(e0 < 1e-3, "{name}: unmollified C differs by {e0:e}");
        // The jittered torus has obtuse faces: the flips changed something.
        if name == "jittered torus" {
            assert!(relative_difference(&cotan_stiffness(&mesh).unwrap(), &cr) > 1e-3);
        }
    }
}

#[test]
fn intrinsic_delaunay_rejects_non_manifold_edges() {
    let mesh = &synthetic_soups()[1].1;
    assert!(matches!(
        intrinsic_delaunay(mesh, MassKind::Barycentric, 0.0),
        Err(beltrami::Error::NonManifoldEdge { a: 0, b: 1 })
    ));
}

/// `D·G = C` exactly (to rounding), G's rows are the hat gradients (G·x = the face's tangent
/// projector applied to e_x), and D·G on a boundary mesh is still the whole C.
#[test]
fn divergence_of_the_gradient_is_the_cotangent_stiffness() {
    for (name, mesh) in pair_meshes() {
        let g = face_gradient(&mesh);
        let d = face_divergence(&mesh);
        assert_eq!(
            (g.nrows(), g.ncols()),
            (3 * mesh.face_count(), mesh.vertex_count())
        );
        let c = cotan_stiffness(&mesh).unwrap();
        // D·G column by column through dense products (the meshes are small).
        let (dd, gd) = (dense(&d), dense(&g));
        let cd = dense(&c);
        let scale = max_abs(&c);
        let mut worst: f64 = 0.0;
        for i in 0..mesh.vertex_count() {
            let (cols, _) = d.row(i);
            for j in 0..mesh.vertex_count() {
                let v: f64 = cols
                    .iter()
                    .map(|&k| dd[i][k as usize] * gd[k as usize][j])
                    .sum();
                worst = worst.max((v - cd[i][j]).abs());
            }
        }
        assert!(worst <= 1e-12 * scale, "{name}: |D·G − C| = {worst:e}");
        // The gradient of a linear function is its tangential part on every face.
        let x: Vec<f64> = mesh.positions().iter().map(|p| p[0]).collect();
        let gx = g.apply(&x).unwrap();
        for (f, tri) in mesh.faces().iter().enumerate() {
            let p = tri.map(|v| mesh.positions()[v as usize]);
            let n = beltrami::geometry::unit_normal(p[0], p[1], p[2]);
            let expected = [1.0 - n[0] * n[0], -n[0] * n[1], -n[0] * n[2]];
            for a in 0..3 {
                assert!(
                    (gx[3 * f + a] - expected[a]).abs() < 1e-12,
                    "{name}: face {f}"
                );
            }
        }
    }
}

fn csr_arrays(m: &SparseMatrix) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    (
        m.row_offsets().iter().map(|&r| r as usize).collect(),
        m.col_indices().iter().map(|&c| c as usize).collect(),
        m.values().to_vec(),
    )
}

/// The heat method (Crane, Weischedel, Wardetzky 2013) with C, M, G and D: on a level-5
/// icosphere the distance from a vertex is within 1% of the great-circle arc length.
#[test]
fn heat_method_geodesic_distance_on_a_sphere() {
    let mesh = shapes::icosphere(1.0, 5);
    let n = mesh.vertex_count();
    let c = cotan_stiffness(&mesh).unwrap();
    let m = mass_matrix(&mesh, MassKind::Barycentric);
    let mass = m.diagonal().unwrap();
    let h = {
        let p = mesh.positions();
        let (sum, count) = mesh.faces().iter().fold((0.0, 0), |(s, k), f| {
            (
                s + beltrami::geometry::norm(beltrami::geometry::sub(
                    p[f[0] as usize],
                    p[f[1] as usize],
                )),
                k + 1,
            )
        });
        sum / f64::from(count)
    };
    let t = h * h;
    // (M − tC) u = δ_source.
    let source = 0;
    let (offsets, cols, vals) = csr_arrays(&c);
    let heat: Vec<f64> = (0..n)
        .flat_map(|r| (offsets[r]..offsets[r + 1]).map(move |e| (r, e)))
        .map(|(r, e)| {
            if cols[e] == r {
                mass[r] - t * vals[e]
            } else {
                -t * vals[e]
            }
        })
        .collect();
    let mut solver = SparseSolver::new();
    solver.factorize(n, &offsets, &cols, &heat, true).unwrap();
    let mut u = vec![0.0; n];
    u[source] = 1.0;
    solver.solve_in_place(&mut u, 1).unwrap();
    // X = −∇u/|∇u| per face, then the divergence.
    let gu = face_gradient(&mesh).apply(&u).unwrap();
    let x: Vec<f64> = gu
        .chunks_exact(3)
        .flat_map(|g| {
            let len = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            [-g[0] / len, -g[1] / len, -g[2] / len]
        })
        .collect();
    let mut div = face_divergence(&mesh).apply(&x).unwrap();
    // C φ = D X with φ(source) = 0: −C with the source's row and column replaced by the identity.
    let pinned: Vec<f64> = (0..n)
        .flat_map(|r| (offsets[r]..offsets[r + 1]).map(move |e| (r, e)))
        .map(|(r, e)| {
            if r == source || cols[e] == source {
                if r == cols[e] {
                    1.0
                } else {
                    0.0
                }
            } else {
                -vals[e]
            }
        })
        .collect();
    div.iter_mut().for_each(|v| *v = -*v);
    div[source] = 0.0;
    let mut solver = SparseSolver::new();
    solver.factorize(n, &offsets, &cols, &pinned, true).unwrap();
    solver.solve_in_place(&mut div, 1).unwrap();
    let s = mesh.positions()[source];
    let mut worst: f64 = 0.0;
    for (i, p) in mesh.positions().iter().enumerate() {
        let arc = beltrami::geometry::dot(*p, s).clamp(-1.0, 1.0).acos();
        worst = worst.max((div[i] - arc).abs());
    }
    assert!(
        worst < 0.01 * std::f64::consts::PI,
        "max error {worst:e} of the arc length π"
    );
}

fn cgal_meshes() -> Option<Vec<std::path::PathBuf>> {
    let Ok(dir) = std::env::var("BELTRAMI_CGAL_DATA") else {
        println!("BELTRAMI_CGAL_DATA is not set: skipping the CGAL data set");
        return None;
    };
    let mut v: Vec<_> = std::fs::read_dir(std::path::Path::new(&dir).join("meshes"))
        .expect("BELTRAMI_CGAL_DATA/meshes")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "off"))
        .collect();
    v.sort();
    Some(v)
}

/// `robust` on every mesh of CGAL's data set that reads as a triangle mesh: every vertex of a face
/// usable, C a symmetric Laplacian with finite entries, and M positive.
#[test]
fn robust_on_every_cgal_mesh() {
    let Some(paths) = cgal_meshes() else { return };
    let mut done = 0;
    for path in paths {
        let Ok(mesh) = beltrami::io::read(&path) else {
            continue;
        };
        let op = assemble_pair(&mesh, Scheme::Robust, MassKind::Barycentric).unwrap();
        let mut used = vec![false; mesh.vertex_count()];
        mesh.faces()
            .iter()
            .flatten()
            .for_each(|&v| used[v as usize] = true);
        for (i, s) in op.status().iter().enumerate() {
            assert_eq!(
                s.is_valid(),
                used[i],
                "{}: vertex {i} is {}",
                path.display(),
                s.name()
            );
        }
        let c = op.stiffness().unwrap();
        assert!(
            c.values().iter().all(|v| v.is_finite()),
            "{}",
            path.display()
        );
        let d = op.mass().unwrap().diagonal().unwrap();
        assert!(
            (0..d.len()).all(|i| !used[i] || d[i] > 0.0),
            "{}",
            path.display()
        );
        done += 1;
    }
    assert!(done > 100, "only {done} meshes read");
}

/// `assemble` gives the robust operator as M⁻¹C, and the pair functions refuse schemes without one.
#[test]
fn scheme_names_and_refusals() {
    assert_eq!("robust".parse::<Scheme>().unwrap(), Scheme::Robust);
    assert_eq!(
        "intrinsic-delaunay".parse::<Scheme>().unwrap(),
        Scheme::IntrinsicDelaunay
    );
    let mesh = shapes::icosphere(1.0, 2);
    let topology = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &topology, Scheme::Robust).unwrap();
    let (c, m) = (
        op.stiffness().unwrap(),
        op.mass().unwrap().diagonal().unwrap(),
    );
    for i in 0..mesh.vertex_count() {
        let (cols, vals) = op.matrix().row(i);
        for (&k, &v) in cols.iter().zip(vals) {
            assert!((v - c.get(i, k as usize) / m[i]).abs() < 1e-12 * v.abs().max(1.0));
        }
    }
    assert!(cotan_pair(&mesh, Scheme::Fitting, None).is_err());
    assert!(assemble_with_pair(&mesh, &topology, Scheme::Mayer, None).is_err());
}
