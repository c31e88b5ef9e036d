//! OpenMesh's readers and writers through `bridges::openmesh`: round trips in every format, files
//! exchanged with beltrami's own readers and writers, and scalars kept as `.om` vertex properties.
#![cfg(feature = "openmesh")]

use std::path::PathBuf;

use beltrami::bridges::openmesh::{self, Encoding};
use beltrami::{shapes, Error, TriMesh};

/// A scratch directory of its own per test, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("beltrami-openmesh-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    fn file(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn meshes() -> Vec<(&'static str, TriMesh)> {
    let grid = shapes::jittered_grid(6, 5, 0.3, 2);
    let lifted = grid
        .positions()
        .iter()
        .map(|p| [p[0] * 0.1, p[1] * 0.1, (p[0] * 0.37).sin() / 3.0])
        .collect();
    vec![
        (
            "jittered torus",
            shapes::jittered_torus(1.0, 0.4, 10, 7, 0.3, 1),
        ),
        (
            "open lifted grid",
            TriMesh::new(lifted, grid.faces().to_vec()).unwrap(),
        ),
        ("icosphere", shapes::icosphere(1.7, 2)),
    ]
}

/// Faces with their corners rotated so the smallest index comes first (readers may start a
/// triangle at another corner).
fn canonical(faces: &[[u32; 3]]) -> Vec<[u32; 3]> {
    faces
        .iter()
        .map(|&f| {
            let k = (0..3).min_by_key(|&k| f[k]).unwrap();
            [f[k], f[(k + 1) % 3], f[(k + 2) % 3]]
        })
        .collect()
}

/// `m` with every coordinate rounded to the nearest `f32`: what OpenMesh's OBJ, OFF, PLY and STL
/// writers store.
fn single(m: &TriMesh) -> TriMesh {
    let p = m
        .positions()
        .iter()
        .map(|p| p.map(|x| x as f32 as f64))
        .collect();
    TriMesh::new(p, m.faces().to_vec()).unwrap()
}

/// Same vertices (bit for bit) in the same order and the same oriented triangles.
fn assert_same(a: &TriMesh, b: &TriMesh, what: &str) {
    assert_eq!(a.vertex_count(), b.vertex_count(), "{what}: vertex counts");
    if let Some(v) = (0..a.vertex_count()).find(|&v| a.positions()[v] != b.positions()[v]) {
        panic!(
            "{what}: vertex {v} is {:?}, expected {:?}",
            b.positions()[v],
            a.positions()[v]
        );
    }
    assert_eq!(canonical(a.faces()), canonical(b.faces()), "{what}: faces");
}

/// Same oriented triangles as sets of corner positions, bit for bit (for STL, which has no shared
/// vertices: readers weld corners, so vertex order may differ).
fn assert_same_geometry(a: &TriMesh, b: &TriMesh, what: &str) {
    assert_close_geometry(a, b, 0.0, what)
}

/// As [`assert_same_geometry`], each coordinate to `rel` relative distance.
fn assert_close_geometry(a: &TriMesh, b: &TriMesh, rel: f64, what: &str) {
    let key = |m: &TriMesh| {
        let p = m.positions();
        let mut tris: Vec<[[f64; 3]; 3]> = m
            .faces()
            .iter()
            .map(|&f| {
                let k = (0..3)
                    .min_by(|&i, &j| p[f[i] as usize].partial_cmp(&p[f[j] as usize]).unwrap())
                    .unwrap();
                [0, 1, 2].map(|d| p[f[(k + d) % 3] as usize])
            })
            .collect();
        tris.sort_by(|x, y| x.partial_cmp(y).unwrap());
        tris
    };
    let (ka, kb) = (key(a), key(b));
    assert_eq!(ka.len(), kb.len(), "{what}: face counts");
    let close = |x: &[[f64; 3]; 3], y: &[[f64; 3]; 3]| {
        (0..9).all(|k| {
            let (p, q) = (x[k / 3][k % 3], y[k / 3][k % 3]);
            (p - q).abs() <= rel * p.abs()
        })
    };
    if let Some(k) = (0..ka.len()).find(|&k| !close(&ka[k], &kb[k])) {
        panic!("{what}: triangle {:?} vs {:?}", ka[k], kb[k]);
    }
}

