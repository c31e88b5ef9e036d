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

use std::fmt::Display;
use std::path::Path;
use std::sync::Mutex;

use openmesh_sys::ffi;

use crate::error::{Error, Result};
use crate::mesh::TriMesh;

static LOCK: Mutex<()> = Mutex::new(());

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
/// As [`read`]; [`Error::InvalidOption`] for a name containing NUL or of the form `x:…`, or a path
/// that is not valid UTF-8.
pub fn read_with_scalars(
    path: impl AsRef<Path>,
    names: &[&str],
) -> Result<(TriMesh, Vec<Option<Vec<f64>>>)> {
    let path = path.as_ref();
    let text = path_text(path)?;
    check_names(names)?;
    let mesh = {
        let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: OpenMesh's IO manager is only used under LOCK.
        unsafe { ffi::read_mesh(text) }.map_err(|e| io_error(path, e))?
    };
    let mut scalars = Vec::with_capacity(names.len());
    for name in names {
        let values = if ffi::has_vertex_scalar(&mesh, name).map_err(external)? {
            Some(ffi::vertex_scalar(&mesh, name).map_err(external)?)
        } else {
            None
        };
        scalars.push(values);
    }
    let positions = ffi::positions(&mesh)
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let faces = ffi::faces(&mesh)
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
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
/// containing NUL or of the reserved form `x:…`, or a path that is not valid UTF-8,
/// [`Error::External`] when OpenMesh rejects a face (naming it: a non-manifold configuration) or a
/// property name comes twice,
/// [`Error::Io`] when the file cannot be written or the extension is unknown.
pub fn write_with(
    path: impl AsRef<Path>,
    mesh: &TriMesh,
    encoding: Encoding,
    scalars: &[(&str, &[f64])],
) -> Result<()> {
    let path = path.as_ref();
    let n = mesh.vertex_count();
    for (_, values) in scalars {
        crate::error::check_len("vertex property", n, values.len())?;
    }
    let names: Vec<&str> = scalars.iter().map(|(name, _)| *name).collect();
    check_names(&names)?;
    let text = path_text(path)?;
    let positions: Vec<f64> = mesh.positions().iter().flatten().copied().collect();
    let faces: Vec<u32> = mesh.faces().iter().flatten().copied().collect();
    let mut om = ffi::new_mesh(&positions, &faces).map_err(external)?;
    for (name, values) in scalars {
        ffi::add_vertex_scalar(om.pin_mut(), name, values).map_err(external)?;
    }
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    // SAFETY: OpenMesh's IO manager is only used under LOCK.
    unsafe { ffi::write_mesh(&om, text, encoding == Encoding::Binary) }
        .map_err(|e| io_error(path, e))
}

/// The failure of a read or write, from the C++ exception's message.
fn io_error(path: &Path, exception: impl Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: exception.to_string(),
    }
}

fn external(exception: impl Display) -> Error {
    Error::External {
        library: "OpenMesh",
        message: exception.to_string(),
    }
}

fn path_text(path: &Path) -> Result<&str> {
    let text = path.to_str().ok_or_else(|| Error::InvalidOption {
        name: "path",
        message: format!("{} is not valid UTF-8", path.display()),
    })?;
    if text.contains('\0') {
        return Err(Error::InvalidOption {
            name: "path",
            message: format!("{text:?} contains a NUL byte"),
        });
    }
    Ok(text)
}

fn check_names(names: &[&str]) -> Result<()> {
    for name in names {
        let message = if name.as_bytes().get(1) == Some(&b':') {
            format!("{name:?} has OpenMesh's reserved form 'x:...'")
        } else if name.contains('\0') {
            format!("{name:?} contains a NUL byte")
        } else {
            continue;
        };
        return Err(Error::InvalidOption {
            name: "property name",
            message,
        });
    }
    Ok(())
}
