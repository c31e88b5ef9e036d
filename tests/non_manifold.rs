//! Real-mesh defects handled per vertex: non-manifold vertices and edges, duplicate faces, flipped
//! and non-orientable components, and the repairs.

mod common;

use beltrami::mesh::repair;
use beltrami::mesh::Defect;
use beltrami::{assemble, curvature, shapes, Error, Scheme, Topology, TriMesh, VertexStatus};

/// Two jittered tori (no symmetry for `auto` to find everywhere), the second moved so that one of
/// its vertices falls on one of the first's and glued there: vertex `pinch` has two closed fans.
fn pinched_tori() -> (TriMesh, usize) {
    let a = shapes::jittered_torus(1.0, 0.4, 24, 16, 0.15, 1);
    let b = shapes::jittered_torus(1.0, 0.4, 20, 14, 0.15, 2);
    let pa = a.positions();
    // The first torus's vertex of largest x meets the second's of smallest x.
    let top = (0..pa.len())
        .max_by(|&i, &j| pa[i][0].total_cmp(&pa[j][0]))
        .unwrap();
    let pb = b.positions();
    let bottom = (0..pb.len())
        .min_by(|&i, &j| pb[i][0].total_cmp(&pb[j][0]))
        .unwrap();
    let shift = [0, 1, 2].map(|c| pa[top][c] - pb[bottom][c]);
    let mut positions = pa.to_vec();
    let mut index = vec![0u32; pb.len()];
    for (v, p) in pb.iter().enumerate() {
        if v == bottom {
            index[v] = top as u32;
        } else {
            index[v] = positions.len() as u32;
            // The second torus turned about x by a right angle, so the two cross at the pinch.
            let q = [p[0] + shift[0], -(p[2] + shift[2]), p[1] + shift[1]];
            positions.push(q);
        }
    }
    let mut faces = a.faces().to_vec();
    faces.extend(b.faces().iter().map(|t| t.map(|v| index[v as usize])));
    (TriMesh::new(positions, faces).unwrap(), top)
}

/// `mesh` without the faces at `v` (the defect cut away; vertex indices and face order kept).
fn cut_away(mesh: &TriMesh, v: usize) -> TriMesh {
    let faces = mesh
        .faces()
        .iter()
        .copied()
        .filter(|t| !t.contains(&(v as u32)))
        .collect();
    TriMesh::new(mesh.positions().to_vec(), faces).unwrap()
}

fn within_rings(topology: &Topology, v: usize, rings: usize) -> Vec<bool> {
    let mut scratch = vec![false; topology.vertex_count()];
    let mut ball = Vec::new();
    topology.k_ring(v, rings, &mut scratch, &mut ball);
    let mut inside = vec![false; topology.vertex_count()];
    inside[v] = true;
    for &j in &ball {
        inside[j as usize] = true;
    }
    inside
}

#[test]
fn a_pinched_vertex_is_found_with_its_two_fans() {
    let (mesh, pinch) = pinched_tori();
    let t = Topology::new(&mesh).unwrap();
    assert_eq!(t.non_manifold_vertices().collect::<Vec<_>>(), vec![pinch]);
    assert_eq!(
        t.defects(),
        &[Defect::NonManifoldVertex {
            vertex: pinch,
            fans: 2
        }]
    );
    let fans = t.fans(pinch).unwrap();
    assert_eq!(fans.len(), 2);
    assert!(fans
        .iter()
        .all(|f| f.closed && f.ring.len() == f.faces.len()));
    assert_eq!(t.valence(pinch), fans[0].ring.len() + fans[1].ring.len());
    assert!(
        t.is_closed(),
        "a pinch is not a boundary: {:?}",
        t.boundary_loops()
    );
    assert!(matches!(
        Topology::strict(&mesh),
        Err(Error::NonManifoldVertex { vertex, fans: 2 }) if vertex == pinch
    ));
}

