//! The C ABI from Rust: the committed header is what cbindgen makes of this crate today, the version
//! macros follow Cargo.toml, bad arguments give the documented statuses and messages, and the
//! numbers are the Rust API's, bit for bit.

use std::ffi::CStr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::ptr::{null, null_mut};

use crate::beltrami_status::{self, *};
use crate::*;
use beltrami::{assemble, curvature, shapes, Scheme, Topology, TriMesh};

/// The workspace root, where `include/` and the root `Cargo.toml` are.
fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn last_error() -> String {
    unsafe { CStr::from_ptr(beltrami_last_error_message()) }
        .to_str()
        .expect("UTF-8 message")
        .to_owned()
}

/// Asserts a status and that the message mentions `needle` (empty needle: message must be empty).
fn expect(status: beltrami_status, want: beltrami_status, needle: &str) {
    let message = last_error();
    assert_eq!(status, want, "message: {message}");
    if needle.is_empty() {
        assert_eq!(message, "", "a successful call leaves no message");
    } else {
        assert!(
            message.contains(needle),
            "message {message:?} should mention {needle:?}"
        );
    }
}

/// An owned C mesh handle (freed on drop).
struct CMesh(*mut beltrami_mesh);

impl CMesh {
    fn new(mesh: &TriMesh) -> Self {
        let coords = mesh.positions().as_flattened();
        let indices = mesh.faces().as_flattened();
        let mut out = null_mut();
        let s = unsafe {
            beltrami_mesh_new(
                coords.as_ptr(),
                coords.len(),
                indices.as_ptr(),
                indices.len(),
                &mut out,
            )
        };
        expect(s, BELTRAMI_OK, "");
        Self(out)
    }
}

impl Drop for CMesh {
    fn drop(&mut self) {
        unsafe { beltrami_mesh_free(self.0) }
    }
}

struct COp(*mut beltrami_operator);

impl COp {
    fn new(mesh: &CMesh, scheme: beltrami_scheme, alpha: f64) -> Self {
        let mut out = null_mut();
        let s = unsafe { beltrami_operator_new(mesh.0, scheme.into(), alpha, &mut out) };
        expect(s, BELTRAMI_OK, "");
        Self(out)
    }
}

impl Drop for COp {
    fn drop(&mut self) {
        unsafe { beltrami_operator_free(self.0) }
    }
}

/// An operator's CSR arrays read by the two-call rule: sizes first, then the arrays.
fn csr_of(op: &COp) -> (Vec<u32>, Vec<u32>, Vec<f64>) {
    let (_, _, ro, ci, va) = csr_by(beltrami_operator_csr, op);
    (ro, ci, va)
}

fn find_cbindgen(want: &str) -> Option<PathBuf> {
    let mut candidates: Vec<PathBuf> = std::env::var_os("CBINDGEN")
        .map(PathBuf::from)
        .into_iter()
        .collect();
    candidates.push(PathBuf::from("cbindgen"));
    if let Some(home) = std::env::var_os("HOME") {
        candidates.push(Path::new(&home).join(".cargo/bin/cbindgen"));
    }
    candidates.into_iter().find(|c| {
        Command::new(c)
            .arg("--version")
            .output()
            .ok()
            .is_some_and(|o| {
                String::from_utf8_lossy(&o.stdout).split_whitespace().nth(1) == Some(want)
            })
    })
}

