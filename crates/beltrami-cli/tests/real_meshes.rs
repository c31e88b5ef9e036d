//! CGAL's data set, every mesh of it, through the command line as a new user would run it.
//!
//! `scripts/test` unpacks the data set into `target/` and sets `BELTRAMI_CGAL_DATA` to its `data/`
//! directory; without the variable these tests print why and pass.

use std::path::{Path, PathBuf};
use std::process::Command;

use beltrami::{assemble, curvature, Scheme, Topology, TriMesh};

fn data() -> Option<PathBuf> {
    match std::env::var_os("BELTRAMI_CGAL_DATA") {
        Some(d) => Some(PathBuf::from(d)),
        None => {
            eprintln!("BELTRAMI_CGAL_DATA is not set (scripts/test sets it): skipped");
            None
        }
    }
}

fn beltrami(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_beltrami"))
        .args(args)
        .output()
        .expect("the beltrami binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

/// The files of `data/meshes/` that hold no faces: point clouds, which must give the empty-mesh
/// error like those of `data/points_3/`.
const POINT_CLOUDS: &[&str] = &["b9.ply"];

/// `vertex,valid,hx,hy,hz,mean_curvature,gaussian_curvature,k1,k2,d1x..d2z` rows: (vertices,
/// valid, all finite).
fn read_csv(path: &Path) -> (usize, usize, bool) {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut rows, mut valid, mut finite) = (0, 0, true);
    for line in text.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 15, "{line}");
        rows += 1;
        valid += usize::from(fields[1] == "1");
        finite &= fields[2..]
            .iter()
            .all(|x| x.parse::<f64>().is_ok_and(f64::is_finite));
    }
    (rows, valid, finite)
}

/// The vertices that could be valid in any scheme: used by some face, and not on a true boundary.
fn interior_vertices(mesh: &TriMesh) -> usize {
    let t = Topology::new(mesh).unwrap();
    (0..mesh.vertex_count())
        .filter(|&i| {
            t.valence(i) > 0
                && (!t.is_boundary(i) || (t.is_non_manifold(i) && !t.non_manifold_on_boundary(i)))
        })
        .count()
}

#[test]
fn every_cgal_mesh_runs_through_info_curvature_and_smooth() {
    let Some(data) = data() else { return };
    let out = std::env::temp_dir().join(format!("beltrami-real-meshes-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let csv = out.join("h.csv");
    let smoothed = out.join("smoothed.off");
    let (mut meshes, mut below) = (0, Vec::new());
    for path in files(&data.join("meshes")) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let p = path.to_str().unwrap();
        if POINT_CLOUDS.contains(&name.as_str()) {
            let (code, _, err) = beltrami(&["info", p]);
            assert_eq!(code, 1, "{name}");
            assert!(err.contains("the mesh is empty"), "{name}: {err}");
            continue;
        }
        meshes += 1;
        let (code, stdout, err) = beltrami(&["info", p]);
        assert_eq!(code, 0, "info {name}: {err}");
        let mesh = beltrami::io::read(&path).unwrap();
        // The edge count is the number of distinct vertex pairs joined by a face.
        let mut edges = std::collections::HashSet::new();
        for t in mesh.faces() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.insert((a.min(b), a.max(b)));
            }
        }
        let field = |key: &str| -> i64 {
            let line = stdout
                .lines()
                .find(|l| l.starts_with(key))
                .unwrap_or_else(|| panic!("{name}: no {key}"));
            line[key.len()..].trim().parse().unwrap()
        };
        assert_eq!(field("edges "), edges.len() as i64, "{name}");
        let dropped = Topology::new(&mesh).unwrap().dropped_faces().len();
        assert_eq!(
            field("euler characteristic "),
            mesh.vertex_count() as i64 - edges.len() as i64 + (mesh.face_count() - dropped) as i64,
            "{name}"
        );
        let interior = interior_vertices(&mesh);
        // Defects the command line's orientation repair leaves: the meshes the 90% rule is for.
        let repaired = beltrami::mesh::repair::orient(&mesh).0;
        let defective = !Topology::new(&repaired).unwrap().defects().is_empty();
        for scheme in ["meyer", "fitting", "auto"] {
            let (code, _, err) = beltrami(&[
                "curvature",
                p,
                "--scheme",
                scheme,
                "--csv",
                csv.to_str().unwrap(),
            ]);
            assert_eq!(code, 0, "curvature --scheme {scheme} {name}: {err}");
            assert!(!err.contains("panicked"), "{name}: {err}");
            let (rows, valid, finite) = read_csv(&csv);
            assert!(finite, "{scheme} {name}: non-finite output");
            assert!(rows >= mesh.vertex_count(), "{scheme} {name}");
            eprintln!(
                "{name} {scheme}: {valid} of {} vertices valid ({interior} not on the boundary){}",
                mesh.vertex_count(),
                if defective { ", with defects" } else { "" }
            );
            // Defects are local: at least 90% of the vertices that could be valid are.
            if defective && valid * 10 < interior * 9 {
                below.push(format!("{name} {scheme}: {valid}/{interior}"));
            }
        }
        // One step of the default smoothing (a mesh where nothing can move is written unchanged).
        let (code, _, err) = beltrami(&[
            "smooth",
            p,
            "-o",
            smoothed.to_str().unwrap(),
            "--steps",
            "1",
        ]);
        assert_eq!(code, 0, "smooth {name}: {err}");
        let after = beltrami::io::read(&smoothed).unwrap();
        assert!(after
            .positions()
            .iter()
            .all(|p| p.iter().all(|c| c.is_finite())));
    }
    assert!(meshes >= 139, "only {meshes} meshes");
    assert!(below.is_empty(), "fewer than 90% valid: {below:#?}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn point_clouds_give_the_empty_mesh_error() {
    let Some(data) = data() else { return };
    let mut checked = 0;
    for path in files(&data.join("points_3")) {
        let (code, _, err) = beltrami(&["info", path.to_str().unwrap()]);
        assert_eq!(code, 1, "{}", path.display());
        assert!(!err.contains("panicked"), "{err}");
        let readable = matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("ply" | "off" | "obj" | "stl")
        );
        if readable {
            assert!(
                err.contains("the mesh is empty"),
                "{}: {err}",
                path.display()
            );
            checked += 1;
        }
    }
    assert!(checked >= 10, "{checked}");
}

