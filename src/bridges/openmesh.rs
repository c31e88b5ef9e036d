//! Mesh files through OpenMesh itself: every format its IO manager knows (OBJ, OFF, PLY, STL, OM,
//! chosen by the file's extension) read into and written from a [`TriMesh`], and computed scalars
//! stored as persistent double vertex properties in `.om` files (OpenMesh's own format, the only
//! one that keeps custom properties).
//!
//! Reading: OpenMesh splits polygons into triangle fans and, being a half-edge structure, drops
//! faces that would make the mesh non-manifold (with a message on its error stream). Vertex order is
//! the file's, except for STL, where OpenMesh merges the corners of the facet soup by position.
//! Writing: OpenMesh's OBJ, OFF, PLY and STL writers store single-precision coordinates (each
//! coordinate comes back as the nearest `f32`, exactly: text is written with 17 digits); only `.om`
//! keeps `f64`. Property names of the form `x:…` are OpenMesh's standard properties, which its `.om`
//! writer skips, so they are refused. OpenMesh's PLY writer stores the properties too (as `double`
//! vertex properties), readable by [`crate::io::read_ply_with_properties`] when the `io` feature is on.
//! Calls are serialised: OpenMesh's readers and writers are process-wide singletons with state.

use std::ffi::{c_char, CString};
use std::path::Path;
use std::sync::Mutex;

use super::{message, MESSAGE_LEN};
use crate::error::{Error, Result};
use crate::mesh::TriMesh;

static LOCK: Mutex<()> = Mutex::new(());

mod ffi {
    use std::ffi::c_char;

    /// Opaque mesh read by the C++ side.
    #[repr(C)]
    pub struct OmMesh {
        _private: [u8; 0],
    }

    extern "C" {
        pub fn beltrami_om_read(
            path: *const c_char,
            names: *const *const c_char,
            n_names: usize,
            out: *mut *mut OmMesh,
            err: *mut c_char,
            err_len: usize,
        ) -> i32;
        pub fn beltrami_om_mesh_sizes(
            m: *const OmMesh,
            n_vertices: *mut usize,
            n_faces: *mut usize,
        );
        pub fn beltrami_om_mesh_copy(m: *const OmMesh, positions: *mut f64, faces: *mut u32)
            -> i32;
        pub fn beltrami_om_mesh_scalar(m: *const OmMesh, k: usize, values: *mut f64) -> i32;
        pub fn beltrami_om_mesh_free(m: *mut OmMesh);
        pub fn beltrami_om_write(
            path: *const c_char,
            positions: *const f64,
            n_vertices: usize,
            faces: *const u32,
            n_faces: usize,
            binary: i32,
            names: *const *const c_char,
            scalars: *const f64,
            n_scalars: usize,
            err: *mut c_char,
            err_len: usize,
        ) -> i32;
    }
}

/// Text or binary encoding, for the formats that have both (PLY, STL, OM; OM is always binary).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// The format's text form where it has one. The default.
    #[default]
    Text,
    /// The format's binary form.
    Binary,
}

/// Reads a mesh file in any format OpenMesh supports (chosen by its extension).
///
/// # Errors
/// [`Error::Io`] naming the path when OpenMesh cannot read it (missing file, unknown extension,
/// malformed content); the errors of [`TriMesh::new`] for what it read (e.g. an empty mesh).
pub fn read(path: impl AsRef<Path>) -> Result<TriMesh> {
    Ok(read_with_scalars(path, &[])?.0)
}

/// Reads a mesh and the double vertex properties called `names`: one entry per name, `None` when
/// the file does not carry it (properties are restored from `.om` files only).
///
/// # Errors
/// As [`read`]; [`Error::InvalidOption`] for a name containing NUL or of the form `x:…`.
pub fn read_with_scalars(
    path: impl AsRef<Path>,
    names: &[&str],
) -> Result<(TriMesh, Vec<Option<Vec<f64>>>)> {
    let path = path.as_ref();
    let c_path = c_path(path)?;
    let c_names = c_names(names)?;
    let name_ptrs: Vec<*const c_char> = c_names.iter().map(|s| s.as_ptr()).collect();
    let mut err = [0 as c_char; MESSAGE_LEN];
    let mut m: *mut ffi::OmMesh = std::ptr::null_mut();
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    // SAFETY: NUL-terminated strings and arrays of the given lengths; `m` receives an owned pointer.
    let status = unsafe {
        ffi::beltrami_om_read(
            c_path.as_ptr(),
            name_ptrs.as_ptr(),
            name_ptrs.len(),
            &mut m,
            err.as_mut_ptr(),
            err.len(),
        )
    };
    if status != 0 || m.is_null() {
        return Err(Error::Io {
            path: path.display().to_string(),
            message: message(&err),
        });
    }
    struct Owned(*mut ffi::OmMesh);
    impl Drop for Owned {
        fn drop(&mut self) {
            // SAFETY: the pointer came from beltrami_om_read and is freed once.
            unsafe { ffi::beltrami_om_mesh_free(self.0) }
        }
    }
    let owned = Owned(m);
    let (mut nv, mut nf) = (0usize, 0usize);
    // SAFETY: a live mesh; the buffers have the sizes it reports.
    unsafe { ffi::beltrami_om_mesh_sizes(owned.0, &mut nv, &mut nf) };
    let mut p = vec![0.0; 3 * nv];
    let mut f = vec![0u32; 3 * nf];
    // SAFETY: as above.
    unsafe { ffi::beltrami_om_mesh_copy(owned.0, p.as_mut_ptr(), f.as_mut_ptr()) };
    let mut scalars = Vec::with_capacity(names.len());
    for k in 0..names.len() {
        let mut values = vec![0.0; nv];
        // SAFETY: `values` holds one double per vertex.
        let found = unsafe { ffi::beltrami_om_mesh_scalar(owned.0, k, values.as_mut_ptr()) };
        scalars.push((found == 1).then_some(values));
    }
    let positions = p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let faces = f.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    Ok((TriMesh::new(positions, faces)?, scalars))
}