#[test]
fn round_trips_through_openmesh_in_every_format() {
    let dir = Scratch::new("round-trip");
    let formats = [
        ("obj", Encoding::Text),
        ("off", Encoding::Text),
        ("ply", Encoding::Text),
        ("ply", Encoding::Binary),
        ("om", Encoding::Binary),
    ];
    for (name, mesh) in meshes() {
        for (ext, encoding) in formats {
            let path = dir.file(&format!("m-{encoding:?}.{ext}"));
            openmesh::write_with(&path, &mesh, encoding, &[]).unwrap();
            let back = openmesh::read(&path).unwrap();
            let expected = if ext == "om" {
                mesh.clone()
            } else {
                single(&mesh)
            };
            assert_same(&expected, &back, &format!("{name} as {ext} {encoding:?}"));
        }
        for encoding in [Encoding::Text, Encoding::Binary] {
            let path = dir.file(&format!("m-{encoding:?}.stl"));
            openmesh::write_with(&path, &mesh, encoding, &[]).unwrap();
            let back = openmesh::read(&path).unwrap();
            assert_eq!(
                back.vertex_count(),
                mesh.vertex_count(),
                "{name}: STL welds corners"
            );
            assert_same_geometry(
                &single(&mesh),
                &back,
                &format!("{name} as STL {encoding:?}"),
            );
        }
    }
}

/// Every coordinate of `b` is `a`'s, or `a`'s rounded to `f32` (relative difference at most 2⁻²⁴):
/// what a reader that parses single precision gives back.
fn assert_close_single(a: &[[f64; 3]], b: &[[f64; 3]], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: vertex counts");
    for (v, (p, q)) in a.iter().zip(b).enumerate() {
        for d in 0..3 {
            let bound = p[d].abs() * 2f64.powi(-24) + 1e-44;
            assert!(
                (p[d] - q[d]).abs() <= bound,
                "{what}: vertex {v}: {q:?} vs {p:?}"
            );
        }
    }
}

/// Every coordinate of `b` is within `rel` relative distance of `a`'s; returns the largest seen.
fn assert_relatively_close(a: &[[f64; 3]], b: &[[f64; 3]], rel: f64, what: &str) -> f64 {
    assert_eq!(a.len(), b.len(), "{what}: vertex counts");
    let mut worst = 0.0f64;
    for (v, (p, q)) in a.iter().zip(b).enumerate() {
        for d in 0..3 {
            let dist = (p[d] - q[d]).abs() / p[d].abs().max(f64::MIN_POSITIVE);
            assert!(dist <= rel, "{what}: vertex {v}: {q:?} vs {p:?}");
            worst = worst.max(dist);
        }
    }
    worst
}

/// OpenMesh's files read by beltrami's readers, and beltrami's files read by OpenMesh.
#[cfg(feature = "io")]
#[test]
fn files_are_exchanged_with_beltrami_io() {
    use beltrami::io;
    let dir = Scratch::new("exchange");
    for (name, mesh) in meshes() {
        for (ext, encoding) in [
            ("obj", Encoding::Text),
            ("off", Encoding::Text),
            ("ply", Encoding::Text),
            ("ply", Encoding::Binary),
        ] {
            let path = dir.file(&format!("om-{encoding:?}.{ext}"));
            openmesh::write_with(&path, &mesh, encoding, &[]).unwrap();
            let ours = io::read(&path).unwrap();
            let what = format!("{name}: OpenMesh {ext} {encoding:?} → io");
            if ext == "obj" {
                // tobj's number parser is not correctly rounded: a 17-digit decimal may come back
                // some units in the last place off (10 seen).
                let rel = assert_relatively_close(
                    single(&mesh).positions(),
                    ours.positions(),
                    64.0 * f64::EPSILON,
                    &what,
                );
                eprintln!("{what}: relative error at most {rel:.1e}");
                assert_eq!(canonical(mesh.faces()), canonical(ours.faces()), "{what}");
            } else {
                assert_same(&single(&mesh), &ours, &what);
            }

            let path = dir.file(&format!("io.{ext}"));
            io::write(&path, &mesh).unwrap();
            let theirs = openmesh::read(&path).unwrap();
            let what = format!("{name}: io {ext} → OpenMesh");
            assert_close_single(mesh.positions(), theirs.positions(), &what);
            assert_eq!(canonical(mesh.faces()), canonical(theirs.faces()), "{what}");
        }
        for encoding in [Encoding::Text, Encoding::Binary] {
            let path = dir.file(&format!("om-{encoding:?}.stl"));
            openmesh::write_with(&path, &mesh, encoding, &[]).unwrap();
            let ours = io::read(&path).unwrap();
            let what = format!("{name}: OpenMesh STL {encoding:?} → io");
            match encoding {
                // OpenMesh's text STL has 10 significant digits (its float reader hides that).
                Encoding::Text => assert_close_geometry(&single(&mesh), &ours, 1e-9, &what),
                Encoding::Binary => assert_same_geometry(&single(&mesh), &ours, &what),
            }
        }
        // beltrami's STL is binary, single precision: OpenMesh reads back exactly those floats.
        let path = dir.file("io.stl");
        io::write(&path, &mesh).unwrap();
        let theirs = openmesh::read(&path).unwrap();
        assert_same_geometry(
            &single(&mesh),
            &theirs,
            &format!("{name}: io STL → OpenMesh"),
        );
    }
}

