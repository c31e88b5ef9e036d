//! Topology and validation over the catalogue: one-ring order against face orientation, opposite
//! vertices and boundary flags against a brute-force edge map, boundary loops, and every typed
//! validation error triggered by a mesh made to have exactly that fault.

#![allow(clippy::needless_range_loop)] // vertex indices are the point here

mod common;

use std::collections::HashMap;

use beltrami::mesh::{validate, Severity, NO_VERTEX};
use beltrami::{assemble, shapes, Error, Scheme, Topology, TriMesh, VertexStatus};

/// Directed edge `a → b` ↦ (face, third vertex), from the face list alone.
fn directed_edges(mesh: &TriMesh) -> HashMap<(u32, u32), (u32, u32)> {
    let mut map = HashMap::new();
    for (f, &[a, b, c]) in mesh.faces().iter().enumerate() {
        for (x, y, z) in [(a, b, c), (b, c, a), (c, a, b)] {
            assert!(map.insert((x, y), (f as u32, z)).is_none());
        }
    }
    map
}

/// Whether `face` is `(i, a, b)` up to a cyclic rotation (same orientation).
fn is_rotation_of(face: [u32; 3], i: u32, a: u32, b: u32) -> bool {
    (0..3).any(|r| [face[r], face[(r + 1) % 3], face[(r + 2) % 3]] == [i, a, b])
}

#[test]
fn one_rings_follow_face_orientation_on_every_catalogue_mesh() {
    for case in common::catalogue() {
        let t = case.topology();
        let mesh = &case.mesh;
        let mut corner_count = vec![0usize; mesh.vertex_count()];
        for tri in mesh.faces() {
            for &v in tri {
                corner_count[v as usize] += 1;
            }
        }
        for i in 0..mesh.vertex_count() {
            let ring = t.one_ring(i);
            let fans = t.fan_faces(i);
            let n = ring.len();
            assert_eq!(t.face_valence(i), corner_count[i], "{} v{i}", case.name);
            let faces_in_fan = if t.is_boundary(i) { n - 1 } else { n };
            for k in 0..faces_in_fan {
                let (a, b) = (ring[k], ring[(k + 1) % n]);
                let f = fans[k] as usize;
                assert!(
                    is_rotation_of(mesh.faces()[f], i as u32, a, b),
                    "{}: v{i} k={k}: face {f} = {:?} is not ({i}, {a}, {b})",
                    case.name,
                    mesh.faces()[f]
                );
            }
            if t.is_boundary(i) {
                assert_eq!(fans[n - 1], NO_VERTEX, "{} v{i}", case.name);
            }
            // Neighbours are distinct.
            let mut sorted = ring.to_vec();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), n, "{} v{i}: repeated neighbour", case.name);
        }
    }
}

#[test]
fn opposite_vertices_and_boundary_flags_match_a_brute_force_edge_map() {
    for case in common::catalogue() {
        let t = case.topology();
        let mesh = &case.mesh;
        let edges = directed_edges(mesh);
        for i in 0..mesh.vertex_count() {
            let ring = t.one_ring(i);
            let n = ring.len();
            for k in 0..n {
                let expected = if t.is_boundary(i) && k == n - 1 {
                    NO_VERTEX
                } else {
                    // Fan face (i, a, b); the face across [a, b] traverses b → a.
                    let (a, b) = (ring[k], ring[(k + 1) % n]);
                    edges.get(&(b, a)).map_or(NO_VERTEX, |&(_, z)| z)
                };
                assert_eq!(t.opposite(i)[k], expected, "{} v{i} k={k}", case.name);
            }
            // A vertex is on the boundary iff one of its edges has a face on one side only.
            let brute = mesh.faces().iter().any(|&[a, b, c]| {
                [(a, b), (b, c), (c, a)].iter().any(|&(x, y)| {
                    (x as usize == i || y as usize == i) && !edges.contains_key(&(y, x))
                })
            });
            assert_eq!(t.is_boundary(i), brute, "{} v{i}", case.name);
        }
        assert_eq!(t.is_closed(), case.closed, "{}", case.name);
    }
}

