//! `TriMesh` and `Topology` from arbitrary arrays: construction either fails with a typed error or
//! gives connectivity that is what the docs say it is (ordered fans made of the mesh's own faces,
//! boundary flags and loops that agree, the vertex across each ring edge in range).
#![no_main]

use std::collections::HashSet;

use arbitrary::Arbitrary;
use beltrami::mesh::{validate, NO_VERTEX};
use beltrami::{Topology, TriMesh};
use beltrami_fuzz::SmallMesh;
use libfuzzer_sys::fuzz_target;

#[derive(Debug, Arbitrary)]
enum Input {
    /// Flat arrays as the C ABI passes them: any lengths, any values.
    Flat {
        coordinates: Vec<f64>,
        indices: Vec<u32>,
    },
    /// A damaged shape (most of these are manifold, so the topology checks run).
    Shape(SmallMesh),
}

fuzz_target!(|input: Input| {
    let mesh = match input {
        Input::Flat {
            coordinates,
            indices,
        } => match TriMesh::from_flat(&coordinates, &indices) {
            Ok(mesh) => mesh,
            Err(_) => return,
        },
        Input::Shape(shape) => match shape.mesh() {
            Some(mesh) => mesh,
            None => return,
        },
    };
    let _ = validate(&mesh);
    let _ = mesh.check_geometry();
    // Any soup with valid indices gets a topology; a manifold one (the strict checks pass) must
    // get exactly the manifold connectivity, and the others keep their defects to their vertices.
    let t = Topology::new(&mesh).expect("valid indices and finite coordinates");
    if Topology::strict(&mesh).is_ok() {
        assert!(t.defects().is_empty(), "defects on a manifold mesh");
        check(&mesh, &t);
    } else {
        check_soup(&mesh, &t);
    }
});

/// What holds on any soup: rings of distinct in-range neighbours, and the fan structure of every
/// vertex that is not flagged non-manifold.
fn check_soup(mesh: &TriMesh, t: &Topology) {
    let n = mesh.vertex_count();
    assert_eq!(t.vertex_count(), n);
    for i in 0..n {
        let ring = t.one_ring(i);
        let distinct: HashSet<u32> = ring.iter().copied().collect();
        assert_eq!(distinct.len(), ring.len(), "v{i}: repeated neighbour");
        assert!(ring.iter().all(|&j| (j as usize) < n && j as usize != i));
        if t.is_non_manifold(i) {
            let fans = t.fans(i).expect("a non-manifold vertex keeps its fans");
            assert!(!fans.is_empty(), "v{i}: no fans");
            continue;
        }
        let fan = t.fan_faces(i);
        assert_eq!(fan.len(), ring.len(), "v{i}: fan faces");
        for &f in fan {
            assert!(
                f == NO_VERTEX || (f as usize) < mesh.face_count(),
                "v{i}: face {f}"
            );
        }
    }
}

/// A face up to rotation of its corners (orientation kept).
fn key(f: [u32; 3]) -> [u32; 3] {
    let r = (0..3).min_by_key(|&k| f[k]).unwrap();
    [f[r], f[(r + 1) % 3], f[(r + 2) % 3]]
}

/// How many faces hold the directed edge a → b.
fn directed(mesh: &TriMesh, a: u32, b: u32) -> usize {
    mesh.faces()
        .iter()
        .filter(|f| (0..3).any(|k| f[k] == a && f[(k + 1) % 3] == b))
        .count()
}

fn check(mesh: &TriMesh, t: &Topology) {
    let n = mesh.vertex_count();
    assert_eq!(t.vertex_count(), n);
    let faces: HashSet<[u32; 3]> = mesh.faces().iter().map(|&f| key(f)).collect();
    assert_eq!(faces.len(), mesh.face_count(), "duplicate faces passed");
    let mut used = vec![false; n];
    for f in mesh.faces() {
        for &v in f {
            used[v as usize] = true;
        }
    }
    let isolated: Vec<u32> = (0..n as u32).filter(|&i| !used[i as usize]).collect();
    assert_eq!(t.isolated(), &isolated[..]);
    let mut corners = 0;
    for i in 0..n {
        let ring = t.one_ring(i);
        let fan = t.fan_faces(i);
        let opposite = t.opposite(i);
        assert_eq!(ring.len(), t.valence(i));
        assert_eq!(fan.len(), ring.len());
        assert_eq!(opposite.len(), ring.len());
        let distinct: HashSet<u32> = ring.iter().copied().collect();
        assert_eq!(distinct.len(), ring.len(), "v{i}: repeated neighbour");
        assert!(ring.iter().all(|&j| (j as usize) < n && j as usize != i));
        let open = t.is_boundary(i);
        if !used[i] {
            assert!(ring.is_empty() && open, "isolated v{i}");
            continue;
        }
        let fan_len = if open { ring.len() - 1 } else { ring.len() };
        assert_eq!(t.face_valence(i), fan_len);
        corners += fan_len;
        for k in 0..ring.len() {
            if k == fan_len {
                assert_eq!(fan[k], NO_VERTEX, "v{i}: open fan's last face");
                continue;
            }
            let f = [i as u32, ring[k], ring[(k + 1) % ring.len()]];
            assert!(
                faces.contains(&key(f)),
                "v{i}: fan face {f:?} not in the mesh"
            );
            let face = mesh.faces()[fan[k] as usize];
            assert_eq!(key(face), key(f), "v{i}: fan face index {}", fan[k]);
            assert!(opposite[k] == NO_VERTEX || (opposite[k] as usize) < n);
        }
    }
    assert_eq!(corners, 3 * mesh.face_count(), "every corner in one fan");
    let mut on_loops = 0;
    for lp in t.boundary_loops() {
        assert!(lp.len() >= 3, "a boundary loop of {} vertices", lp.len());
        for (k, &a) in lp.iter().enumerate() {
            let b = lp[(k + 1) % lp.len()];
            assert!(
                t.is_boundary(a as usize),
                "loop vertex {a} not on the boundary"
            );
            // The mesh is on the left of a → b: the edge is a face's, and no face has b → a.
            assert_eq!(
                directed(mesh, a, b),
                1,
                "loop edge {a} → {b}: faces on its left"
            );
            assert_eq!(
                directed(mesh, b, a),
                0,
                "loop edge {a} → {b}: faces on its right"
            );
        }
        on_loops += lp.len();
    }
    let boundary_used = (0..n).filter(|&i| used[i] && t.is_boundary(i)).count();
    assert_eq!(
        on_loops, boundary_used,
        "boundary loops cover the boundary vertices once"
    );
    let mut scratch = vec![false; n];
    let mut out = Vec::new();
    for i in 0..n.min(8) {
        t.k_ring(i, 2, &mut scratch, &mut out);
        assert!(scratch.iter().all(|&s| !s), "k_ring left scratch dirty");
        assert!(out.iter().all(|&j| j as usize != i));
    }
}
