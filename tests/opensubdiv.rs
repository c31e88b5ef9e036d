//! ∇ᴸ (Section 4.2) against OpenSubdiv's Loop limit tangents, an independent implementation of the
//! same limit surface, and Δᴸ, Δᴰ on Loop hierarchies subdivided by OpenSubdiv against the limit
//! surface's exact curvature (Bfr's second derivatives).
#![cfg(feature = "opensubdiv")]

use beltrami::bridges::opensubdiv::{self, BoundaryInterpolation};
use beltrami::geometry::{cross, norm, scale, sub};
use beltrami::operator::gradient;
use beltrami::{assemble, shapes, Scheme, Topology, TriMesh, VertexStatus};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EDGE_ONLY: BoundaryInterpolation = BoundaryInterpolation::EdgeOnly;

/// Splits every `every`-th face 1-to-3 at its centroid, lifted off the face by `lift` times its
/// size: valence-3 vertices appear and their neighbours gain valence.
fn split_faces(m: &TriMesh, every: usize, lift: f64) -> TriMesh {
    let mut positions = m.positions().to_vec();
    let mut faces = Vec::new();
    for (f, &[a, b, c]) in m.faces().iter().enumerate() {
        if f % every != 0 {
            faces.push([a, b, c]);
            continue;
        }
        let (pa, pb, pc) = (
            positions[a as usize],
            positions[b as usize],
            positions[c as usize],
        );
        let n = cross(sub(pb, pa), sub(pc, pa));
        let size = norm(n).sqrt();
        let centre = [
            (pa[0] + pb[0] + pc[0]) / 3.0,
            (pa[1] + pb[1] + pc[1]) / 3.0,
            (pa[2] + pb[2] + pc[2]) / 3.0,
        ];
        let n = scale(n, lift * size / norm(n));
        positions.push([centre[0] + n[0], centre[1] + n[1], centre[2] + n[2]]);
        let d = (positions.len() - 1) as u32;
        faces.extend_from_slice(&[[a, b, d], [b, c, d], [c, a, d]]);
    }
    TriMesh::new(positions, faces).unwrap()
}

/// Moves every vertex by a seeded random offset of up to `amount` in each coordinate.
fn perturb(m: &TriMesh, amount: f64, seed: u64) -> TriMesh {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let positions = m
        .positions()
        .iter()
        .map(|p| {
            [
                p[0] + rng.gen_range(-amount..amount),
                p[1] + rng.gen_range(-amount..amount),
                p[2] + rng.gen_range(-amount..amount),
            ]
        })
        .collect();
    TriMesh::new(positions, m.faces().to_vec()).unwrap()
}

/// Irregular meshes, closed and with boundary, covering interior valences 3 to 10.
fn catalogue() -> Vec<(&'static str, TriMesh)> {
    let torus = split_faces(&shapes::jittered_torus(1.0, 0.4, 12, 8, 0.25, 3), 5, 0.05);
    let sphere = perturb(&shapes::uv_sphere(1.0, 9, 6), 0.02, 5);
    let ico = perturb(&split_faces(&shapes::icosphere(1.0, 1), 3, 0.1), 0.01, 6);
    let cone10 = perturb(&shapes::cone(10, 3, 0.7), 0.02, 7);
    let cone3 = perturb(&shapes::cone(3, 2, 0.5), 0.02, 8);
    let grid = {
        let g = split_faces(&shapes::jittered_grid(8, 7, 0.25, 9), 4, 0.1);
        let lifted = g
            .positions()
            .iter()
            .map(|p| [p[0], p[1], 0.3 * (0.7 * p[0]).sin() * (0.5 * p[1]).cos()])
            .collect();
        TriMesh::new(lifted, g.faces().to_vec()).unwrap()
    };
    vec![
        ("split jittered torus", torus),
        ("perturbed uv sphere (poles of valence 9)", sphere),
        ("split perturbed icosphere", ico),
        ("perturbed cone (apex of valence 10)", cone10),
        ("perturbed cone (apex of valence 3)", cone3),
        ("split lifted jittered grid", grid),
    ]
}

/// Scalar fields: linear, quadratic, trigonometric, and values with no relation to the geometry.
fn fields(m: &TriMesh) -> Vec<Vec<f64>> {
    let p = m.positions();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    vec![
        p.iter()
            .map(|p| 0.3 * p[0] - 0.7 * p[1] + 0.2 * p[2])
            .collect(),
        p.iter().map(|p| p[1] * p[2] + 0.5 * p[0] * p[0]).collect(),
        p.iter()
            .map(|p| (3.0 * p[0]).sin() * (2.0 * p[1]).cos() + p[2].powi(3))
            .collect(),
        (0..m.vertex_count())
            .map(|_| rng.gen_range(-1.0..1.0))
            .collect(),
    ]
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    scale(v, 1.0 / norm(v))
}