/// Writes `mesh` in the format of the path's extension, as text where the format allows.
///
/// # Errors
/// See [`write_with`].
pub fn write(path: impl AsRef<Path>, mesh: &TriMesh) -> Result<()> {
    write_with(path, mesh, Encoding::Text, &[])
}

/// Writes `mesh` with the given encoding and, as persistent double vertex properties (kept by the
/// `.om` and PLY writers), the named `scalars` (one value per vertex each).
///
/// # Errors
/// [`Error::LengthMismatch`] for a field of the wrong length, [`Error::InvalidOption`] for a name
/// containing NUL or of the reserved form `x:…`, or a path that is not valid UTF-8, [`Error::External`] when OpenMesh rejects a face
/// (naming it: a non-manifold configuration), [`Error::Io`] when the file cannot be written or the
/// extension is unknown.
pub fn write_with(
    path: impl AsRef<Path>,
    mesh: &TriMesh,
    encoding: Encoding,
    scalars: &[(&str, &[f64])],
) -> Result<()> {
    let path = path.as_ref();
    let n = mesh.vertex_count();
    for (_, values) in scalars {
        if values.len() != n {
            return Err(Error::LengthMismatch {
                what: "vertex property",
                expected: n,
                found: values.len(),
            });
        }
    }
    let names: Vec<&str> = scalars.iter().map(|(name, _)| *name).collect();
    let c_names = c_names(&names)?;
    let name_ptrs: Vec<*const c_char> = c_names.iter().map(|s| s.as_ptr()).collect();
    let values: Vec<f64> = scalars
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .collect();
    let c_path = c_path(path)?;
    let pos: Vec<f64> = mesh.positions().iter().flatten().copied().collect();
    let idx: Vec<u32> = mesh.faces().iter().flatten().copied().collect();
    let mut err = [0 as c_char; MESSAGE_LEN];
    let status = {
        let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: every array has the length passed with it; strings are NUL-terminated.
        unsafe {
            ffi::beltrami_om_write(
                c_path.as_ptr(),
                pos.as_ptr(),
                n,
                idx.as_ptr(),
                mesh.face_count(),
                (encoding == Encoding::Binary) as i32,
                name_ptrs.as_ptr(),
                values.as_ptr(),
                scalars.len(),
                err.as_mut_ptr(),
                err.len(),
            )
        }
    };
    match status {
        0 => Ok(()),
        4 => Err(Error::External {
            library: "OpenMesh",
            message: message(&err),
        }),
        _ => Err(Error::Io {
            path: path.display().to_string(),
            message: message(&err),
        }),
    }
}

fn c_path(path: &Path) -> Result<CString> {
    let text = path.to_str().ok_or_else(|| Error::InvalidOption {
        name: "path",
        message: format!("{} is not valid UTF-8", path.display()),
    })?;
    CString::new(text).map_err(|_| Error::InvalidOption {
        name: "path",
        message: format!("{text} contains a NUL byte"),
    })
}

fn c_names(names: &[&str]) -> Result<Vec<CString>> {
    names
        .iter()
        .map(|name| {
            if name.as_bytes().get(1) == Some(&b':') {
                return Err(Error::InvalidOption {
                    name: "property name",
                    message: format!("{name:?} has OpenMesh's reserved form 'x:...'"),
                });
            }
            CString::new(*name).map_err(|_| Error::InvalidOption {
                name: "property name",
                message: format!("{name:?} contains a NUL byte"),
            })
        })
        .collect()
}
