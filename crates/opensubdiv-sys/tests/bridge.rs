//! C++ exceptions thrown by the bridge come back as `Err` with their message; good input goes
//! through.

use opensubdiv_sys::ffi::{self, Boundary};

/// A tetrahedron, outward oriented.
const POSITIONS: [f64; 12] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
const FACES: [u32; 12] = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];

#[test]
fn bad_input_is_an_error_with_its_message() {
    // The tests of this binary run one at a time here: each holds the lock below.
    let _guard = LOCK.lock().unwrap();
    let mut faces = FACES;
    faces[7] = 4;
    // SAFETY: calls are serialised by LOCK.
    let err = unsafe { ffi::limit(&POSITIONS, &faces, Boundary::EdgeOnly, &[], 0) }.unwrap_err();
    assert!(
        err.what()
            .contains("face 2 has a vertex index out of range"),
        "{}",
        err.what()
    );
    // SAFETY: as above.
    let err =
        unsafe { ffi::limit(&POSITIONS, &FACES, Boundary::EdgeOnly, &[1.0; 3], 1) }.unwrap_err();
    assert!(err.what().contains("values per vertex"), "{}", err.what());
    // SAFETY: as above.
    let err = unsafe { ffi::subdivide(&POSITIONS, &FACES, Boundary::EdgeOnly, 9) }.unwrap_err();
    assert!(err.what().contains("too many levels"), "{}", err.what());
    // SAFETY: as above.
    let err = unsafe { ffi::limit_jets(&[], &[], Boundary::EdgeOnly) }.unwrap_err();
    assert!(err.what().contains("empty"), "{}", err.what());
}

#[test]
fn good_input_gives_every_level_and_limit() {
    let _guard = LOCK.lock().unwrap();
    // SAFETY: calls are serialised by LOCK.
    let levels = unsafe { ffi::subdivide(&POSITIONS, &FACES, Boundary::EdgeOnly, 2) }.unwrap();
    let face_counts: Vec<usize> = levels.iter().map(|l| l.faces.len() / 3).collect();
    assert_eq!(face_counts, [4, 16, 64]);
    assert_eq!(levels[0].positions, POSITIONS);
    // SAFETY: as above.
    let limit = unsafe { ffi::limit(&POSITIONS, &FACES, Boundary::EdgeOnly, &[], 0) }.unwrap();
    // Loop's limit mask at a vertex of valence n is (1 - nχ)·p + χ·Σ ring, χ = 1/(n + 3/(8β)),
    // β = (5/8 - (3/8 + cos(2π/n)/4)²)/n; valence 3 gives β = 3/16, χ = 1/5.
    for v in 0..4 {
        for d in 0..3 {
            let ring: f64 = (0..4)
                .filter(|&u| u != v)
                .map(|u| POSITIONS[3 * u + d])
                .sum();
            let expected = 0.4 * POSITIONS[3 * v + d] + 0.2 * ring;
            let got = limit.positions[3 * v + d];
            assert!(
                (got - expected).abs() < 1e-15,
                "vertex {v}: {got} vs {expected}"
            );
        }
    }
}

static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