#[test]
fn committed_header_matches_cbindgen_output() {
    let config = std::fs::read_to_string(root().join("crates/beltrami-ffi/cbindgen.toml")).unwrap();
    let want = config
        .lines()
        .find_map(|l| l.strip_prefix("# CBINDGEN_VERSION = "))
        .expect("cbindgen.toml pins CBINDGEN_VERSION")
        .trim()
        .to_owned();
    let Some(cbindgen) = find_cbindgen(&want) else {
        eprintln!(
            "\n*** SKIPPED: cbindgen {want} is not installed, so the committed header was NOT checked. \
             Install it with `cargo install cbindgen --version {want} --locked` (scripts/test-cpp does). ***\n"
        );
        return;
    };
    let config = config
        .replace("@BELTRAMI_VERSION_MAJOR@", env!("CARGO_PKG_VERSION_MAJOR"))
        .replace("@BELTRAMI_VERSION_MINOR@", env!("CARGO_PKG_VERSION_MINOR"))
        .replace("@BELTRAMI_VERSION_PATCH@", env!("CARGO_PKG_VERSION_PATCH"));
    let dir = std::env::temp_dir().join(format!("beltrami-ffi-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("cbindgen.toml");
    let out = dir.join("beltrami.h");
    std::fs::write(&cfg, config).unwrap();
    let status = Command::new(&cbindgen)
        .current_dir(root())
        .arg("--quiet")
        .arg("--config")
        .arg(&cfg)
        .arg("--output")
        .arg(&out)
        .arg("crates/beltrami-ffi/src/lib.rs")
        .status()
        .expect("run cbindgen");
    assert!(status.success(), "cbindgen failed");
    let fresh = std::fs::read_to_string(&out).unwrap();
    let committed = std::fs::read_to_string(root().join("include/beltrami.h")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    if fresh != committed {
        let line = fresh
            .lines()
            .zip(committed.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| fresh.lines().count().min(committed.lines().count()));
        panic!(
            "include/beltrami.h is stale (first difference at line {}): run scripts/gen-header",
            line + 1
        );
    }
}

#[test]
fn the_header_has_no_test_hook() {
    let header = std::fs::read_to_string(root().join("include/beltrami.h")).unwrap();
    assert!(!header.contains("beltrami_debug_panic"));
}

/// The option docs copied into this crate's sources (hence the header) and the add-on's tooltip
/// table are what `scripts/gen-option-docs` makes of the core's docs today.
#[test]
#[cfg_attr(miri, ignore = "spawns a process")]
fn option_docs_are_the_cores() {
    let run = Command::new("python3")
        .current_dir(root())
        .args(["scripts/gen-option-docs", "--check"])
        .output();
    let Ok(out) = run else {
        eprintln!(
            "\n*** SKIPPED: python3 is not installed, so the option docs were NOT checked. ***\n"
        );
        return;
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // And the header carries them (it is fresh when the test above passes).
    let header = std::fs::read_to_string(root().join("include/beltrami.h")).unwrap();
    let flat = header.replace("\n * ", " ");
    for needle in [
        "Surface diffusion `∂x/∂t = (Δ_M H) n`",
        "a uniform normal offset of the moving vertices restores the initial volume",
        "adaptive speed `a_i = A_i/Ā`",
    ] {
        assert!(flat.contains(needle), "the header lacks {needle:?}");
    }
}

#[test]
fn version_macros_follow_cargo_toml() {
    let header = std::fs::read_to_string(root().join("include/beltrami.h")).unwrap();
    let cargo = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    // Read the version from Cargo.toml itself, not from the build's environment.
    let version = cargo
        .lines()
        .find_map(|l| l.strip_prefix("version = \""))
        .and_then(|l| l.strip_suffix('"'))
        .expect("version in Cargo.toml");
    let parts: Vec<&str> = version.split(['.', '-']).collect();
    for (name, value) in ["MAJOR", "MINOR", "PATCH"].iter().zip(&parts) {
        let line = format!("#define BELTRAMI_VERSION_{name} {value}\n");
        assert!(header.contains(&line), "header lacks {line:?}");
    }
    let s = unsafe { CStr::from_ptr(beltrami_version_string()) };
    assert_eq!(s.to_str().unwrap(), version);
}

#[test]
#[cfg(feature = "test-hooks")]
fn panics_come_out_as_a_status_with_a_message() {
    expect(
        beltrami_debug_panic(),
        BELTRAMI_PANIC,
        "debug panic at element 37",
    );
    // The boundary survives: the next call works and clears the message.
    let mut v = 0usize;
    let mesh = CMesh::new(&shapes::tetrahedron());
    let s = unsafe { beltrami_mesh_vertex_count(mesh.0, &mut v) };
    expect(s, BELTRAMI_OK, "");
    assert_eq!(v, 4);
}

#[test]
fn mesh_construction_rejects_bad_input_and_names_the_element() {
    let coords = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let sentinel = 0x1 as *mut beltrami_mesh;
    let mut out = sentinel;
    let cases: [(&[f64], &[u32], beltrami_status, &str); 5] = [
        (
            &coords,
            &[0, 1, 5],
            BELTRAMI_INVALID_MESH,
            "face 0 refers to vertex 5",
        ),
        (
            &coords,
            &[0, 1, 1],
            BELTRAMI_INVALID_MESH,
            "vertex 1 more than once",
        ),
        (&coords, &[0, 1], BELTRAMI_INVALID_LENGTH, "indices"),
        (
            &coords[..8],
            &[0, 1, 2],
            BELTRAMI_INVALID_LENGTH,
            "coordinates",
        ),
        (
            &[0.0, 0.0, f64::NAN, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            &[0, 1, 2],
            BELTRAMI_INVALID_MESH,
            "vertex 0",
        ),
    ];
    for (c, i, want, needle) in cases {
        let s = unsafe { beltrami_mesh_new(c.as_ptr(), c.len(), i.as_ptr(), i.len(), &mut out) };
        expect(s, want, needle);
        assert_eq!(out, sentinel, "out-pointer written on failure");
    }
    // NULLs.
    let s = unsafe { beltrami_mesh_new(null(), 9, [0u32, 1, 2].as_ptr(), 3, &mut out) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "coords is NULL");
    let s = unsafe { beltrami_mesh_new(coords.as_ptr(), 9, null(), 3, &mut out) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "indices is NULL");
    let s = unsafe { beltrami_mesh_new(coords.as_ptr(), 9, [0u32, 1, 2].as_ptr(), 3, null_mut()) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "out_mesh is NULL");
    assert_eq!(out, sentinel);
    // Freeing NULL is fine.
    unsafe {
        beltrami_mesh_free(null_mut());
        beltrami_operator_free(null_mut());
    }
}

#[test]
fn mesh_read_back_and_one_rings_equal_the_rust_topology() {
    for mesh in [shapes::icosphere(1.0, 2), shapes::grid(4, 3)] {
        let topology = Topology::new(&mesh).unwrap();
        let c = CMesh::new(&mesh);
        let (mut nv, mut nf) = (0usize, 0usize);
        unsafe {
            expect(beltrami_mesh_vertex_count(c.0, &mut nv), BELTRAMI_OK, "");
            expect(beltrami_mesh_face_count(c.0, &mut nf), BELTRAMI_OK, "");
        }
        assert_eq!((nv, nf), (mesh.vertex_count(), mesh.face_count()));
        let mut pos = vec![0.0; 3 * nv];
        let mut faces = vec![0u32; 3 * nf];
        let mut flags = vec![9u8; nv];
        unsafe {
            expect(
                beltrami_mesh_positions(c.0, pos.as_mut_ptr(), pos.len()),
                BELTRAMI_OK,
                "",
            );
            expect(
                beltrami_mesh_faces(c.0, faces.as_mut_ptr(), faces.len()),
                BELTRAMI_OK,
                "",
            );
            expect(
                beltrami_mesh_boundary_flags(c.0, flags.as_mut_ptr(), nv),
                BELTRAMI_OK,
                "",
            );
            // One too few: rejected, and nothing written.
            let mut short = vec![7.0; 3 * nv - 1];
            expect(
                beltrami_mesh_positions(c.0, short.as_mut_ptr(), short.len()),
                BELTRAMI_INVALID_LENGTH,
                &format!("expected {}", 3 * nv),
            );
            assert!(short.iter().all(|&x| x == 7.0));
            expect(
                beltrami_mesh_positions(c.0, null_mut(), 3 * nv),
                BELTRAMI_NULL_ARGUMENT,
                "out",
            );
            expect(
                beltrami_mesh_positions(null(), pos.as_mut_ptr(), 3 * nv),
                BELTRAMI_NULL_ARGUMENT,
                "mesh",
            );
        }
        assert_eq!(pos, mesh.positions().as_flattened());
        assert_eq!(faces, mesh.faces().as_flattened());
        for (i, &f) in flags.iter().enumerate() {
            assert_eq!(f != 0, topology.is_boundary(i));
        }
        // Ask the size, then copy.
        let mut total = usize::MAX;
        unsafe {
            expect(
                beltrami_mesh_one_rings(c.0, null_mut(), 0, null_mut(), 0, &mut total),
                BELTRAMI_OK,
                "",
            );
        }
        let mut offsets = vec![0u32; nv + 1];
        let mut ring = vec![0u32; total];
        unsafe {
            expect(
                beltrami_mesh_one_rings(
                    c.0,
                    offsets.as_mut_ptr(),
                    nv + 1,
                    ring.as_mut_ptr(),
                    total - 1,
                    &mut total,
                ),
                BELTRAMI_INVALID_LENGTH,
                "ring",
            );
            expect(
                beltrami_mesh_one_rings(
                    c.0,
                    offsets.as_mut_ptr(),
                    nv + 1,
                    ring.as_mut_ptr(),
                    total,
                    &mut total,
                ),
                BELTRAMI_OK,
                "",
            );
        }
        for i in 0..nv {
            let r = &ring[offsets[i] as usize..offsets[i + 1] as usize];
            assert_eq!(r, topology.one_ring(i), "one-ring of vertex {i}");
        }
    }
}

#[test]
fn schemes_round_trip_through_names_and_bad_values_are_rejected() {
    for scheme in Scheme::ALL {
        let name = std::ffi::CString::new(scheme.name()).unwrap();
        let mut out = RawScheme(u32::MAX);
        let s = unsafe { beltrami_scheme_from_name(name.as_ptr(), &mut out) };
        expect(s, BELTRAMI_OK, "");
        let idx = Scheme::ALL
            .iter()
            .position(|s| s.name() == scheme.name())
            .unwrap();
        // The header's values are the order of the agreed list, which is Scheme::ALL's.
        assert_eq!(out.0 as usize, idx, "{}", scheme.name());
    }
    let mut out = RawScheme(77);
    let s = unsafe { beltrami_scheme_from_name(c"cotan".as_ptr(), &mut out) };
    expect(s, BELTRAMI_INVALID_OPTION, "unknown scheme 'cotan'");
    assert_eq!(out.0, 77);
    let s = unsafe { beltrami_scheme_from_name(null(), &mut out) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "name");

    let mesh = CMesh::new(&shapes::icosahedron(1.0));
    let mut op = null_mut();
    let s = unsafe { beltrami_operator_new(mesh.0, RawScheme(15), -1.0, &mut op) };
    expect(s, BELTRAMI_INVALID_OPTION, "scheme value 15");
    let s = unsafe {
        beltrami_operator_new(
            mesh.0,
            beltrami_scheme::BELTRAMI_SCHEME_UMBRELLA_EDGE.into(),
            f64::NAN,
            &mut op,
        )
    };
    expect(s, BELTRAMI_INVALID_OPTION, "alpha");
    let s = unsafe { beltrami_gradient_new(mesh.0, RawGradient(2), &mut op) };
    expect(s, BELTRAMI_INVALID_OPTION, "gradient value 2");
    let s = unsafe {
        beltrami_operator_new(
            null(),
            beltrami_scheme::BELTRAMI_SCHEME_MEYER.into(),
            0.0,
            &mut op,
        )
    };
    expect(s, BELTRAMI_NULL_ARGUMENT, "mesh");
    assert!(op.is_null());
}

/// The classic schemes that are assembled today; each must give the Rust API's matrix exactly.
const CLASSIC: [(beltrami_scheme, Scheme); 5] = [
    (
        beltrami_scheme::BELTRAMI_SCHEME_UMBRELLA_UNIFORM,
        Scheme::UmbrellaUniform,
    ),
    (
        beltrami_scheme::BELTRAMI_SCHEME_UMBRELLA_EDGE,
        Scheme::UmbrellaEdge { alpha: -0.5 },
    ),
    (beltrami_scheme::BELTRAMI_SCHEME_MAYER, Scheme::Mayer),
    (beltrami_scheme::BELTRAMI_SCHEME_DESBRUN, Scheme::Desbrun),
    (beltrami_scheme::BELTRAMI_SCHEME_MEYER, Scheme::Meyer),
];

#[test]
fn operators_and_curvature_equal_the_rust_api() {
    let mesh = shapes::jittered_torus(1.0, 0.4, 24, 12, 0.2, 3);
    let topology = Topology::new(&mesh).unwrap();
    let n = mesh.vertex_count();
    let c = CMesh::new(&mesh);
    for (cs, rs) in CLASSIC {
        let rust = assemble(&mesh, &topology, rs).unwrap();
        let op = COp::new(&c, cs, -0.5);
        let m = rust.matrix();
        let (mut rows, mut cols, mut nnz) = (0, 0, 0);
        let s = unsafe { beltrami_operator_dims(op.0, &mut rows, &mut cols, &mut nnz) };
        expect(s, BELTRAMI_OK, "");
        assert_eq!((rows, cols, nnz), (m.nrows(), m.ncols(), m.nnz()));
        let (ro, ci, va) = csr_of(&op);
        assert_eq!(ro.len(), m.nrows() + 1);
        assert_eq!(ro, m.row_offsets());
        assert_eq!(ci, m.col_indices());
        assert_eq!(va, m.values(), "{rs}");

        // L·1 = 0 for the consistent schemes, and apply equals the Rust apply bit for bit.
        let f: Vec<f64> = mesh
            .positions()
            .iter()
            .map(|p| p[0] * p[1] + p[2])
            .collect();
        let mut lf = vec![0.0; n];
        unsafe {
            expect(
                beltrami_operator_apply(op.0, f.as_ptr(), n, lf.as_mut_ptr(), n),
                BELTRAMI_OK,
                "",
            )
        };
        assert_eq!(lf, rust.apply(&f).unwrap());
        let ones = vec![1.0; n];
        unsafe {
            expect(
                beltrami_operator_apply(op.0, ones.as_ptr(), n, lf.as_mut_ptr(), n),
                BELTRAMI_OK,
                "",
            )
        };
        let scale = m.values().iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(lf.iter().all(|v| v.abs() <= 1e-12 * scale), "{rs}: L·1 ≠ 0");

        let pos = mesh.positions().as_flattened();
        let mut lx = vec![0.0; 3 * n];
        unsafe {
            expect(
                beltrami_operator_apply_vec3(op.0, pos.as_ptr(), 3 * n, lx.as_mut_ptr(), 3 * n),
                BELTRAMI_OK,
                "",
            )
        };
        assert_eq!(
            lx,
            rust.apply_vec3(mesh.positions()).unwrap().as_flattened()
        );

        let (mut h, mut hn, mut k, mut st) =
            (vec![0.0; n], vec![0.0; 3 * n], vec![0.0; n], vec![0u8; n]);
        unsafe {
            expect(
                beltrami_curvature(
                    c.0,
                    op.0,
                    h.as_mut_ptr(),
                    hn.as_mut_ptr(),
                    k.as_mut_ptr(),
                    st.as_mut_ptr(),
                    n,
                ),
                BELTRAMI_OK,
                "",
            );
        }
        assert_eq!(
            h,
            curvature::mean_curvature(&mesh, &topology, &rust).unwrap()
        );
        assert_eq!(
            hn,
            curvature::mean_curvature_normal(&mesh, &rust)
                .unwrap()
                .as_flattened()
        );
        assert_eq!(
            k,
            curvature::gaussian_curvature(&mesh, &topology).unwrap().0
        );
        let want: Vec<u8> = rust.status().iter().map(|s| *s as u8).collect();
        assert_eq!(st, want);
        let mut vs = vec![0u8; n];
        unsafe {
            expect(
                beltrami_operator_vertex_status(op.0, vs.as_mut_ptr(), n),
                BELTRAMI_OK,
                "",
            )
        };
        assert_eq!(vs, want);
    }
}

#[test]
fn operator_calls_check_lengths_nulls_and_aliasing() {
    let mesh = shapes::icosphere(1.0, 1);
    let n = mesh.vertex_count();
    let c = CMesh::new(&mesh);
    let op = COp::new(&c, beltrami_scheme::BELTRAMI_SCHEME_MEYER, 0.0);
    let f = vec![1.0; n];
    let mut out = vec![5.0; n];
    unsafe {
        expect(
            beltrami_operator_apply(op.0, f.as_ptr(), n - 1, out.as_mut_ptr(), n),
            BELTRAMI_INVALID_LENGTH,
            "f has length",
        );
        // Wrong lengths are shown with buffers that really have them: the call must refuse the
        // length before it makes a slice of the buffer.
        let mut long_out = vec![5.0; n + 1];
        expect(
            beltrami_operator_apply(op.0, f.as_ptr(), n, long_out.as_mut_ptr(), n + 1),
            BELTRAMI_INVALID_LENGTH,
            "out has length",
        );
        assert!(
            long_out.iter().all(|&v| v == 5.0),
            "outputs written on failure"
        );
        expect(
            beltrami_operator_apply(op.0, null(), n, out.as_mut_ptr(), n),
            BELTRAMI_NULL_ARGUMENT,
            "f is NULL",
        );
        expect(
            beltrami_operator_apply(null(), f.as_ptr(), n, out.as_mut_ptr(), n),
            BELTRAMI_NULL_ARGUMENT,
            "op is NULL",
        );
        expect(
            beltrami_operator_apply(op.0, out.as_ptr(), n, out.as_mut_ptr(), n),
            BELTRAMI_INVALID_OPTION,
            "overlap",
        );
        let misaligned = (f.as_ptr() as *const u8).add(1) as *const f64;
        expect(
            beltrami_operator_apply(op.0, misaligned, n, out.as_mut_ptr(), n),
            BELTRAMI_NULL_ARGUMENT,
            "misaligned",
        );
        expect(
            beltrami_operator_apply_vec3(op.0, f.as_ptr(), n, out.as_mut_ptr(), n),
            BELTRAMI_INVALID_LENGTH,
            "x has length",
        );
        // Overlap is refused on the raw pointers, before any slice is made of either buffer.
        let mut xs = vec![5.0; 4 * n];
        expect(
            beltrami_operator_apply_vec3(op.0, xs.as_ptr(), 3 * n, xs.as_mut_ptr().add(n), 3 * n),
            BELTRAMI_INVALID_OPTION,
            "x and out overlap",
        );
        assert!(xs.iter().all(|&v| v == 5.0), "outputs written on failure");
        let (mut rows, mut cols, mut nnz) = (0, 0, 0);
        let (r, c_, z) = (&mut rows, &mut cols, &mut nnz);
        expect(
            beltrami_operator_csr(op.0, null_mut(), 0, null_mut(), 0, null_mut(), 0, r, c_, z),
            BELTRAMI_OK,
            "",
        );
        assert_eq!((rows, cols), (n, n));
        let mut ro = vec![7u32; n];
        let (r, c_, z) = (&mut rows, &mut cols, &mut nnz);
        expect(
            beltrami_operator_csr(
                op.0,
                ro.as_mut_ptr(),
                n,
                null_mut(),
                0,
                null_mut(),
                0,
                r,
                c_,
                z,
            ),
            BELTRAMI_INVALID_LENGTH,
            "row_offsets",
        );
        assert!(ro.iter().all(|&r| r == 7), "row_offsets written on failure");
        // Row offsets and column indices sharing their last and first element.
        let ci_len = nnz;
        let mut shared = vec![7u32; n + ci_len];
        let (r, c_, z) = (&mut rows, &mut cols, &mut nnz);
        let (ro_ptr, ci_ptr) = (shared.as_mut_ptr(), shared.as_mut_ptr().add(n));
        expect(
            beltrami_operator_csr(op.0, ro_ptr, n + 1, ci_ptr, ci_len, null_mut(), 0, r, c_, z),
            BELTRAMI_INVALID_OPTION,
            "row_offsets and col_indices overlap",
        );
        assert!(
            shared.iter().all(|&r| r == 7),
            "row_offsets written on failure"
        );
        expect(
            beltrami_operator_csr(
                op.0,
                null_mut(),
                0,
                null_mut(),
                0,
                null_mut(),
                0,
                null_mut(),
                r,
                z,
            ),
            BELTRAMI_NULL_ARGUMENT,
            "out_rows",
        );
        expect(
            beltrami_curvature(
                c.0,
                op.0,
                long_out.as_mut_ptr(),
                null_mut(),
                null_mut(),
                null_mut(),
                n + 1,
            ),
            BELTRAMI_INVALID_LENGTH,
            "n has length",
        );
        expect(
            beltrami_curvature(
                c.0,
                op.0,
                out.as_mut_ptr(),
                null_mut(),
                out.as_mut_ptr(),
                null_mut(),
                n,
            ),
            BELTRAMI_INVALID_OPTION,
            "mean and gaussian overlap",
        );
        // An operator of another mesh.
        let other = CMesh::new(&shapes::icosahedron(1.0));
        expect(
            beltrami_curvature(
                other.0,
                op.0,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                12,
            ),
            BELTRAMI_INVALID_LENGTH,
            "operator columns",
        );
    }
    assert!(out.iter().all(|&v| v == 5.0), "outputs written on failure");
}

#[test]
fn curvature_refuses_an_operator_of_another_mesh_of_the_same_size() {
    // Two meshes with the same connectivity and vertex count, different shapes.
    let a = shapes::icosphere(1.0, 1);
    let b = shapes::scaled(&a, [2.0, 1.0, 0.5]);
    let n = a.vertex_count();
    let (ca, cb) = (CMesh::new(&a), CMesh::new(&b));
    let op_a = COp::new(&ca, beltrami_scheme::BELTRAMI_SCHEME_MEYER, 0.0);
    let mut h = vec![7.0; n];
    let curvature_of = |mesh: &CMesh, op: &COp, h: &mut [f64]| unsafe {
        beltrami_curvature(
            mesh.0,
            op.0,
            h.as_mut_ptr(),
            null_mut(),
            null_mut(),
            null_mut(),
            h.len(),
        )
    };
    expect(
        curvature_of(&cb, &op_a, &mut h),
        BELTRAMI_INVALID_LENGTH,
        "assembled on another mesh",
    );
    assert!(h.iter().all(|&v| v == 7.0), "outputs written on failure");
    expect(curvature_of(&ca, &op_a, &mut h), BELTRAMI_OK, "");
    // Once the mesh has moved, its old operator no longer belongs to it.
    let options = FlowOpts::new();
    unsafe {
        expect(
            beltrami_flow_options_set_steps(options.0, 1),
            BELTRAMI_OK,
            "",
        );
        expect(
            beltrami_flow_options_set_dt(options.0, 1e-4),
            BELTRAMI_OK,
            "",
        );
    }
    let s = unsafe { beltrami_smooth(ca.0, options.0, null(), 0, None, null_mut()) };
    expect(s, BELTRAMI_OK, "");
    expect(
        curvature_of(&ca, &op_a, &mut h),
        BELTRAMI_INVALID_LENGTH,
        "before its positions changed",
    );
    let op_moved = COp::new(&ca, beltrami_scheme::BELTRAMI_SCHEME_MEYER, 0.0);
    expect(curvature_of(&ca, &op_moved, &mut h), BELTRAMI_OK, "");
}

#[test]
fn freeing_null_keeps_the_last_error() {
    let mut v = 0usize;
    let s = unsafe { beltrami_mesh_vertex_count(null(), &mut v) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "mesh is NULL");
    unsafe {
        beltrami_mesh_free(null_mut());
        beltrami_operator_free(null_mut());
    }
    assert!(last_error().contains("mesh is NULL"), "{}", last_error());
    // Freeing a live handle keeps it too.
    let mesh = CMesh::new(&shapes::tetrahedron());
    let s = unsafe { beltrami_mesh_vertex_count(mesh.0, null_mut()) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "out is NULL");
    drop(mesh);
    assert!(last_error().contains("out is NULL"), "{}", last_error());
}

/// Set in the child process of [`a_panic_prints_nothing_on_the_host_stderr`].
const PANIC_CHILD: &str = "BELTRAMI_TEST_PANIC_CHILD";

#[test]
#[cfg(feature = "test-hooks")]
#[cfg_attr(miri, ignore = "spawns a process")]
fn a_panic_prints_nothing_on_the_host_stderr() {
    if std::env::var_os(PANIC_CHILD).is_some() {
        // The child: a panic inside the core's parallel loop, then its message on stdout.
        assert_eq!(beltrami_debug_panic(), BELTRAMI_PANIC);
        println!("last error: {}", last_error());
        return;
    }
    // The test harness captures what the test threads print, but not what the default hook
    // prints from rayon's threads: run the test in a child, uncaptured, and read its stderr.
    let out = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "tests::a_panic_prints_nothing_on_the_host_stderr",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(PANIC_CHILD, "1")
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "child failed: {stdout}\n{stderr}");
    assert!(
        stdout.contains("last error: internal error (panic): debug panic at element 37"),
        "{stdout}"
    );
    assert!(
        !stderr.contains("debug panic"),
        "printed on stderr: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "printed on stderr: {stderr}");
}

#[test]
fn boundary_vertices_are_flagged_and_left_zero() {
    let mesh = shapes::grid(5, 5);
    let topology = Topology::new(&mesh).unwrap();
    let n = mesh.vertex_count();
    let c = CMesh::new(&mesh);
    let op = COp::new(&c, beltrami_scheme::BELTRAMI_SCHEME_MEYER, 0.0);
    let mut st = vec![0u8; n];
    let mut h = vec![1.0; n];
    unsafe {
        expect(
            beltrami_curvature(
                c.0,
                op.0,
                h.as_mut_ptr(),
                null_mut(),
                null_mut(),
                st.as_mut_ptr(),
                n,
            ),
            BELTRAMI_OK,
            "",
        )
    };
    for i in 0..n {
        assert_eq!(st[i] >= 16, topology.is_boundary(i), "vertex {i}");
        // A flat grid: H = 0 everywhere (interior exactly zero up to rounding; boundary rows are zero).
        assert!(h[i].abs() < 1e-12, "vertex {i}: H = {}", h[i]);
    }
}

fn positions_of(c: &CMesh) -> Vec<f64> {
    let mut n = 0usize;
    unsafe { expect(beltrami_mesh_vertex_count(c.0, &mut n), BELTRAMI_OK, "") };
    let mut out = vec![0.0; 3 * n];
    unsafe {
        expect(
            beltrami_mesh_positions(c.0, out.as_mut_ptr(), 3 * n),
            BELTRAMI_OK,
            "",
        )
    };
    out
}

/// Owned smoothing options (freed on drop).
struct FlowOpts(*mut beltrami_flow_options);

impl FlowOpts {
    fn new() -> Self {
        let mut out = null_mut();
        expect(
            unsafe { beltrami_flow_options_new(&mut out) },
            BELTRAMI_OK,
            "",
        );
        Self(out)
    }
}

impl Drop for FlowOpts {
    fn drop(&mut self) {
        unsafe { beltrami_flow_options_free(self.0) }
    }
}

/// Owned fairing options (freed on drop).
struct FairOpts(*mut beltrami_fair_options);

impl FairOpts {
    fn new() -> Self {
        let mut out = null_mut();
        expect(
            unsafe { beltrami_fair_options_new(&mut out) },
            BELTRAMI_OK,
            "",
        );
        Self(out)
    }
}

impl Drop for FairOpts {
    fn drop(&mut self) {
        unsafe { beltrami_fair_options_free(self.0) }
    }
}

unsafe extern "C" fn count_calls(_step: usize, _total: usize, user: *mut std::ffi::c_void) -> i32 {
    unsafe { *(user as *mut usize) += 1 };
    0
}

unsafe extern "C" fn cancel_at_third(
    step: usize,
    _total: usize,
    _user: *mut std::ffi::c_void,
) -> i32 {
    (step >= 3) as i32
}

#[test]
fn option_setters_check_their_values_and_keep_the_options_on_failure() {
    let o = FlowOpts::new();
    let defaults = beltrami::flow::FlowOptions::default();
    let options = |o: &FlowOpts| unsafe { &(*o.0).options }.clone();
    assert_eq!(
        format!("{:?}", options(&o)),
        format!("{defaults:?}"),
        "beltrami_flow_options_new gives the Rust defaults"
    );
    unsafe {
        expect(
            beltrami_flow_options_set_flow(o.0, RawFlow(9)),
            BELTRAMI_INVALID_OPTION,
            "flow value 9",
        );
        expect(
            beltrami_flow_options_set_flow(o.0, RawFlow(4)),
            BELTRAMI_INVALID_OPTION,
            "fairing and hole filling only",
        );
        expect(
            beltrami_flow_options_set_scheme(o.0, RawScheme(99), -1.0),
            BELTRAMI_INVALID_OPTION,
            "scheme value 99",
        );
        expect(
            beltrami_flow_options_set_dt(o.0, -1.0),
            BELTRAMI_INVALID_OPTION,
            "got -1",
        );
        expect(
            beltrami_flow_options_set_dt(o.0, f64::NAN),
            BELTRAMI_INVALID_OPTION,
            "got NaN",
        );
        expect(
            beltrami_flow_options_set_steps(o.0, 0),
            BELTRAMI_INVALID_OPTION,
            "steps must be at least 1",
        );
        assert_eq!(
            format!("{:?}", options(&o)),
            format!("{defaults:?}"),
            "a rejected value changed the options"
        );
        expect(
            beltrami_flow_options_set_dt(null_mut(), 1.0),
            BELTRAMI_NULL_ARGUMENT,
            "options",
        );
        expect(
            beltrami_flow_options_new(null_mut()),
            BELTRAMI_NULL_ARGUMENT,
            "out",
        );
        let willmore = RawFlow(beltrami_flow::BELTRAMI_FLOW_WILLMORE as u32);
        expect(
            beltrami_flow_options_set_flow(o.0, willmore),
            BELTRAMI_OK,
            "",
        );
        let edge = beltrami_scheme::BELTRAMI_SCHEME_UMBRELLA_EDGE.into();
        expect(
            beltrami_flow_options_set_scheme(o.0, edge, -0.5),
            BELTRAMI_OK,
            "",
        );
        expect(beltrami_flow_options_set_steps(o.0, 3), BELTRAMI_OK, "");
        expect(beltrami_flow_options_set_dt(o.0, 0.25), BELTRAMI_OK, "");
        expect(
            beltrami_flow_options_set_implicit(o.0, false),
            BELTRAMI_OK,
            "",
        );
        expect(
            beltrami_flow_options_set_adaptive(o.0, true),
            BELTRAMI_OK,
            "",
        );
        expect(
            beltrami_flow_options_set_preserve_volume(o.0, true),
            BELTRAMI_OK,
            "",
        );
    }
    let mut want = beltrami::flow::FlowOptions::default();
    want.flow = beltrami::flow::Flow::Willmore;
    want.scheme = Scheme::UmbrellaEdge { alpha: -0.5 };
    want.steps = 3;
    want.dt = 0.25;
    want.stepping = beltrami::flow::Stepping::Explicit;
    want.adaptive = true;
    want.preserve_volume = true;
    assert_eq!(format!("{:?}", options(&o)), format!("{want:?}"));

    let f = FairOpts::new();
    let fair = |f: &FairOpts| format!("{:?}", unsafe { &(*f.0).options });
    let fair_defaults = format!("{:?}", beltrami::fairing::FairOptions::default());
    assert_eq!(fair(&f), fair_defaults);
    unsafe {
        expect(
            beltrami_fair_options_set_continuity(f.0, RawContinuity(7)),
            BELTRAMI_INVALID_OPTION,
            "continuity value 7",
        );
        expect(
            beltrami_fair_options_set_dt(f.0, f64::INFINITY),
            BELTRAMI_INVALID_OPTION,
            "got inf",
        );
        expect(
            beltrami_fair_options_set_flow(f.0, RawFlow(5)),
            BELTRAMI_INVALID_OPTION,
            "flow value 5",
        );
        assert_eq!(
            fair(&f),
            fair_defaults,
            "a rejected value changed the options"
        );
        let sdf = RawFlow(beltrami_flow::BELTRAMI_FLOW_SURFACE_DIFFUSION as u32);
        expect(beltrami_fair_options_set_flow(f.0, sdf), BELTRAMI_OK, "");
        let g0 = RawContinuity(beltrami_continuity::BELTRAMI_CONTINUITY_G0 as u32);
        expect(
            beltrami_fair_options_set_continuity(f.0, g0),
            BELTRAMI_OK,
            "",
        );
        expect(beltrami_fair_options_set_dt(f.0, 0.0), BELTRAMI_OK, "");
        expect(beltrami_fair_options_set_steps(f.0, 5), BELTRAMI_OK, "");
    }
    let mut want = beltrami::fairing::FairOptions::default();
    want.flow = Some(beltrami::flow::Flow::SurfaceDiffusion);
    want.continuity = beltrami::fairing::Continuity::G0;
    want.steps = 5;
    assert_eq!(fair(&f), format!("{want:?}"));
    let steady = RawFlow(beltrami_flow::BELTRAMI_FLOW_STEADY_STATE as u32);
    expect(
        unsafe { beltrami_fair_options_set_flow(f.0, steady) },
        BELTRAMI_OK,
        "",
    );
    assert!(unsafe { &(*f.0).options }.flow.is_none());
}

#[test]
fn freeing_null_options_keeps_the_last_error() {
    let s = unsafe { beltrami_flow_options_set_steps(null_mut(), 1) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "options");
    unsafe {
        beltrami_flow_options_free(null_mut());
        beltrami_fair_options_free(null_mut());
    }
    assert_eq!(last_error(), "options is NULL");
}

#[test]
fn exported_indices_beyond_32_bits_are_a_typed_error() {
    assert_eq!(
        crate::operator::index_u32(u32::MAX as usize, "n").unwrap(),
        u32::MAX
    );
    let too_many = crate::operator::index_u32(u32::MAX as usize + 1, "the number of entries");
    let failure = too_many.unwrap_err();
    assert_eq!(failure.status, BELTRAMI_TOO_LARGE);
    assert!(
        failure.message.contains("4294967296"),
        "{}",
        failure.message
    );
}

#[test]
fn flow_entry_points_check_their_arguments() {
    let mesh = CMesh::new(&shapes::icosphere(1.0, 1));
    let good = FlowOpts::new();
    let fair = FairOpts::new();
    let s = unsafe { beltrami_smooth(mesh.0, null(), null(), 0, None, null_mut()) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "options");
    let fixed = [0u8; 3];
    let s = unsafe { beltrami_smooth(mesh.0, good.0, fixed.as_ptr(), 3, None, null_mut()) };
    expect(s, BELTRAMI_INVALID_LENGTH, "fixed has length 3");
    let s = unsafe { beltrami_fair_region(mesh.0, fair.0, null(), 0, None, null_mut()) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "region");
    let mut out = null_mut();
    let s = unsafe { beltrami_fill_holes(null(), fair.0, &mut out) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "mesh");
    assert!(out.is_null());
}

#[test]
fn smoothing_equals_the_rust_flow_and_keeps_the_mesh_on_failure() {
    let rust_mesh = shapes::jittered_torus(1.0, 0.4, 24, 12, 0.2, 5);
    let topology = Topology::new(&rust_mesh).unwrap();
    let c = CMesh::new(&rust_mesh);
    let before = positions_of(&c);
    let options = FlowOpts::new();
    unsafe {
        expect(
            beltrami_flow_options_set_steps(options.0, 4),
            BELTRAMI_OK,
            "",
        )
    };
    let n = rust_mesh.vertex_count();
    let fixed: Vec<u8> = (0..n).map(|i| (i % 7 == 0) as u8).collect();
    let mut calls = 0usize;
    let s = unsafe {
        beltrami_smooth(
            c.0,
            options.0,
            fixed.as_ptr(),
            n,
            Some(count_calls),
            (&mut calls as *mut usize).cast(),
        )
    };
    expect(s, BELTRAMI_OK, "");
    assert!(calls >= 4, "progress called {calls} times");
    let mut want = rust_mesh.clone();
    let fixed_bool: Vec<bool> = fixed.iter().map(|&b| b != 0).collect();
    let mut ro = beltrami::flow::FlowOptions::default();
    ro.steps = 4;
    beltrami::flow::evolve(&mut want, &topology, &ro, Some(&fixed_bool), &mut |_, _| {
        true
    })
    .unwrap();
    let after = positions_of(&c);
    assert_eq!(
        after,
        want.positions().as_flattened(),
        "C smoothing differs from the Rust flow"
    );
    assert_ne!(after, before, "the flow moved nothing");
    for i in (0..n).step_by(7) {
        assert_eq!(
            after[3 * i..3 * i + 3],
            before[3 * i..3 * i + 3],
            "fixed vertex {i} moved"
        );
    }

    // Cancelled: status, message, and positions unchanged.
    unsafe {
        expect(
            beltrami_flow_options_set_steps(options.0, 10),
            BELTRAMI_OK,
            "",
        )
    };
    let s =
        unsafe { beltrami_smooth(c.0, options.0, null(), 0, Some(cancel_at_third), null_mut()) };
    expect(s, BELTRAMI_CANCELLED, "cancelled");
    assert_eq!(positions_of(&c), after, "a cancelled flow changed the mesh");

    // Diverged: an explicit step far beyond the stability bound.
    unsafe {
        expect(
            beltrami_flow_options_set_implicit(options.0, false),
            BELTRAMI_OK,
            "",
        );
        expect(
            beltrami_flow_options_set_dt(options.0, 10.0),
            BELTRAMI_OK,
            "",
        );
    }
    let s = unsafe { beltrami_smooth(c.0, options.0, null(), 0, None, null_mut()) };
    expect(s, BELTRAMI_DIVERGED, "step");
    assert_eq!(positions_of(&c), after, "a diverged flow changed the mesh");
}

/// The C call must do what the Rust call does: the same positions, or the same error.
fn same_outcome<T>(status: beltrami_status, rust: &beltrami::Result<T>, what: &str) -> bool {
    match rust {
        Ok(_) => {
            expect(status, BELTRAMI_OK, "");
            true
        }
        Err(e) => {
            assert_ne!(
                status, BELTRAMI_OK,
                "{what}: Rust failed ({e}) but C succeeded"
            );
            assert_eq!(last_error(), e.to_string(), "{what}: messages differ");
            eprintln!("{what}: both fail with: {e}");
            false
        }
    }
}

#[test]
fn hole_filling_and_fairing_equal_the_rust_api() {
    let cone = shapes::cone(16, 4, 1.0);
    let c = CMesh::new(&cone);
    let options = FairOpts::new();
    let mut out = null_mut();
    let s = unsafe { beltrami_fill_holes(c.0, options.0, &mut out) };
    let want = beltrami::fairing::fill_holes(&cone, &beltrami::fairing::FairOptions::default());
    if same_outcome(s, &want, "fill_holes") {
        let want = want.unwrap();
        let filled = CMesh(out);
        let got = positions_of(&filled);
        assert_eq!(got, want.positions().as_flattened());
        assert_eq!(
            got[..3 * cone.vertex_count()],
            *cone.positions().as_flattened(),
            "original vertices moved"
        );
        let mut flags = vec![0u8; want.vertex_count()];
        unsafe {
            expect(
                beltrami_mesh_boundary_flags(filled.0, flags.as_mut_ptr(), flags.len()),
                BELTRAMI_OK,
                "",
            )
        };
        assert!(
            flags.iter().all(|&f| f == 0),
            "the filled mesh still has a boundary"
        );
    } else {
        assert!(out.is_null(), "out written on failure");
    }

    // Fairing the unfaired patch as a region: equal to the Rust call, the rest untouched.
    let (patch, original) = beltrami::fairing::initial_patch(&cone).unwrap();
    let topology = Topology::new(&patch).unwrap();
    let c = CMesh::new(&patch);
    let region: Vec<u8> = (0..patch.vertex_count())
        .map(|i| (i >= original) as u8)
        .collect();
    let s = unsafe {
        beltrami_fair_region(
            c.0,
            options.0,
            region.as_ptr(),
            region.len(),
            None,
            null_mut(),
        )
    };
    let mut again = patch.clone();
    let region_bool: Vec<bool> = region.iter().map(|&r| r != 0).collect();
    let rust = beltrami::fairing::fair_region(
        &mut again,
        &topology,
        &region_bool,
        &Default::default(),
        &mut |_, _| true,
    );
    let ok = same_outcome(s, &rust, "fair_region");
    let got = positions_of(&c);
    if ok {
        assert_eq!(got, again.positions().as_flattened());
        assert_ne!(
            got,
            patch.positions().as_flattened(),
            "fairing moved nothing"
        );
    } else {
        assert_eq!(
            got,
            patch.positions().as_flattened(),
            "a failed fairing changed the mesh"
        );
    }
    assert_eq!(
        got[..3 * original],
        patch.positions().as_flattened()[..3 * original],
        "vertices outside the region moved"
    );
}

#[test]
fn connectivity_defects_are_listed_not_refused() {
    // Two faces with the same orientation of edge (0, 2), and a third face on it.
    let quad = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let bad = [0, 1, 2, 0, 2, 3, 2, 0, 3];
    let mesh = CMesh::new(&TriMesh::from_flat(&quad, &bad).unwrap());
    let mut count = 0usize;
    let s = unsafe { beltrami_mesh_defects(mesh.0, null_mut(), 0, &mut count) };
    expect(s, BELTRAMI_OK, "");
    let mut defects = vec![beltrami_defect::default(); count];
    let s = unsafe { beltrami_mesh_defects(mesh.0, defects.as_mut_ptr(), count, &mut count) };
    expect(s, BELTRAMI_OK, "");
    let want = Topology::new(&TriMesh::from_flat(&quad, &bad).unwrap())
        .unwrap()
        .defects()
        .to_vec();
    assert_eq!(defects.len(), want.len());
    for (d, w) in defects.iter().zip(&want) {
        let (a, b, c) = w.elements();
        assert_eq!(
            (d.kind, d.first, d.second, d.count),
            (w.code(), a as u64, b as u64, c as u64)
        );
    }
    assert!(defects
        .iter()
        .any(|d| d.kind == 2 && (d.first, d.second, d.count) == (0, 2, 3)));
    let mut flags = [9u8; 4];
    let s = unsafe { beltrami_mesh_non_manifold_flags(mesh.0, flags.as_mut_ptr(), 4) };
    expect(s, BELTRAMI_OK, "");
    assert_eq!(flags, [1, 0, 1, 0]);
    // A fan-based operator flags the two ends of the edge.
    let op = COp::new(&mesh, beltrami_scheme::BELTRAMI_SCHEME_FITTING, -1.0);
    let mut status = [0u8; 4];
    let s = unsafe { beltrami_operator_vertex_status(op.0, status.as_mut_ptr(), 4) };
    expect(s, BELTRAMI_OK, "");
    assert_eq!(status[0], beltrami::VertexStatus::NonManifold as u8);
    let name = |s: u8| unsafe { CStr::from_ptr(beltrami_vertex_status_name(s)) };
    assert_eq!(name(20).to_str().unwrap(), "non-manifold");
    assert_eq!(name(0).to_str().unwrap(), "valid");
    assert_eq!(name(21).to_str().unwrap(), "unknown");
}

#[test]
fn orient_turns_flipped_faces_back() {
    let sphere = shapes::icosphere(1.0, 2);
    let coords = sphere.positions().as_flattened().to_vec();
    let mut indices = sphere.faces().as_flattened().to_vec();
    for f in [3usize, 10, 11, 40] {
        indices.swap(3 * f + 1, 3 * f + 2);
    }
    let mut out = vec![0u32; indices.len()];
    let (mut flipped, mut non_orientable) = (0usize, 9usize);
    let s = unsafe {
        beltrami_orient(
            coords.as_ptr(),
            coords.len(),
            indices.as_ptr(),
            indices.len(),
            out.as_mut_ptr(),
            out.len(),
            &mut flipped,
            &mut non_orientable,
        )
    };
    expect(s, BELTRAMI_OK, "");
    assert_eq!((flipped, non_orientable), (4, 0));
    assert_eq!(out, sphere.faces().as_flattened());
}

#[test]
fn orienting_in_place_is_refused_and_leaves_the_indices() {
    // No mesh is built (no rayon work), so Stacked Borrows runs this too: the overlap is refused
    // on the raw pointers, before a shared and a mutable slice of one buffer exist.
    let sphere = shapes::icosahedron(1.0);
    let coords = sphere.positions().as_flattened().to_vec();
    let mut indices = sphere.faces().as_flattened().to_vec();
    let before = indices.clone();
    let (mut flipped, mut non_orientable) = (7usize, 7usize);
    let s = unsafe {
        beltrami_orient(
            coords.as_ptr(),
            coords.len(),
            indices.as_ptr(),
            indices.len(),
            indices.as_mut_ptr(),
            indices.len(),
            &mut flipped,
            &mut non_orientable,
        )
    };
    expect(
        s,
        BELTRAMI_INVALID_OPTION,
        "indices and out_indices overlap",
    );
    assert_eq!(indices, before);
    assert_eq!((flipped, non_orientable), (7, 7));
}

/// Rows, columns, row offsets, column indices and values.
type CsrArrays = (usize, usize, Vec<u32>, Vec<u32>, Vec<f64>);

/// A matrix read by the two-call rule through one of the CSR entry points.
type CsrCall = unsafe extern "C" fn(
    *const beltrami_operator,
    *mut u32,
    usize,
    *mut u32,
    usize,
    *mut f64,
    usize,
    *mut usize,
    *mut usize,
    *mut usize,
) -> beltrami_status;

fn csr_by(call: CsrCall, op: &COp) -> CsrArrays {
    let (mut rows, mut cols, mut nnz) = (0, 0, 0);
    let s = unsafe {
        call(
            op.0,
            null_mut(),
            0,
            null_mut(),
            0,
            null_mut(),
            0,
            &mut rows,
            &mut cols,
            &mut nnz,
        )
    };
    expect(s, BELTRAMI_OK, "");
    let (mut ro, mut ci, mut va) = (vec![0u32; rows + 1], vec![0u32; nnz], vec![0.0; nnz]);
    let (ro_len, ci_len, va_len) = (ro.len(), ci.len(), va.len());
    let s = unsafe {
        call(
            op.0,
            ro.as_mut_ptr(),
            ro_len,
            ci.as_mut_ptr(),
            ci_len,
            va.as_mut_ptr(),
            va_len,
            &mut rows,
            &mut cols,
            &mut nnz,
        )
    };
    expect(s, BELTRAMI_OK, "");
    (rows, cols, ro, ci, va)
}

fn assert_csr_eq(got: &CsrArrays, m: &beltrami::operator::SparseMatrix, what: &str) {
    assert_eq!((got.0, got.1), (m.nrows(), m.ncols()), "{what}: shape");
    assert_eq!(got.2, m.row_offsets(), "{what}: row offsets");
    assert_eq!(got.3, m.col_indices(), "{what}: columns");
    assert_eq!(got.4, m.values(), "{what}: values");
}

const PAIR_SCHEMES: [(beltrami_scheme, Scheme); 4] = [
    (
        beltrami_scheme::BELTRAMI_SCHEME_UMBRELLA_COT,
        Scheme::UmbrellaCot,
    ),
    (beltrami_scheme::BELTRAMI_SCHEME_POLTHIER, Scheme::Polthier),
    (beltrami_scheme::BELTRAMI_SCHEME_DESBRUN, Scheme::Desbrun),
    (beltrami_scheme::BELTRAMI_SCHEME_MEYER, Scheme::Meyer),
];

const MASS_KINDS: [(beltrami_mass_kind, Option<beltrami::operator::MassKind>); 5] = {
    use beltrami::operator::MassKind as K;
    use beltrami_mass_kind::*;
    [
        (BELTRAMI_MASS_KIND_SCHEME, None),
        (BELTRAMI_MASS_KIND_BARYCENTRIC, Some(K::Barycentric)),
        (BELTRAMI_MASS_KIND_VORONOI, Some(K::Voronoi)),
        (BELTRAMI_MASS_KIND_MIXED, Some(K::Mixed)),
        (BELTRAMI_MASS_KIND_GALERKIN, Some(K::Galerkin)),
    ]
};

fn op_with_mass(c: &CMesh, scheme: beltrami_scheme, kind: beltrami_mass_kind) -> COp {
    let mut out = null_mut();
    let s = unsafe { beltrami_operator_new_with_mass(c.0, scheme.into(), kind.into(), &mut out) };
    expect(s, BELTRAMI_OK, "");
    COp(out)
}

#[test]
fn stiffness_and_mass_equal_the_rust_pair() {
    // A closed sphere and a jittered grid (a boundary, obtuse corners for voronoi's negative shares).
    for mesh in [
        shapes::icosphere(1.3, 2),
        shapes::jittered_grid(6, 5, 0.3, 11),
    ] {
        let topology = Topology::new(&mesh).unwrap();
        let n = mesh.vertex_count();
        let c = CMesh::new(&mesh);
        for (cs, rs) in PAIR_SCHEMES {
            for (ck, rk) in MASS_KINDS {
                let rust =
                    beltrami::operator::assemble_with_pair(&mesh, &topology, rs, rk).unwrap();
                let op = op_with_mass(&c, cs, ck);
                let what = format!("{rs}/{ck:?}");
                assert_csr_eq(&csr_of_op(&op), rust.matrix(), &format!("{what} L"));
                let stiffness = csr_by(beltrami_operator_stiffness_csr, &op);
                assert_csr_eq(&stiffness, rust.stiffness().unwrap(), &format!("{what} C"));
                let m = rust.mass().unwrap();
                let mass = csr_by(beltrami_operator_mass_csr, &op);
                assert_csr_eq(&mass, &m.to_sparse(), &format!("{what} M"));
                let mut d = vec![7.0; n];
                let s = unsafe { beltrami_operator_mass_diagonal(op.0, d.as_mut_ptr(), n) };
                match m.diagonal() {
                    Some(want) => {
                        expect(s, BELTRAMI_OK, "");
                        assert_eq!(d, want, "{what} diagonal");
                        // A lumped M has one stored entry per row.
                        assert_eq!(mass.4.len(), n, "{what}");
                    }
                    None => {
                        expect(s, BELTRAMI_UNSUPPORTED, "beltrami_operator_mass_csr");
                        assert!(d.iter().all(|&x| x == 7.0), "{what}: written on failure");
                    }
                }
            }
        }
    }
}

fn csr_of_op(op: &COp) -> CsrArrays {
    csr_by(beltrami_operator_csr, op)
}

#[test]
fn pair_calls_check_schemes_kinds_and_lengths() {
    let mesh = shapes::icosphere(1.0, 1);
    let n = mesh.vertex_count();
    let c = CMesh::new(&mesh);
    let mut out = null_mut();
    let meyer = beltrami_scheme::BELTRAMI_SCHEME_MEYER;
    let mixed = beltrami_mass_kind::BELTRAMI_MASS_KIND_MIXED;
    unsafe {
        let s = beltrami_operator_new_with_mass(c.0, meyer.into(), RawMassKind(5), &mut out);
        expect(
            s,
            BELTRAMI_INVALID_OPTION,
            "mass kind value 5 is not a beltrami_mass_kind",
        );
        let s = beltrami_operator_new_with_mass(c.0, RawScheme(99), mixed.into(), &mut out);
        expect(s, BELTRAMI_INVALID_OPTION, "scheme value 99");
        let mayer = beltrami_scheme::BELTRAMI_SCHEME_MAYER;
        let s = beltrami_operator_new_with_mass(c.0, mayer.into(), mixed.into(), &mut out);
        expect(
            s,
            BELTRAMI_UNSUPPORTED,
            "scheme 'mayer' has no stiffness/mass pair",
        );
        assert!(out.is_null(), "no handle written on failure");
        let s = beltrami_operator_new_with_mass(null(), meyer.into(), mixed.into(), &mut out);
        expect(s, BELTRAMI_NULL_ARGUMENT, "mesh is NULL");
        let s = beltrami_operator_new_with_mass(c.0, meyer.into(), mixed.into(), null_mut());
        expect(s, BELTRAMI_NULL_ARGUMENT, "out is NULL");
    }

    // An operator without a pair.
    let plain = COp::new(&c, meyer, 0.0);
    let (mut r, mut cc, mut z) = (0, 0, 0);
    for call in [
        beltrami_operator_stiffness_csr as CsrCall,
        beltrami_operator_mass_csr,
    ] {
        let s = unsafe {
            call(
                plain.0,
                null_mut(),
                0,
                null_mut(),
                0,
                null_mut(),
                0,
                &mut r,
                &mut cc,
                &mut z,
            )
        };
        expect(s, BELTRAMI_UNSUPPORTED, "beltrami_operator_new_with_mass");
    }
    let mut d = vec![0.0; n];
    let s = unsafe { beltrami_operator_mass_diagonal(plain.0, d.as_mut_ptr(), n) };
    expect(s, BELTRAMI_UNSUPPORTED, "keeps no stiffness/mass pair");

    // Sizes first; wrong lengths and NULL out-pointers are refused and write nothing.
    let op = op_with_mass(&c, meyer, beltrami_mass_kind::BELTRAMI_MASS_KIND_GALERKIN);
    let s = unsafe {
        beltrami_operator_mass_csr(
            op.0,
            null_mut(),
            0,
            null_mut(),
            0,
            null_mut(),
            0,
            &mut r,
            &mut cc,
            &mut z,
        )
    };
    expect(s, BELTRAMI_OK, "");
    // Galerkin: the diagonal and one entry per edge each way.
    assert_eq!((r, cc, z), (n, n, n + 2 * (3 * mesh.face_count() / 2)));
    let mut ro = vec![9u32; r];
    let s = unsafe {
        beltrami_operator_mass_csr(
            op.0,
            ro.as_mut_ptr(),
            r,
            null_mut(),
            0,
            null_mut(),
            0,
            &mut r,
            &mut cc,
            &mut z,
        )
    };
    expect(
        s,
        BELTRAMI_INVALID_LENGTH,
        &format!("row_offsets has length {n}, expected {}", n + 1),
    );
    assert!(ro.iter().all(|&x| x == 9));
    let s = unsafe {
        beltrami_operator_stiffness_csr(
            op.0,
            null_mut(),
            0,
            null_mut(),
            0,
            null_mut(),
            0,
            null_mut(),
            &mut cc,
            &mut z,
        )
    };
    expect(s, BELTRAMI_NULL_ARGUMENT, "out_rows is NULL");
    let mut d = vec![0.0; n + 1];
    let lumped = op_with_mass(&c, meyer, mixed);
    let s = unsafe { beltrami_operator_mass_diagonal(lumped.0, d.as_mut_ptr(), n + 1) };
    expect(
        s,
        BELTRAMI_INVALID_LENGTH,
        &format!("out has length {}, expected {n}", n + 1),
    );
    let s = unsafe { beltrami_operator_mass_diagonal(lumped.0, null_mut(), n) };
    expect(s, BELTRAMI_NULL_ARGUMENT, "out is NULL");
}

#[test]
fn principal_curvatures_equal_the_rust_jet() {
    for mesh in [
        shapes::icosphere(2.0, 3),
        shapes::jittered_grid(7, 6, 0.3, 5),
    ] {
        let topology = Topology::new(&mesh).unwrap();
        let n = mesh.vertex_count();
        let c = CMesh::new(&mesh);
        let rust = beltrami::operator::jet::principal_curvatures(&mesh, &topology).unwrap();
        let (mut k1, mut k2, mut st) = (vec![0.0; n], vec![0.0; n], vec![0u8; n]);
        let (mut d1, mut d2, mut nn) = (vec![0.0; 3 * n], vec![0.0; 3 * n], vec![0.0; 3 * n]);
        let s = unsafe {
            beltrami_principal_curvatures(
                c.0,
                k1.as_mut_ptr(),
                k2.as_mut_ptr(),
                d1.as_mut_ptr(),
                d2.as_mut_ptr(),
                nn.as_mut_ptr(),
                st.as_mut_ptr(),
                n,
            )
        };
        expect(s, BELTRAMI_OK, "");
        assert_eq!(k1, rust.k1);
        assert_eq!(k2, rust.k2);
        assert_eq!(d1, rust.d1.as_flattened());
        assert_eq!(d2, rust.d2.as_flattened());
        assert_eq!(nn, rust.normal.as_flattened());
        let want: Vec<u8> = rust.status.iter().map(|s| *s as u8).collect();
        assert_eq!(st, want);
        // Skipped outputs leave the others as they were.
        let mut only = vec![0.0; n];
        let s = unsafe {
            beltrami_principal_curvatures(
                c.0,
                null_mut(),
                only.as_mut_ptr(),
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                n,
            )
        };
        expect(s, BELTRAMI_OK, "");
        assert_eq!(only, rust.k2);
    }
    // The sphere of radius 2: k1 = k2 = 1/2.
    let mesh = shapes::icosphere(2.0, 3);
    let n = mesh.vertex_count();
    let c = CMesh::new(&mesh);
    let (mut k1, mut k2) = (vec![0.0; n], vec![0.0; n]);
    let s = unsafe {
        beltrami_principal_curvatures(
            c.0,
            k1.as_mut_ptr(),
            k2.as_mut_ptr(),
            null_mut(),
            null_mut(),
            null_mut(),
            null_mut(),
            n,
        )
    };
    expect(s, BELTRAMI_OK, "");
    assert!(k1.iter().chain(&k2).all(|k| (k - 0.5).abs() < 5e-3));
    assert!(k1.iter().zip(&k2).all(|(a, b)| a >= b));
}

#[test]
fn principal_curvatures_check_lengths_and_nulls() {
    let mesh = shapes::icosphere(1.0, 1);
    let n = mesh.vertex_count();
    let c = CMesh::new(&mesh);
    let mut k1 = vec![3.0; n];
    let mut d1 = vec![3.0; 3 * n];
    let nul = null_mut();
    unsafe {
        let s = beltrami_principal_curvatures(
            c.0,
            k1.as_mut_ptr(),
            nul,
            nul,
            nul,
            nul,
            null_mut(),
            n + 1,
        );
        expect(
            s,
            BELTRAMI_INVALID_LENGTH,
            &format!("n has length {}, expected {n}", n + 1),
        );
        let s = beltrami_principal_curvatures(
            null(),
            k1.as_mut_ptr(),
            nul,
            nul,
            nul,
            nul,
            null_mut(),
            n,
        );
        expect(s, BELTRAMI_NULL_ARGUMENT, "mesh is NULL");
        // A misaligned d1 is refused before k1 is written.
        let bad = (d1.as_mut_ptr() as *mut u8).add(1) as *mut f64;
        let s =
            beltrami_principal_curvatures(c.0, k1.as_mut_ptr(), nul, bad, nul, nul, null_mut(), n);
        expect(s, BELTRAMI_NULL_ARGUMENT, "d1 is misaligned");
        // d1 and normal sharing one value.
        let mut shared = vec![3.0; 6 * n - 1];
        let s = beltrami_principal_curvatures(
            c.0,
            k1.as_mut_ptr(),
            nul,
            shared.as_mut_ptr(),
            nul,
            shared.as_mut_ptr().add(3 * n - 1),
            null_mut(),
            n,
        );
        expect(s, BELTRAMI_INVALID_OPTION, "d1 and normal overlap");
        assert!(shared.iter().all(|&x| x == 3.0), "written on failure");
    }
    assert!(
        k1.iter().chain(&d1).all(|&x| x == 3.0),
        "written on failure"
    );
}
