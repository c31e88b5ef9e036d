//! The shared test catalogue: small meshes built in code that every operator and topology test runs
//! over (the idea of geometry-central's `MeshAssetSuite`). Most come from `beltrami::shapes`; the
//! pathological ones (a sliver, a bow-tie vertex) are built here because no shape generator should
//! produce them.
#![allow(dead_code)] // each test binary uses a different part of the catalogue

use beltrami::geometry::{add, scale, sub};
use beltrami::{shapes, Topology, TriMesh};

/// One catalogue mesh with the facts tests need about it.
pub struct Case {
    /// A short name for failure messages.
    pub name: String,
    /// The mesh.
    pub mesh: TriMesh,
    /// Every vertex lies in the plane z = 0 (linear functions must be reproduced there).
    pub planar: bool,
    /// The mesh has no boundary.
    pub closed: bool,
}

impl Case {
    fn new(name: impl Into<String>, mesh: TriMesh, planar: bool, closed: bool) -> Self {
        Self {
            name: name.into(),
            mesh,
            planar,
            closed,
        }
    }

    /// The topology (catalogue meshes are all manifold).
    pub fn topology(&self) -> Topology {
        Topology::new(&self.mesh).unwrap_or_else(|e| panic!("{}: {e}", self.name))
    }
}

/// Every manifold catalogue mesh: tetrahedron, fans of valence 3–10 (flat and raised), flat grids
/// (regular and jittered), an open cone, icospheres, a UV sphere, a torus, a jittered torus and the
/// near-degenerate sliver mesh.
pub fn catalogue() -> Vec<Case> {
    let mut cases = vec![Case::new("tetrahedron", shapes::tetrahedron(), false, true)];
    for valence in 3..=10 {
        cases.push(Case::new(
            format!("flat fan {valence}"),
            shapes::fan(valence, 0.0),
            true,
            false,
        ));
        cases.push(Case::new(
            format!("raised fan {valence}"),
            shapes::fan(valence, 0.5),
            false,
            false,
        ));
    }
    cases.push(Case::new("grid 6x5", shapes::grid(6, 5), true, false));
    cases.push(Case::new(
        "jittered grid 8x8",
        shapes::jittered_grid(8, 8, 0.3, 11),
        true,
        false,
    ));
    cases.push(Case::new("cone", shapes::cone(12, 4, 1.0), false, false));
    for level in 0..=2 {
        cases.push(Case::new(
            format!("icosphere {level}"),
            shapes::icosphere(1.5, level),
            false,
            true,
        ));
    }
    cases.push(Case::new(
        "uv sphere",
        shapes::uv_sphere(1.0, 16, 10),
        false,
        true,
    ));
    cases.push(Case::new(
        "torus",
        shapes::torus(1.0, 0.4, 24, 12),
        false,
        true,
    ));
    cases.push(Case::new(
        "jittered torus",
        shapes::jittered_torus(1.0, 0.4, 24, 12, 0.3, 5),
        false,
        true,
    ));
    cases.push(Case::new("sliver", near_degenerate(1e-10), false, true));
    cases
}

/// A closed mesh (an icosphere of level 1) in which face 0 `(a, b, c)` is split 1-to-3 at a point `m`
/// a fraction `relative` of the way from the midpoint of `ab` towards `c`: the face `(a, b, m)` is a
/// sliver whose area is `relative` times that of the face it came from. With `relative = 1e-10` it is
/// near-degenerate but above [`beltrami::geometry::is_degenerate`]'s threshold (cotangents ~1e10);
/// with `1e-16` it is below it.
pub fn near_degenerate(relative: f64) -> TriMesh {
    let base = shapes::icosphere(1.0, 1);
    let (mut positions, mut faces) = base.into_parts();
    let [a, b, c] = faces[0];
    let mid = scale(add(positions[a as usize], positions[b as usize]), 0.5);
    let m = add(mid, scale(sub(positions[c as usize], mid), relative));
    positions.push(m);
    let m = (positions.len() - 1) as u32;
    faces[0] = [a, b, m];
    faces.push([b, c, m]);
    faces.push([c, a, m]);
    TriMesh::new(positions, faces).expect("the sliver mesh is a valid TriMesh")
}

/// The index of the sliver face in [`near_degenerate`].
pub const SLIVER_FACE: usize = 0;

/// Two closed fans (valence 5 and 6, in different planes) sharing their centre vertex 0: a valid
/// `TriMesh` whose vertex 0 is non-manifold (a "bow-tie").
pub fn non_manifold_vertex() -> TriMesh {
    let mut positions = vec![[0.0, 0.0, 0.0]];
    let mut faces = Vec::new();
    // Fan A in the plane z = 0, fan B in the plane x = 0, shifted so no neighbour is shared.
    for (valence, plane) in [(5usize, 0usize), (6, 1)] {
        let first = positions.len() as u32;
        for k in 0..valence {
            let t = 2.0 * std::f64::consts::PI * k as f64 / valence as f64;
            let (u, v) = (t.cos(), t.sin());
            positions.push(if plane == 0 {
                [u, v, 0.0]
            } else {
                [0.0, u, v + 2.0]
            });
        }
        // Each fan closes around vertex 0; the fans share no other vertex.
        for k in 0..valence as u32 {
            faces.push([0, first + k, first + (k + 1) % valence as u32]);
        }
    }
    TriMesh::new(positions, faces).expect("the bow-tie mesh is a valid TriMesh")
}

/// A rigid motion: rotation by `angle` about the unit `axis` (Rodrigues), then translation by `t`.
pub fn rigid_motion(m: &TriMesh, axis: [f64; 3], angle: f64, t: [f64; 3]) -> TriMesh {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    let r = [
        [
            c + x * x * (1.0 - c),
            x * y * (1.0 - c) - z * s,
            x * z * (1.0 - c) + y * s,
        ],
        [
            y * x * (1.0 - c) + z * s,
            c + y * y * (1.0 - c),
            y * z * (1.0 - c) - x * s,
        ],
        [
            z * x * (1.0 - c) - y * s,
            z * y * (1.0 - c) + x * s,
            c + z * z * (1.0 - c),
        ],
    ];
    let positions = m
        .positions()
        .iter()
        .map(|p| {
            let q = [0, 1, 2].map(|k| r[k][0] * p[0] + r[k][1] * p[1] + r[k][2] * p[2]);
            add(q, t)
        })
        .collect();
    TriMesh::new(positions, m.faces().to_vec()).expect("a moved mesh is valid")
}

/// The mesh scaled uniformly by `s` about the origin.
pub fn scaled(m: &TriMesh, s: f64) -> TriMesh {
    shapes::scaled(m, [s, s, s])
}

/// Median of a slice (sorted copy); NaN for an empty one.
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    s[s.len() / 2]
}