/// The Done-when test: outside the defect's two-ring every scheme gives exactly (bit for bit) the
/// row, status and curvature it gives with the defect cut away.
#[test]
fn outside_the_two_ring_every_scheme_is_unchanged_by_a_pinch() {
    let (mesh, pinch) = pinched_tori();
    let reference = cut_away(&mesh, pinch);
    let t = Topology::new(&mesh).unwrap();
    let tr = Topology::new(&reference).unwrap();
    let inside = within_rings(&t, pinch, 2);
    // `auto` decides Δᴬ by its neighbours' symmetry, which reads their neighbours' fans: its
    // support is three rings.
    let inside_auto = within_rings(&t, pinch, 3);
    // `jet` grows its two-ring where it has too few points, which here reaches the third ring.
    let inside_jet = within_rings(&t, pinch, 3);
    let (k, kv) = curvature::gaussian_curvature(&mesh, &t).unwrap();
    let (kr, krv) = curvature::gaussian_curvature(&reference, &tr).unwrap();
    for scheme in Scheme::ALL {
        let op = assemble(&mesh, &t, scheme).unwrap();
        let opr = assemble(&reference, &tr, scheme).unwrap();
        let h = curvature::mean_curvature(&mesh, &t, &op).unwrap();
        let hr = curvature::mean_curvature(&reference, &tr, &opr).unwrap();
        let mut compared = 0;
        for i in 0..mesh.vertex_count() {
            let skip = match scheme {
                Scheme::Auto => inside_auto[i],
                Scheme::Jet => inside_jet[i],
                _ => inside[i],
            };
            if skip {
                continue;
            }
            compared += 1;
            assert_eq!(op.status()[i], opr.status()[i], "{scheme} vertex {i}");
            assert_eq!(
                op.matrix().row(i),
                opr.matrix().row(i),
                "{scheme} vertex {i}"
            );
            assert_eq!(h[i].to_bits(), hr[i].to_bits(), "{scheme} H at {i}");
            assert_eq!(
                (k[i].to_bits(), kv[i]),
                (kr[i].to_bits(), krv[i]),
                "K at {i}"
            );
        }
        assert!(compared > mesh.vertex_count() * 8 / 10, "{scheme}");
        // At the pinch: finite everywhere, and the rule of the scheme's family.
        assert!(h.iter().all(|x| x.is_finite()), "{scheme}");
        let s = op.status()[pinch];
        if matches!(
            scheme,
            Scheme::UmbrellaUniform
                | Scheme::UmbrellaArea
                | Scheme::UmbrellaEdge { .. }
                | Scheme::UmbrellaCot
                | Scheme::Polthier
                | Scheme::Mayer
                | Scheme::Desbrun
                | Scheme::Meyer
        ) {
            assert_eq!(s, VertexStatus::Valid, "{scheme}: the natural row");
        } else if scheme == Scheme::Auto {
            assert_eq!(s, VertexStatus::AutoMeyer, "auto takes Δ⁴'s natural row");
        } else {
            assert_eq!(s, VertexStatus::NonManifold, "{scheme}");
            assert!(op.matrix().row(pinch).1.iter().all(|&x| x == 0.0));
        }
    }
    assert!(k.iter().all(|x| x.is_finite()));
    assert!(!kv[pinch]);
}

#[test]
fn fan_based_schemes_flag_the_rows_whose_support_reaches_the_vertex() {
    let (mesh, pinch) = pinched_tori();
    let t = Topology::new(&mesh).unwrap();
    for (scheme, reach) in [
        (Scheme::Fitting, false),
        (Scheme::AveragedGradient, true),
        (Scheme::LoopGradient, true),
        (Scheme::Direct, true),
        (Scheme::Fitting2Ring, true),
    ] {
        let op = assemble(&mesh, &t, scheme).unwrap();
        for &j in t.one_ring(pinch) {
            let s = op.status()[j as usize];
            if reach {
                assert_eq!(s, VertexStatus::NonManifold, "{scheme} at neighbour {j}");
            } else {
                assert!(s.is_valid(), "{scheme} at neighbour {j}: {s:?}");
            }
        }
    }
    // `auto` has a usable row at every vertex of the two tori.
    let op = assemble(&mesh, &t, Scheme::Auto).unwrap();
    assert!(op.status().iter().all(|s| s.is_valid()));
}