#[test]
fn boundary_loops_have_the_right_length_and_walk_boundary_edges_with_the_mesh_on_the_left() {
    let check = |mesh: &TriMesh, expected: &[usize]| {
        let t = Topology::new(mesh).unwrap();
        let edges = directed_edges(mesh);
        let lens: Vec<usize> = t.boundary_loops().iter().map(Vec::len).collect();
        assert_eq!(lens, expected);
        for lp in t.boundary_loops() {
            for k in 0..lp.len() {
                let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
                assert!(edges.contains_key(&(a, b)), "{a}→{b} is not a face edge");
                assert!(
                    !edges.contains_key(&(b, a)),
                    "{a}→{b} is not a boundary edge"
                );
            }
        }
    };
    check(&shapes::grid(6, 5), &[2 * (6 + 5)]);
    check(&shapes::jittered_grid(8, 8, 0.3, 11), &[32]);
    check(&shapes::cone(12, 4, 1.0), &[12]);
    check(&shapes::fan(7, 0.5), &[7]);
    check(&shapes::torus(1.0, 0.4, 12, 8), &[]);
    check(&shapes::icosphere(1.0, 2), &[]);
}

#[test]
fn index_out_of_range_is_a_typed_error_naming_the_face() {
    let e = TriMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2], [0, 2, 5]],
    )
    .unwrap_err();
    assert_eq!(
        e,
        Error::IndexOutOfBounds {
            face: 1,
            vertex: 5,
            vertex_count: 3
        }
    );
    assert!(e.to_string().contains("face 1") && e.to_string().contains('5'));
}

#[test]
fn non_finite_coordinates_are_typed_errors_naming_the_vertex() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = TriMesh::new(
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, bad, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap_err();
        assert_eq!(e, Error::NonFiniteCoordinate { vertex: 2 });
        assert!(e.to_string().contains("vertex 2"));
    }
    let mut mesh = shapes::tetrahedron();
    let mut p = mesh.positions().to_vec();
    p[3][1] = f64::NAN;
    assert_eq!(
        mesh.set_positions(p),
        Err(Error::NonFiniteCoordinate { vertex: 3 })
    );
}

#[test]
fn zero_area_triangles_are_reported_by_check_geometry_and_validate() {
    // The tetrahedron with vertex 3 moved to the midpoint of 1–2: face 3 = (1, 3, 2) has zero area.
    let mut positions = shapes::tetrahedron().positions().to_vec();
    positions[3] =
        beltrami::geometry::scale(beltrami::geometry::add(positions[1], positions[2]), 0.5);
    let faces = shapes::tetrahedron().faces().to_vec();
    let mesh = TriMesh::new(positions, faces).unwrap();
    let degenerate = 3; // face [1, 3, 2]
    assert_eq!(
        mesh.check_geometry(),
        Err(Error::DegenerateTriangle { face: degenerate })
    );
    let findings = validate(&mesh);
    let fatal: Vec<_> = findings
        .iter()
        .filter(|f| f.severity == Severity::Fatal)
        .collect();
    assert_eq!(fatal.len(), 1, "{findings:?}");
    assert_eq!(
        fatal[0].error,
        Some(Error::DegenerateTriangle { face: degenerate })
    );
    assert!(fatal[0].message.contains("face 3"));
    // The sliver of relative area 1e-16 is below the threshold, 1e-10 is above it.
    assert_eq!(
        common::near_degenerate(1e-16).check_geometry(),
        Err(Error::DegenerateTriangle {
            face: common::SLIVER_FACE
        })
    );
    assert_eq!(common::near_degenerate(1e-10).check_geometry(), Ok(()));
    // Operators do not fail on it: the vertices of the zero-area face are flagged.
    let t = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &t, Scheme::Meyer).unwrap();
    for v in [1, 2, 3] {
        assert_eq!(op.status()[v], VertexStatus::Degenerate, "vertex {v}");
        assert!(op.matrix().row(v).1.iter().all(|&x| x == 0.0));
    }
}