/// OpenMesh's PLY writer stores persistent properties as `double` vertex properties, which
/// beltrami's PLY reader returns bit for bit.
#[cfg(feature = "io")]
#[test]
fn ply_properties_written_by_openmesh_are_read_by_beltrami_io() {
    let dir = Scratch::new("ply-properties");
    let mesh = shapes::icosphere(1.0, 2);
    let height: Vec<f64> = mesh.positions().iter().map(|p| p[2] / 3.0).collect();
    for encoding in [Encoding::Text, Encoding::Binary] {
        let path = dir.file(&format!("h-{encoding:?}.ply"));
        openmesh::write_with(&path, &mesh, encoding, &[("height", height.as_slice())]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let ply = beltrami::io::read_ply_with_properties(&bytes[..]).unwrap();
        assert_eq!(ply.scalar("height"), Some(&height[..]), "{encoding:?}");
        assert_same(&single(&mesh), &ply.mesh, &format!("PLY {encoding:?}"));
    }
}

/// Computed scalars written as persistent vertex properties of an `.om` file come back bit for bit
/// through OpenMesh's reader; a property that was not written is reported absent.
#[test]
fn scalars_persist_as_om_vertex_properties() {
    use beltrami::{assemble, curvature, Scheme, Topology};
    let dir = Scratch::new("properties");
    let mesh = shapes::jittered_torus(1.0, 0.4, 12, 8, 0.2, 5);
    let topology = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &topology, Scheme::Meyer).unwrap();
    let h = curvature::mean_curvature(&mesh, &topology, &op).unwrap();
    let index: Vec<f64> = (0..mesh.vertex_count())
        .map(|i| i as f64 * 0.5 - 3.0)
        .collect();
    let path = dir.file("curvature.om");
    openmesh::write_with(
        &path,
        &mesh,
        Encoding::Binary,
        &[
            ("mean_curvature", h.as_slice()),
            ("index", index.as_slice()),
        ],
    )
    .unwrap();
    let (back, props) =
        openmesh::read_with_scalars(&path, &["index", "mean_curvature", "absent"]).unwrap();
    assert_same(&mesh, &back, "om with properties");
    assert_eq!(props[0].as_deref(), Some(&index[..]));
    assert_eq!(props[1].as_deref(), Some(&h[..]));
    assert_eq!(props[2], None);
    // Formats without custom properties carry none.
    let obj = dir.file("curvature.obj");
    openmesh::write_with(
        &obj,
        &mesh,
        Encoding::Text,
        &[("mean_curvature", h.as_slice())],
    )
    .unwrap();
    let (_, props) = openmesh::read_with_scalars(&obj, &["mean_curvature"]).unwrap();
    assert_eq!(props[0], None);
}

#[test]
fn failures_are_typed_errors() {
    let dir = Scratch::new("errors");
    let mesh = shapes::icosphere(1.0, 1);
    assert!(matches!(
        openmesh::read(dir.file("missing.obj")),
        Err(Error::Io { .. })
    ));
    assert!(matches!(
        openmesh::write(dir.file("mesh.unknown-format"), &mesh),
        Err(Error::Io { .. })
    ));
    assert!(matches!(
        openmesh::write_with(
            dir.file("m.om"),
            &mesh,
            Encoding::Binary,
            &[("short", &[1.0][..])]
        ),
        Err(Error::LengthMismatch {
            expected: 42,
            found: 1,
            ..
        })
    ));
    assert!(matches!(
        openmesh::write_with(
            dir.file("m.om"),
            &mesh,
            Encoding::Binary,
            &[("bad\0name", &[0.0; 42][..])]
        ),
        Err(Error::InvalidOption { .. })
    ));
    // OpenMesh's .om writer would silently skip a name of the form "x:...".
    assert!(matches!(
        openmesh::write_with(
            dir.file("m.om"),
            &mesh,
            Encoding::Binary,
            &[("v:curvature", &[0.0; 42][..])]
        ),
        Err(Error::InvalidOption { .. })
    ));
    // Three triangles on one edge: OpenMesh's half-edge structure refuses the third.
    let fin = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, -1.0, 0.0],
            [0.5, 0.0, 1.0],
        ],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    )
    .unwrap();
    match openmesh::write(dir.file("fin.obj"), &fin) {
        Err(Error::External { library, message }) => {
            assert_eq!(library, "OpenMesh");
            assert!(message.contains("face 2"), "{message}");
        }
        other => panic!("expected a rejected face, got {other:?}"),
    }
    // A malformed file is an error, not a panic or an empty mesh.
    let junk = dir.file("junk.off");
    std::fs::write(&junk, "OFF\n3 1 0\n0 0 0\n1 0\n").unwrap();
    assert!(openmesh::read(&junk).is_err());
}