/// The natural row is the per-face assembly: each face adds ½cot of its angle at `a` to edge
/// `(i, b)` and ½cot at `b` to `(i, a)`, and its mixed-area share to the vertex, face by face as
/// libigl's `cotmatrix` and `massmatrix` do.
#[test]
fn per_face_schemes_give_the_per_face_sum_at_a_non_manifold_vertex() {
    let cot = |o: [f64; 3], p: [f64; 3], q: [f64; 3]| {
        let (u, v) = (beltrami::geometry::sub(p, o), beltrami::geometry::sub(q, o));
        beltrami::geometry::dot(u, v) / beltrami::geometry::norm(beltrami::geometry::cross(u, v))
    };
    for (mesh, v) in [
        pinched_tori(),
        (common::non_manifold_vertex(), 0),
        (four_faces_on_an_edge_closed(), 0),
    ] {
        let t = Topology::new(&mesh).unwrap();
        assert!(t.is_non_manifold(v));
        let pos = mesh.positions();
        let mut weights = std::collections::BTreeMap::<u32, f64>::new();
        let mut area = 0.0;
        for &tri in mesh.faces() {
            let Some(c) = tri.iter().position(|&x| x as usize == v) else {
                continue;
            };
            let (a, b) = (tri[(c + 1) % 3], tri[(c + 2) % 3]);
            let (p, pa, pb) = (pos[v], pos[a as usize], pos[b as usize]);
            *weights.entry(a).or_default() += 0.5 * cot(pb, p, pa);
            *weights.entry(b).or_default() += 0.5 * cot(pa, p, pb);
            area += beltrami::geometry::mixed_area_at(p, pa, pb);
        }
        let polthier = assemble(&mesh, &t, Scheme::Polthier).unwrap();
        let meyer = assemble(&mesh, &t, Scheme::Meyer).unwrap();
        for (op, scale) in [(&polthier, 1.0), (&meyer, 1.0 / area)] {
            let (cols, vals) = op.matrix().row(v);
            let diagonal: f64 = -weights.values().sum::<f64>() * scale;
            assert_eq!(cols.len(), weights.len() + 1);
            for (&c, &x) in cols.iter().zip(vals) {
                let want = if c as usize == v {
                    diagonal
                } else {
                    weights[&c] * scale
                };
                assert!(
                    (x - want).abs() <= 1e-12 * want.abs().max(diagonal.abs()),
                    "{:?} column {c}: {x} vs {want}",
                    op.scheme()
                );
            }
        }
    }
}

/// An icosahedron with a tetrahedron glued on along the icosahedron's edge (0, b): four faces on
/// that edge, both ends non-manifold, and every edge with at least two faces (no boundary).
fn four_faces_on_an_edge_closed() -> TriMesh {
    let ico = shapes::icosahedron(1.0);
    let mut faces = ico.faces().to_vec();
    let mut positions = ico.positions().to_vec();
    let f = faces.iter().position(|t| t.contains(&0)).unwrap();
    let c = faces[f].iter().position(|&x| x == 0).unwrap();
    let (a, b) = (0u32, faces[f][(c + 1) % 3]);
    let mid = [0, 1, 2].map(|k| 0.5 * (positions[0][k] + positions[b as usize][k]));
    positions.push([2.0 * mid[0] + 0.3, 2.0 * mid[1], 2.0 * mid[2] + 0.1]);
    positions.push([2.0 * mid[0] - 0.2, 2.0 * mid[1] + 0.3, 2.0 * mid[2]]);
    let (p, q) = (12u32, 13u32);
    faces.extend([[b, a, p], [a, b, q], [a, q, p], [b, p, q]]);
    TriMesh::new(positions, faces).unwrap()
}

#[test]
fn the_bow_tie_vertex_is_non_manifold_and_its_neighbours_are_not() {
    let mesh = common::non_manifold_vertex();
    let t = Topology::new(&mesh).unwrap();
    assert!(t.is_non_manifold(0));
    assert_eq!(
        t.defects(),
        &[Defect::NonManifoldVertex { vertex: 0, fans: 2 }]
    );
    let fans = t.fans(0).unwrap();
    assert_eq!(
        fans.iter()
            .map(|f| (f.ring.len(), f.closed))
            .collect::<Vec<_>>(),
        vec![(5, true), (6, true)]
    );
    assert!(t
        .fan_faces(0)
        .iter()
        .all(|&f| f == beltrami::mesh::NO_VERTEX));
    for v in 1..mesh.vertex_count() {
        assert!(!t.is_non_manifold(v) && t.is_boundary(v));
    }
    // Two open fans: the bow-tie of two triangles, on the boundary at both.
    let bowtie = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [-1.0, -1.0, 0.0],
        ],
        vec![[0, 1, 2], [0, 3, 4]],
    )
    .unwrap();
    let t = Topology::new(&bowtie).unwrap();
    assert!(t.is_non_manifold(0) && t.non_manifold_on_boundary(0));
    assert_eq!(t.valence(0), 4);
    assert_eq!(t.boundary_loops().len(), 2, "{:?}", t.boundary_loops());
    let op = assemble(&bowtie, &t, Scheme::Meyer).unwrap();
    assert_eq!(op.status()[0], VertexStatus::Boundary);
    // Split: one copy per fan, and then every vertex is manifold.
    let (split, report) = repair::split_non_manifold(&bowtie, &t).unwrap();
    assert_eq!(report.split_vertices, vec![0]);
    assert_eq!(report.copy_of, vec![0, 1, 2, 3, 4, 0]);
    let ts = Topology::strict(&split).unwrap();
    assert_eq!(ts.boundary_loops().len(), 2);
}