/// The tetrahedron's faces plus `extra`.
fn tetrahedron_with(extra: [u32; 3]) -> TriMesh {
    let mut faces = shapes::tetrahedron().faces().to_vec();
    faces.push(extra);
    TriMesh::new(shapes::tetrahedron().positions().to_vec(), faces).unwrap()
}

#[test]
fn duplicate_faces_are_typed_errors_naming_both_faces() {
    let mesh = tetrahedron_with([0, 1, 2]);
    let e = Topology::strict(&mesh).unwrap_err();
    assert_eq!(e, Error::DuplicateFace { face: 4, first: 0 });
    assert!(e.to_string().contains("face 4") && e.to_string().contains("face 0"));
    // A rotated copy is the same face, and so is a flipped one.
    for copy in [[2, 0, 1], [0, 2, 1], [2, 1, 0]] {
        let e = Topology::strict(&tetrahedron_with(copy)).unwrap_err();
        assert_eq!(e, Error::DuplicateFace { face: 4, first: 0 }, "{copy:?}");
    }
    // A "pillow": one triangle twice, oppositely oriented, every edge used once each way.
    let pillow = TriMesh::new(
        shapes::tetrahedron().positions()[..3].to_vec(),
        vec![[0, 1, 2], [0, 2, 1]],
    )
    .unwrap();
    assert_eq!(
        Topology::strict(&pillow).unwrap_err(),
        Error::DuplicateFace { face: 1, first: 0 }
    );
    let fatal = validate(&mesh);
    assert_eq!(fatal.len(), 1);
    assert_eq!(fatal[0].severity, Severity::Fatal);
    assert_eq!(
        fatal[0].error,
        Some(Error::DuplicateFace { face: 4, first: 0 })
    );
}

#[test]
fn three_faces_on_an_edge_are_a_non_manifold_edge() {
    let positions = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.5, 1.0, 0.0],
        [0.5, -1.0, 0.0],
        [0.5, 0.0, 1.0],
    ];
    let mesh = TriMesh::new(positions, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]).unwrap();
    let e = Topology::strict(&mesh).unwrap_err();
    assert_eq!(e, Error::NonManifoldEdge { a: 0, b: 1 });
    assert!(e.to_string().contains("(0, 1)"));
}

#[test]
fn faces_traversing_an_edge_the_same_way_are_inconsistently_oriented() {
    let positions = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.5, 1.0, 0.0],
        [0.5, -1.0, 0.0],
    ];
    let mesh = TriMesh::new(positions, vec![[0, 1, 2], [0, 1, 3]]).unwrap();
    let e = Topology::strict(&mesh).unwrap_err();
    assert_eq!(
        e,
        Error::InconsistentOrientation {
            a: 0,
            b: 1,
            other: 0,
            face: 1
        }
    );
    // A flipped face of a closed mesh.
    let mut faces = shapes::icosphere(1.0, 1).faces().to_vec();
    faces[7] = [faces[7][0], faces[7][2], faces[7][1]];
    let mesh = TriMesh::new(shapes::icosphere(1.0, 1).positions().to_vec(), faces).unwrap();
    match Topology::strict(&mesh).unwrap_err() {
        Error::InconsistentOrientation { other, face, .. } => {
            assert!(other == 7 || face == 7, "faces {other}, {face}");
        }
        e => panic!("unexpected {e:?}"),
    }
}

#[test]
fn two_fans_sharing_a_vertex_are_a_non_manifold_vertex() {
    let mesh = common::non_manifold_vertex();
    let e = Topology::strict(&mesh).unwrap_err();
    assert_eq!(e, Error::NonManifoldVertex { vertex: 0, fans: 2 });
    assert!(e.to_string().contains("vertex 0"));
    let findings = validate(&mesh);
    assert_eq!(findings.len(), 1);
    assert_eq!(findings[0].error, Some(e));
    // Two open fans (a bow-tie of two triangles) are caught too.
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
    assert!(matches!(
        Topology::strict(&bowtie),
        Err(Error::NonManifoldVertex { vertex: 0, .. })
    ));
}

