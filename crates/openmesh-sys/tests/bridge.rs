//! C++ exceptions thrown by the bridge come back as `Err` with their message; good input goes
//! through.

use openmesh_sys::ffi;

#[test]
fn unreadable_file_is_an_error_with_openmesh_message() {
    let dir = std::env::temp_dir().join(format!("openmesh-sys-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missing = dir.join("missing.off");
    let corrupt_om = dir.join("corrupt.om");
    std::fs::write(&corrupt_om, "not OpenMesh's binary format\n").unwrap();
    let corrupt_ply = dir.join("corrupt.ply");
    std::fs::write(&corrupt_ply, "ply\nformat nonsense 1.0\nend_header\n").unwrap();
    for path in [&missing, &corrupt_om, &corrupt_ply] {
        // SAFETY: the only IO call of this test binary at this moment (one test).
        let err = unsafe { ffi::read_mesh(path.to_str().unwrap()) }
            .err()
            .unwrap_or_else(|| panic!("{} was read", path.display()));
        assert!(
            err.what().contains("OpenMesh could not read the file"),
            "{}",
            err.what()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rejected_face_and_bad_property_are_errors_naming_them() {
    let positions = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let err = ffi::new_mesh(&positions, &[0, 1, 3]).err().unwrap();
    assert!(err.what().contains("rejected face 0"), "{}", err.what());

    let mut mesh = ffi::new_mesh(&positions, &[0, 1, 2]).unwrap();
    assert_eq!(ffi::positions(&mesh), positions);
    assert_eq!(ffi::faces(&mesh), [0, 1, 2]);
    let err = ffi::add_vertex_scalar(mesh.pin_mut(), "v:normals", &[0.0; 3])
        .err()
        .unwrap();
    assert!(err.what().contains("reserved form"), "{}", err.what());
    let err = ffi::add_vertex_scalar(mesh.pin_mut(), "height", &[0.0; 2])
        .err()
        .unwrap();
    assert!(
        err.what().contains("one value per vertex"),
        "{}",
        err.what()
    );
    let err = ffi::vertex_scalar(&mesh, "height").err().unwrap();
    assert!(err.what().contains("no double vertex property 'height'"));
    ffi::add_vertex_scalar(mesh.pin_mut(), "height", &[1.0, 2.0, 3.0]).unwrap();
    assert!(ffi::has_vertex_scalar(&mesh, "height").unwrap());
    assert_eq!(
        ffi::vertex_scalar(&mesh, "height").unwrap(),
        [1.0, 2.0, 3.0]
    );
}