#[test]
fn three_faces_on_an_edge_make_both_ends_non_manifold() {
    let positions = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.5, 1.0, 0.0],
        [0.5, -1.0, 0.0],
        [0.5, 0.0, 1.0],
    ];
    let mesh = TriMesh::new(positions, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]).unwrap();
    let t = Topology::new(&mesh).unwrap();
    assert!(t.defects().contains(&Defect::NonManifoldEdge {
        a: 0,
        b: 1,
        faces: 3
    }));
    assert_eq!(t.non_manifold_vertices().collect::<Vec<_>>(), vec![0, 1]);
    assert_eq!(t.fans(0).unwrap().len(), 3);
    assert_eq!(t.edge_count(), 7);
    for v in 2..5 {
        assert!(!t.is_non_manifold(v));
    }
    // Closed around the edge: the per-face schemes have a row at both ends.
    let closed = four_faces_on_an_edge_closed();
    let t = Topology::new(&closed).unwrap();
    let op = assemble(&closed, &t, Scheme::Meyer).unwrap();
    assert_eq!(op.status()[0], VertexStatus::Valid);
    let fit = assemble(&closed, &t, Scheme::Fitting).unwrap();
    assert_eq!(fit.status()[0], VertexStatus::NonManifold);
}

#[test]
fn an_exact_duplicate_is_dropped_and_changes_nothing() {
    let tetra = shapes::icosphere(1.0, 2);
    let mut faces = tetra.faces().to_vec();
    let [a, b, c] = faces[3];
    faces.push([b, c, a]); // the same face, rotated
    let mesh = TriMesh::new(tetra.positions().to_vec(), faces).unwrap();
    let t = Topology::new(&mesh).unwrap();
    let lowest = a.min(b).min(c);
    let _ = lowest;
    assert_eq!(
        t.defects(),
        &[Defect::DuplicateFace {
            face: tetra.face_count(),
            first: 3
        }]
    );
    assert_eq!(t.dropped_faces(), vec![tetra.face_count()]);
    assert_eq!(t.non_manifold_vertices().count(), 0);
    let t0 = Topology::new(&tetra).unwrap();
    for scheme in [Scheme::Meyer, Scheme::Fitting, Scheme::AveragedGradient] {
        let op = assemble(&mesh, &t, scheme).unwrap();
        let op0 = assemble(&tetra, &t0, scheme).unwrap();
        assert_eq!(op.status(), op0.status());
        for i in 0..tetra.vertex_count() {
            assert_eq!(op.matrix().row(i), op0.matrix().row(i), "{scheme} {i}");
        }
    }
    let (deduplicated, dropped) = repair::drop_duplicate_faces(&mesh).unwrap();
    assert_eq!(dropped, vec![tetra.face_count()]);
    assert_eq!(deduplicated, tetra);
}

#[test]
fn an_opposite_duplicate_is_kept_and_flags_its_vertices() {
    let sphere = shapes::icosphere(1.0, 2);
    let mut faces = sphere.faces().to_vec();
    let [a, b, c] = faces[3];
    faces.push([a, c, b]);
    let mesh = TriMesh::new(sphere.positions().to_vec(), faces).unwrap();
    let t = Topology::new(&mesh).unwrap();
    assert!(t.defects().contains(&Defect::OppositeFace {
        face: sphere.face_count(),
        first: 3
    }));
    let mut flagged: Vec<usize> = t.non_manifold_vertices().collect();
    flagged.sort_unstable();
    let mut want = vec![a as usize, b as usize, c as usize];
    want.sort_unstable();
    assert_eq!(flagged, want);
    let op = assemble(&mesh, &t, Scheme::Fitting).unwrap();
    for &v in &want {
        assert_eq!(op.status()[v], VertexStatus::NonManifold);
    }
    let valid = op.status().iter().filter(|s| s.is_valid()).count();
    assert_eq!(valid, mesh.vertex_count() - 3);
}