#[test]
fn empty_meshes_are_typed_errors() {
    assert_eq!(
        TriMesh::new(vec![], vec![]),
        Err(Error::EmptyMesh {
            vertices: 0,
            faces: 0
        })
    );
    assert_eq!(
        TriMesh::new(vec![[0.0; 3]; 4], vec![]),
        Err(Error::EmptyMesh {
            vertices: 4,
            faces: 0
        })
    );
}

#[test]
fn repeated_vertices_in_a_face_are_typed_errors() {
    let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    for (face, vertex) in [([0, 0, 1], 0), ([1, 2, 1], 1), ([2, 0, 0], 0)] {
        assert_eq!(
            TriMesh::new(p.clone(), vec![[0, 1, 2], face]),
            Err(Error::RepeatedVertex { face: 1, vertex }),
            "{face:?}"
        );
    }
}

#[test]
fn isolated_vertices_are_a_note_and_flagged_by_operators() {
    let mut positions = shapes::icosphere(1.0, 1).positions().to_vec();
    let faces = shapes::icosphere(1.0, 1).faces().to_vec();
    positions.push([5.0, 5.0, 5.0]);
    let lonely = positions.len() - 1;
    let mesh = TriMesh::new(positions, faces).unwrap();
    let findings = validate(&mesh);
    assert_eq!(findings.len(), 1, "{findings:?}");
    assert_eq!(findings[0].severity, Severity::Note);
    assert_eq!(findings[0].error, None);
    assert!(findings[0].message.contains(&lonely.to_string()));
    let t = Topology::new(&mesh).unwrap();
    assert_eq!(t.isolated(), &[lonely as u32]);
    assert!(t.is_closed(), "an isolated vertex is not a boundary loop");
    let op = assemble(&mesh, &t, Scheme::Meyer).unwrap();
    assert_eq!(op.status()[lonely], VertexStatus::Isolated);
    assert!(op.status()[..lonely].iter().all(|s| s.is_valid()));
}

#[test]
fn valid_catalogue_meshes_have_no_findings() {
    for case in common::catalogue() {
        assert!(validate(&case.mesh).is_empty(), "{}", case.name);
    }
}

#[test]
fn k_ring_matches_breadth_first_search() {
    let mesh = shapes::jittered_torus(1.0, 0.4, 16, 10, 0.3, 3);
    let t = Topology::new(&mesh).unwrap();
    let mut scratch = vec![false; mesh.vertex_count()];
    let mut out = Vec::new();
    for i in [0usize, 17, 101] {
        for rings in 1..=3 {
            t.k_ring(i, rings, &mut scratch, &mut out);
            // Independent: distances by repeated relaxation over the face list.
            let mut dist = vec![usize::MAX; mesh.vertex_count()];
            dist[i] = 0;
            for _ in 0..rings {
                let snapshot = dist.clone();
                for &[a, b, c] in mesh.faces() {
                    for (x, y) in [(a, b), (b, c), (c, a), (b, a), (c, b), (a, c)] {
                        let d = snapshot[x as usize].saturating_add(1);
                        if d < dist[y as usize] {
                            dist[y as usize] = d;
                        }
                    }
                }
            }
            let mut expected: Vec<u32> = (0..mesh.vertex_count())
                .filter(|&v| v != i && dist[v] <= rings)
                .map(|v| v as u32)
                .collect();
            let mut got = out.clone();
            got.sort_unstable();
            expected.sort_unstable();
            assert_eq!(got, expected, "vertex {i}, {rings} rings");
            assert!(scratch.iter().all(|&s| !s));
        }
    }
}