#[test]
fn catalogue_covers_valences_3_to_10_with_and_without_boundary() {
    let mut seen = [false; 11];
    let (mut closed, mut open) = (0, 0);
    for (_, m) in catalogue() {
        let t = Topology::new(&m).unwrap();
        for i in 0..m.vertex_count() {
            if !t.is_boundary(i) && t.valence(i) <= 10 {
                seen[t.valence(i)] = true;
            }
        }
        if t.is_closed() {
            closed += 1;
        } else {
            open += 1;
        }
    }
    assert!(seen[3..=10].iter().all(|&s| s), "valences seen: {seen:?}");
    assert!(closed >= 2 && open >= 2);
}

/// At every interior vertex: the tangent planes agree (unit normals to 1e-12) and ∇ᴸf equals
/// `[T₁ T₂] G⁻¹ [F₁ F₂]ᵀ` from OpenSubdiv's tangents and field derivatives to 1e-12 relative.
#[test]
fn loop_gradient_equals_opensubdiv_limit_gradient() {
    let (mut worst_normal, mut worst_angle, mut worst_grad) = (0.0f64, 0.0f64, 0.0f64);
    let mut checked = 0;
    for (name, m) in catalogue() {
        let t = Topology::new(&m).unwrap();
        let fs = fields(&m);
        let refs: Vec<&[f64]> = fs.iter().map(|f| f.as_slice()).collect();
        let osd = opensubdiv::limit(&m, EDGE_ONLY, &refs).unwrap();
        let grad = gradient::loop_gradient(&m, &t).unwrap();
        let ours: Vec<Vec<f64>> = fs.iter().map(|f| grad.apply(f).unwrap()).collect();
        // A floor for the relative error where a gradient happens to vanish: the field's range
        // over the mean edge length.
        let edge = mean_edge(&m);
        for i in (0..m.vertex_count()).filter(|&i| !t.is_boundary(i)) {
            assert_eq!(grad.status()[i], VertexStatus::Valid, "{name}: vertex {i}");
            let (t1, t2) = gradient::loop_tangents(&m, &t, i).expect("interior vertex");
            let n_ours = unit(cross(t1, t2));
            let n_osd = unit(cross(osd.tangent1[i], osd.tangent2[i]));
            let dn = norm(sub(n_ours, n_osd));
            assert!(dn < 1e-12, "{name}: vertex {i} normals differ by {dn:e}");
            worst_normal = worst_normal.max(dn);
            worst_angle = worst_angle.max(2.0 * (dn / 2.0).asin());
            for (k, f) in osd.fields.iter().enumerate() {
                let g_osd =
                    opensubdiv::gradient(osd.tangent1[i], osd.tangent2[i], f.d1[i], f.d2[i])
                        .expect("independent tangents");
                let g = [ours[k][3 * i], ours[k][3 * i + 1], ours[k][3 * i + 2]];
                let range = fs[k].iter().fold(0.0f64, |a, &x| a.max(x.abs()));
                let rel = norm(sub(g, g_osd)) / norm(g_osd).max(1e-6 * range / edge);
                assert!(
                    rel < 1e-12,
                    "{name}: vertex {i} (valence {}), field {k}: ∇ᴸ {g:?} vs OpenSubdiv {g_osd:?} \
                     (relative {rel:e})",
                    t.valence(i)
                );
                worst_grad = worst_grad.max(rel);
                checked += 1;
            }
        }
    }
    assert!(checked > 1000);
    eprintln!(
        "∇ᴸ vs OpenSubdiv over {checked} (vertex, field) pairs: max |Δn| {worst_normal:.2e}, \
         max normal angle {worst_angle:.2e} rad, max relative gradient difference {worst_grad:.2e}"
    );
}

/// Boundary vertices have no closed ring: ∇ᴸ flags them and leaves their rows zero, while their
/// interior neighbours (whose limit masks stop at the one-ring) still match OpenSubdiv above.
#[test]
fn loop_gradient_flags_boundary_vertices() {
    let mut boundary_seen = 0;
    for (name, m) in catalogue() {
        let t = Topology::new(&m).unwrap();
        let grad = gradient::loop_gradient(&m, &t).unwrap();
        for i in (0..m.vertex_count()).filter(|&i| t.is_boundary(i)) {
            assert_eq!(
                grad.status()[i],
                VertexStatus::Boundary,
                "{name}: vertex {i}"
            );
            assert!(!grad.is_valid(i));
            assert!(gradient::loop_tangents(&m, &t, i).is_none());
            for r in 0..3 {
                assert!(grad.matrix().row(3 * i + r).1.iter().all(|&w| w == 0.0));
            }
            boundary_seen += 1;
        }
    }
    assert!(boundary_seen > 20);
}