fn mobius(segments: usize) -> TriMesh {
    let mut positions = Vec::new();
    for k in 0..segments {
        let t = 2.0 * std::f64::consts::PI * k as f64 / segments as f64;
        for s in [-0.3, 0.3] {
            let (c, w) = ((t / 2.0).cos(), s);
            positions.push([
                (1.0 + w * c) * t.cos(),
                (1.0 + w * c) * t.sin(),
                w * (t / 2.0).sin(),
            ]);
        }
    }
    let n = segments as u32;
    let mut faces = Vec::new();
    for k in 0..n {
        let (a, b) = (2 * k, 2 * k + 1);
        // The last quad joins the first with a half twist.
        let (c, d) = if k + 1 == n {
            (1, 0)
        } else {
            (2 * k + 2, 2 * k + 3)
        };
        faces.push([a, c, b]);
        faces.push([b, c, d]);
    }
    TriMesh::new(positions, faces).unwrap()
}

#[test]
fn a_mobius_strip_is_reported_non_orientable_and_left_as_it_is() {
    let strip = mobius(24);
    let (oriented, report) = repair::orient(&strip);
    assert_eq!(report.components, 1);
    assert_eq!(report.non_orientable, vec![0]);
    assert!(report.flipped_faces.is_empty());
    assert_eq!(oriented, strip);
    // The lenient topology accepts it: the twist's edge disagrees in orientation.
    let t = Topology::new(&strip).unwrap();
    assert!(t
        .defects()
        .iter()
        .any(|d| matches!(d, Defect::InconsistentEdge { .. })));
    let op = assemble(&strip, &t, Scheme::Meyer).unwrap();
    assert!(curvature::mean_curvature(&strip, &t, &op)
        .unwrap()
        .iter()
        .all(|h| h.is_finite()));
}

#[test]
fn orientation_repair_restores_a_shuffled_closed_mesh_outward() {
    let sphere = shapes::icosphere(1.0, 3);
    let mut faces = sphere.faces().to_vec();
    // Flip a pseudo-random half of the faces.
    let mut flipped = Vec::new();
    for (f, t) in faces.iter_mut().enumerate() {
        if (f * 7919 + 13) % 5 < 3 {
            *t = [t[0], t[2], t[1]];
            flipped.push(f);
        }
    }
    let shuffled = TriMesh::new(sphere.positions().to_vec(), faces).unwrap();
    let t = Topology::new(&shuffled).unwrap();
    assert!(t.non_manifold_vertices().count() > 0);
    let (oriented, report) = repair::orient(&shuffled);
    assert_eq!(oriented, sphere);
    assert_eq!(report.flipped_faces, flipped);
    assert_eq!((report.components, report.closed_components), (1, 1));
    // Turned inside out as a whole, it is turned back by its volume.
    let inside_out = TriMesh::new(
        sphere.positions().to_vec(),
        sphere.faces().iter().map(|t| [t[0], t[2], t[1]]).collect(),
    )
    .unwrap();
    assert_eq!(repair::orient(&inside_out).0, sphere);
}

#[test]
fn coincident_vertices_merge_with_their_map() {
    // An STL-style soup: every face has its own three vertices.
    let sphere = shapes::icosphere(1.0, 1);
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for t in sphere.faces() {
        let base = positions.len() as u32;
        for &v in t {
            positions.push(sphere.positions()[v as usize]);
        }
        faces.push([base, base + 1, base + 2]);
    }
    let soup = TriMesh::new(positions, faces).unwrap();
    let (merged, report) = repair::merge_coincident_vertices(&soup).unwrap();
    assert_eq!(merged.vertex_count(), sphere.vertex_count());
    assert_eq!(report.merged, soup.vertex_count() - sphere.vertex_count());
    for (v, &m) in report.new_index.iter().enumerate() {
        assert_eq!(merged.positions()[m as usize], soup.positions()[v]);
    }
    let t = Topology::strict(&merged).unwrap();
    assert!(t.is_closed());
}