/// Each shuffled mesh, oriented by the command line's default repair, has the curvature of the
/// consistently oriented original, vertex by vertex matched by position, to 1e-12 relative.
#[test]
fn shuffled_meshes_give_the_curvature_of_their_originals() {
    let Some(data) = data() else { return };
    let dir = data.join("meshes");
    let out = std::env::temp_dir().join(format!("beltrami-shuffled-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    for (shuffled, original) in [
        ("blobby-shuffled.off", "blobby.off"),
        ("cube-shuffled.off", "cube.off"),
    ] {
        for scheme in ["meyer", "fitting", "auto"] {
            let mut h = Vec::new();
            for (k, name) in [shuffled, original].into_iter().enumerate() {
                let csv = out.join(format!("{k}.csv"));
                let (code, _, err) = beltrami(&[
                    "curvature",
                    dir.join(name).to_str().unwrap(),
                    "--scheme",
                    scheme,
                    "--csv",
                    csv.to_str().unwrap(),
                ]);
                assert_eq!(code, 0, "{name}: {err}");
                if k == 0 {
                    assert!(err.contains("repair: flipped"), "{name}: {err}");
                }
                let mesh = beltrami::io::read(dir.join(name)).unwrap();
                let text = std::fs::read_to_string(&csv).unwrap();
                let mut by_position: Vec<([u64; 3], Vec<f64>)> = text
                    .lines()
                    .skip(1)
                    .map(|l| {
                        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                        let v = f[0] as usize;
                        (mesh.positions()[v].map(f64::to_bits), f[1..].to_vec())
                    })
                    .collect();
                by_position.sort_by_key(|e| e.0);
                h.push(by_position);
            }
            // A shuffled file may also split a vertex into two at the same position (oblong's
            // has two such): compare away from them, beyond two rings of the original.
            let mut near_split = std::collections::HashSet::new();
            {
                let shuffled_mesh = beltrami::io::read(dir.join(shuffled)).unwrap();
                let mut seen = std::collections::HashMap::new();
                let mut split = std::collections::HashSet::new();
                for p in shuffled_mesh.positions() {
                    if seen.insert(p.map(f64::to_bits), ()).is_some() {
                        split.insert(p.map(f64::to_bits));
                    }
                }
                let orig = beltrami::io::read(dir.join(original)).unwrap();
                let t = Topology::new(&orig).unwrap();
                let (mut scratch, mut ball) = (vec![false; orig.vertex_count()], Vec::new());
                for v in 0..orig.vertex_count() {
                    if split.contains(&orig.positions()[v].map(f64::to_bits)) {
                        near_split.insert(orig.positions()[v].map(f64::to_bits));
                        t.k_ring(v, 2, &mut scratch, &mut ball);
                        for &j in &ball {
                            near_split.insert(orig.positions()[j as usize].map(f64::to_bits));
                        }
                    }
                }
            }
            for side in &mut h {
                side.retain(|e| !near_split.contains(&e.0));
                side.dedup_by_key(|e| e.0);
            }
            assert!(h[1].len() * 10 > 9 * h[1].len().max(1), "{shuffled}");
            assert_eq!(h[0].len(), h[1].len(), "{shuffled}");
            // Relative to each column's largest value: where the curvature is zero (the cube's
            // faces) rounding noise has no size of its own to be relative to.
            let scale: Vec<f64> = (0..6)
                .map(|c| h[1].iter().map(|r| r.1[c].abs()).fold(0.0, f64::max))
                .collect();
            for (a, b) in h[0].iter().zip(&h[1]) {
                assert_eq!(a.0, b.0, "{shuffled}: the same vertices");
                // The operator's own columns (valid, ½Δx, H, K); the appended principal directions
                // are arbitrary where the surface is umbilic (the cube's flat faces).
                for (c, (x, y)) in a.1.iter().zip(&b.1).enumerate().take(6) {
                    assert!(
                        (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(scale[c]),
                        "{shuffled} {scheme}: {x} vs {y}"
                    );
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// `oblong-shuffled.off` holds `oblong.off`'s vertices rounded to six digits (and one vertex split
/// in two), so curvature cannot agree to 1e-12; what the repair must get right is each face's
/// orientation: after it, every face, its vertices matched to the original's nearest, is a face
/// of `oblong.off` with the same orientation.
#[test]
fn oblong_shuffled_is_oriented_as_oblong() {
    let Some(data) = data() else { return };
    let dir = data.join("meshes");
    let shuffled = beltrami::io::read(dir.join("oblong-shuffled.off")).unwrap();
    let original = beltrami::io::read(dir.join("oblong.off")).unwrap();
    let (oriented, report) = beltrami::mesh::repair::orient(&shuffled);
    assert!(!report.flipped_faces.is_empty());
    let nearest: Vec<u32> = oriented
        .positions()
        .iter()
        .map(|p| {
            (0..original.vertex_count())
                .min_by(|&a, &b| {
                    let d = |v: usize| {
                        let q = beltrami::geometry::sub(original.positions()[v], *p);
                        beltrami::geometry::dot(q, q)
                    };
                    d(a).total_cmp(&d(b))
                })
                .unwrap() as u32
        })
        .collect();
    let canonical = |[a, b, c]: [u32; 3]| {
        if a < b && a < c {
            [a, b, c]
        } else if b < c {
            [b, c, a]
        } else {
            [c, a, b]
        }
    };
    let faces: std::collections::HashSet<[u32; 3]> =
        original.faces().iter().map(|&t| canonical(t)).collect();
    for (f, t) in oriented.faces().iter().enumerate() {
        let mapped = canonical(t.map(|v| nearest[v as usize]));
        assert!(faces.contains(&mapped), "face {f} {t:?} -> {mapped:?}");
    }
}

/// CGAL's `polygon_mesh.off` has non-manifold vertices (4113 with three fans): every vertex
/// outside their two-rings gets exactly what it gets with their faces cut away.
#[test]
fn polygon_mesh_is_unchanged_outside_the_two_rings_of_its_defects() {
    let Some(data) = data() else { return };
    let mesh = beltrami::io::read(data.join("meshes/polygon_mesh.off")).unwrap();
    let t = Topology::new(&mesh).unwrap();
    let defective: Vec<usize> = t.non_manifold_vertices().collect();
    assert!(defective.contains(&4113), "{defective:?}");
    assert_eq!(t.fans(4113).unwrap().len(), 3);
    let faces = mesh
        .faces()
        .iter()
        .copied()
        .filter(|f| !f.iter().any(|&v| defective.contains(&(v as usize))))
        .collect();
    let cut = TriMesh::new(mesh.positions().to_vec(), faces).unwrap();
    let tc = Topology::new(&cut).unwrap();
    // Within two rings of a defect; `auto`'s choice of Δᴬ reads three, and so does `jet`, which
    // grows its two-ring where it has too few points.
    let within = |rings: usize| {
        let mut near = vec![false; mesh.vertex_count()];
        let (mut scratch, mut ball) = (vec![false; mesh.vertex_count()], Vec::new());
        for &v in &defective {
            near[v] = true;
            t.k_ring(v, rings, &mut scratch, &mut ball);
            for &j in &ball {
                near[j as usize] = true;
            }
        }
        near
    };
    let (two, three) = (within(2), within(3));
    for scheme in Scheme::ALL {
        let near = if matches!(scheme, Scheme::Auto | Scheme::Jet) {
            &three
        } else {
            &two
        };
        let (op, opc) = (
            assemble(&mesh, &t, scheme).unwrap(),
            assemble(&cut, &tc, scheme).unwrap(),
        );
        let h = curvature::mean_curvature(&mesh, &t, &op).unwrap();
        let hc = curvature::mean_curvature(&cut, &tc, &opc).unwrap();
        assert!(h.iter().all(|x| x.is_finite()));
        for i in (0..mesh.vertex_count()).filter(|&i| !near[i]) {
            assert_eq!(op.status()[i], opc.status()[i], "{scheme} {i}");
            assert_eq!(op.matrix().row(i), opc.matrix().row(i), "{scheme} {i}");
            assert_eq!(h[i].to_bits(), hc[i].to_bits(), "{scheme} {i}");
        }
    }
}