/// OpenSubdiv's own consistency: Far's limit points agree with Bfr's patch evaluation, and limit
/// points do not move under subdivision (vertex `v` of level `l` is vertex `v` of level `l + 1`).
#[test]
fn far_and_bfr_limits_agree_and_are_invariant_under_subdivision() {
    let base = split_faces(&shapes::jittered_torus(1.0, 0.4, 8, 6, 0.2, 4), 7, 0.05);
    let levels = opensubdiv::subdivide(&base, EDGE_ONLY, 2).unwrap();
    assert_eq!(levels[1].face_count(), 4 * base.face_count());
    assert_eq!(levels[2].face_count(), 16 * base.face_count());
    let limit0 = opensubdiv::limit(&levels[0], EDGE_ONLY, &[]).unwrap();
    let limit1 = opensubdiv::limit(&levels[1], EDGE_ONLY, &[]).unwrap();
    let jets = opensubdiv::limit_jets(&levels[0], EDGE_ONLY).unwrap();
    for (v, jet) in jets.iter().enumerate() {
        let jet = jet.expect("every vertex has a face");
        assert!(norm(sub(jet.p, limit0.positions[v])) < 1e-12, "vertex {v}");
        assert!(norm(sub(limit1.positions[v], limit0.positions[v])) < 1e-12);
    }
    // Subdivided meshes are valid, closed and keep their orientation (outward volume).
    for m in &levels {
        assert!(Topology::new(m).unwrap().is_closed());
        assert!(beltrami::curvature::enclosed_volume(m) > 0.0);
    }
}

#[test]
fn bridge_reports_bad_input_as_typed_errors() {
    let m = shapes::icosphere(1.0, 1);
    let short = vec![0.0; 3];
    assert!(matches!(
        opensubdiv::limit(&m, EDGE_ONLY, &[&short]),
        Err(beltrami::Error::LengthMismatch { .. })
    ));
    let mut nan = vec![0.0; m.vertex_count()];
    nan[7] = f64::NAN;
    assert_eq!(
        opensubdiv::limit(&m, EDGE_ONLY, &[&nan]).unwrap_err(),
        beltrami::Error::NonFiniteCoordinate { vertex: 7 }
    );
    assert!(matches!(
        opensubdiv::subdivide(&m, EDGE_ONLY, 9),
        Err(beltrami::Error::InvalidOption { .. })
    ));
}

fn mean_edge(m: &TriMesh) -> f64 {
    let p = m.positions();
    let mut sum = 0.0;
    for &[a, b, c] in m.faces() {
        for (u, v) in [(a, b), (b, c), (c, a)] {
            sum += norm(sub(p[u as usize], p[v as usize]));
        }
    }
    sum / (3 * m.face_count()) as f64
}

/// Convergence orders `log₂(e_l / e_{l+1})` of a sequence of errors.
fn orders(e: &[f64]) -> Vec<f64> {
    e.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Δᴰ and Δᴸ (and Δᴬ, Δ⁴ for comparison) on a Loop hierarchy of an irregular closed mesh subdivided
/// by OpenSubdiv, with the vertices moved to their limit points: they lie on the limit surface,
/// sampled over a three-directional grid near every regular point (the setting of Theorems 3.2 and
/// 4.2 and of the paper's remark in Section 4.3). The error `‖Δx − (κ₁+κ₂)n‖` is measured at fixed
/// surface points — level-2 vertices, which keep their index at finer levels — against Bfr's exact
/// second derivatives of the limit surface. Two classes of points:
/// * inside a base triangle whose three corners are regular, where the limit surface is one quartic
///   polynomial patch (smooth): the paper's setting;
/// * on a base edge between two such triangles, where the surface is only C² (third derivatives
///   jump across the edge) and Taylor arguments beyond second order fail.
#[test]
fn direct_and_loop_laplacians_converge_on_loop_hierarchy() {
    const LEVELS: usize = 6;
    let base = perturb(&split_faces(&shapes::icosphere(1.0, 2), 11, 0.05), 0.01, 21);
    let hierarchy = opensubdiv::subdivide(&base, EDGE_ONLY, LEVELS).unwrap();
    let (n0, n1) = (hierarchy[0].vertex_count(), hierarchy[1].vertex_count());
    let t0 = Topology::new(&hierarchy[0]).unwrap();
    let t1 = Topology::new(&hierarchy[1]).unwrap();
    let t2 = Topology::new(&hierarchy[2]).unwrap();
    // Level-1 vertices at or above n0 are base-edge midpoints; their base endpoints:
    let base_edge = |m: usize| -> Vec<usize> {
        t1.one_ring(m)
            .iter()
            .map(|&u| u as usize)
            .filter(|&u| u < n0)
            .collect()
    };
    let regular0 = |v: usize| t0.valence(v) == 6;
    let (mut inside, mut on_edge) = (Vec::new(), Vec::new());
    for v in n1..hierarchy[2].vertex_count() {
        // A level-2 edge vertex: its two level-1 parents are its neighbours below n1.
        let parents: Vec<usize> = t2
            .one_ring(v)
            .iter()
            .map(|&u| u as usize)
            .filter(|&u| u < n1)
            .collect();
        assert_eq!(parents.len(), 2, "level-2 vertex {v}");
        let mut corners: Vec<usize> = Vec::new();
        let mids = parents.iter().filter(|&&p| p >= n0).count();
        for &p in &parents {
            if p >= n0 {
                corners.extend(base_edge(p));
            } else {
                corners.push(p);
            }
        }
        corners.sort_unstable();
        corners.dedup();
        if mids == 2 && corners.len() == 3 && corners.iter().all(|&c| regular0(c)) {
            inside.push(v);
        } else if mids == 1 && corners.len() == 2 && corners.iter().all(|&c| regular0(c)) {
            // On base edge (a, b): both triangles at it must be regular patches too.
            let (a, b) = (corners[0], corners[1]);
            let ring = t0.one_ring(a);
            let k = ring.iter().position(|&u| u as usize == b).unwrap();
            let n = ring.len();
            let (prev, next) = (ring[(k + n - 1) % n] as usize, ring[(k + 1) % n] as usize);
            if regular0(prev) && regular0(next) && !t0.is_boundary(a) {
                on_edge.push(v);
            }
        }
    }
    assert!(
        inside.len() >= 30 && on_edge.len() >= 30,
        "{} / {}",
        inside.len(),
        on_edge.len()
    );

    let schemes = [
        Scheme::Direct,
        Scheme::LoopGradient,
        Scheme::AveragedGradient,
        Scheme::Meyer,
    ];
    // errors[class][scheme][level]
    let mut errors = vec![vec![Vec::new(); schemes.len()]; 2];
    for (l, control) in hierarchy.iter().enumerate().skip(2) {
        let limit = opensubdiv::limit(control, EDGE_ONLY, &[]).unwrap();
        let jets = opensubdiv::limit_jets(control, EDGE_ONLY).unwrap();
        let on_surface = TriMesh::new(limit.positions.clone(), control.faces().to_vec()).unwrap();
        let topology = Topology::new(&on_surface).unwrap();
        for (s, &scheme) in schemes.iter().enumerate() {
            let op = assemble(&on_surface, &topology, scheme).unwrap();
            let lx = op.apply_vec3(on_surface.positions()).unwrap();
            for (c, points) in [&inside, &on_edge].into_iter().enumerate() {
                let mut worst = 0.0f64;
                for &v in points {
                    assert!(op.is_valid(v), "{scheme} level {l}: vertex {v} invalid");
                    let jet = jets[v].expect("closed mesh");
                    assert!(jet.regular, "level {l}: vertex {v} has no regular face");
                    assert!(norm(sub(jet.p, on_surface.positions()[v])) < 1e-12);
                    worst = worst.max(norm(sub(lx[v], jet.laplacian_of_position())));
                }
                errors[c][s].push(worst);
            }
        }
    }
    let mut summary = String::new();
    for (c, class) in ["inside regular patches", "on patch edges"]
        .iter()
        .enumerate()
    {
        for (s, scheme) in schemes.iter().enumerate() {
            let e = &errors[c][s];
            let e_text: Vec<String> = e.iter().map(|x| format!("{x:.2e}")).collect();
            let o_text: Vec<String> = orders(e).iter().map(|o| format!("{o:.2}")).collect();
            summary += &format!(
                "{class}, {scheme}: max errors at levels 2..={LEVELS}: {}; orders {}\n",
                e_text.join(", "),
                o_text.join(", ")
            );
        }
    }
    eprintln!("{summary}");
    // Δᴰ and Δᴸ converge at both classes of regular points: at second order inside the smooth
    // patches, at first order on the C² patch edges (each of the last two refinements must gain at
    // least 2^1.8, resp. 2^0.9).
    for (c, least) in [1.8, 0.9].into_iter().enumerate() {
        for s in 0..2 {
            let o = orders(&errors[c][s]);
            assert!(
                o[o.len() - 2..].iter().all(|&o| o > least),
                "{} does not converge at order {least}:\n{summary}",
                schemes[s]
            );
        }
    }
}
