//! Mesh files: OBJ, PLY (ASCII, binary little- and big-endian), OFF and STL
//! (ASCII and binary).
//!
//! Every reader takes any [`std::io::Read`] (a `File`, a byte slice `&[u8]`, …), reads it whole and
//! parses it from memory, so a count in a header can never make it reserve more than the data could
//! hold. Polygons are fan-triangulated `(v0, v_k, v_k+1)`; faces with fewer than three corners are
//! errors. All vertices of a file are kept in the file's order (STL has no shared vertices: its
//! exactly-equal corner positions are welded, in order of first appearance).
//!
//! Errors: a malformed or truncated file gives [`Error::Parse`] whose `location` is `"line N"`
//! (text) or `"byte N"` (binary); a failing read or write gives [`Error::Io`]; problems of the mesh
//! itself (an index out of range, a repeated corner, a non-finite coordinate) are the errors of
//! [`TriMesh::new`].
//!
//! Text writers print coordinates in the shortest form that parses back to the same `f64`, so text
//! round trips are exact; binary PLY stores `double`s (exact), binary STL stores `float`s.
//!
//! # Examples
//! ```
//! use beltrami::io::{self, Encoding};
//! let mesh = beltrami::shapes::icosphere(1.0, 1);
//! let height: Vec<f64> = mesh.positions().iter().map(|p| p[2]).collect();
//! let mut bytes = Vec::new();
//! io::write_ply(&mut bytes, &mesh, &[("height", &height)], None, Encoding::BinaryLittleEndian)?;
//!
//! let back = io::read_ply_with_properties(&bytes[..])?;
//! assert_eq!(back.mesh, mesh);
//! assert_eq!(back.scalar("height"), Some(&height[..]));
//! # Ok::<(), beltrami::Error>(())
//! ```

mod obj;
mod off;
mod ply;
mod stl;
mod text;

use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::Path;

use crate::error::{Error, Result};
use crate::mesh::TriMesh;

pub use obj::{read_obj, write_obj, write_obj_with_colors};
pub use off::{read_off, write_off, write_off_with_colors};
pub use ply::{read_ply, read_ply_with_properties, write_ply, write_ply_file, PlyMesh};
pub use stl::{read_stl, write_stl};

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ (`.obj`).
    Obj,
    /// Stanford polygon format (`.ply`).
    Ply,
    /// Object File Format (`.off`).
    Off,
    /// Stereolithography (`.stl`).
    Stl,
}

impl Format {
    /// The format named by a path's extension, case-insensitively.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] when the extension is missing or not one of `obj`, `ply`, `off`, `stl`.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("obj") => Ok(Self::Obj),
            Some("ply") => Ok(Self::Ply),
            Some("off") => Ok(Self::Off),
            Some("stl") => Ok(Self::Stl),
            _ => Err(Error::InvalidOption {
                name: "file extension",
                message: format!(
                    "cannot tell the mesh format of {} (expected .obj, .ply, .off or .stl)",
                    path.display()
                ),
            }),
        }
    }

    /// The format's name as errors print it: `"OBJ"`, `"PLY"`, `"OFF"` or `"STL"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Obj => "OBJ",
            Self::Ply => "PLY",
            Self::Off => "OFF",
            Self::Stl => "STL",
        }
    }
}

/// How a format that has both stores its data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Encoding {
    /// Human-readable text.
    Ascii,
    /// Little-endian binary (PLY `binary_little_endian`, and the only binary STL there is).
    #[default]
    BinaryLittleEndian,
}

/// Reads a mesh file, choosing the format by the extension (case-insensitive).
///
/// # Errors
/// [`Error::InvalidOption`] for an unknown extension, [`Error::Io`] when the file cannot be read,
/// [`Error::Parse`] when it is malformed, and the errors of [`TriMesh::new`].
///
/// # Examples
/// ```no_run
/// let mesh = beltrami::io::read("bunny.PLY")?;
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn read(path: impl AsRef<Path>) -> Result<TriMesh> {
    let path = path.as_ref();
    let format = Format::from_path(path)?;
    let bytes = read_file(path)?;
    parse(&bytes, format)
}

/// Reads a mesh of the given format from any reader.
///
/// # Errors
/// As [`read`], with `path` `"<input>"` in [`Error::Io`].
pub fn read_from(reader: impl Read, format: Format) -> Result<TriMesh> {
    let bytes = read_all(reader)?;
    parse(&bytes, format)
}

fn parse(bytes: &[u8], format: Format) -> Result<TriMesh> {
    match format {
        Format::Obj => obj::parse(bytes),
        Format::Ply => ply::parse(bytes).map(|p| p.mesh),
        Format::Off => off::parse(bytes),
        Format::Stl => stl::parse(bytes),
    }
}

/// Writes a mesh, choosing the format by the extension: PLY and STL binary little-endian, OBJ and
/// OFF as text. Use the per-format writers for the other choices or to add PLY properties.
///
/// # Errors
/// [`Error::InvalidOption`] for an unknown extension, [`Error::Io`] when the file cannot be written.
pub fn write(path: impl AsRef<Path>, mesh: &TriMesh) -> Result<()> {
    let path = path.as_ref();
    let format = Format::from_path(path)?;
    write_file(path, |file| match format {
        Format::Obj => write_obj(file, mesh),
        Format::Ply => write_ply(file, mesh, &[], None, Encoding::BinaryLittleEndian),
        Format::Off => write_off(file, mesh),
        Format::Stl => write_stl(file, mesh, Encoding::BinaryLittleEndian),
    })
}

/// Writes a file all or nothing: `body` writes into a new temporary file in the same directory,
/// which is synced and renamed over `path` only when `body` succeeds. On any failure the temporary
/// file is removed and whatever was at `path` before is left as it was, so a full disk or an error
/// halfway never leaves a truncated file. An existing file's permissions are kept.
///
/// Every file writer of this crate and of the `beltrami` program goes through here.
///
/// # Errors
/// [`Error::Io`] naming `path` when the temporary file cannot be made, written, synced or renamed
/// (for example when `path` is a directory), and any error of `body` (an [`Error::Io`] of it names
/// `path`).
///
/// # Examples
/// ```no_run
/// use std::io::Write;
/// beltrami::io::write_file("notes.txt", |file| {
///     writeln!(file, "hello").map_err(|e| beltrami::Error::Io {
///         path: "notes.txt".into(),
///         message: e.to_string(),
///     })
/// })?;
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn write_file(
    path: impl AsRef<Path>,
    body: impl FnOnce(&mut File) -> Result<()>,
) -> Result<()> {
    let path = path.as_ref();
    let (temporary, mut file) = create_temporary(path)?;
    let result = with_path(body(&mut file), path).and_then(|()| {
        file.sync_all()
            .and_then(|()| {
                drop(file);
                std::fs::rename(&temporary, path)
            })
            .map_err(|e| io_error(&path.display().to_string(), &e))
    });
    if result.is_err() {
        // Best effort: the error being reported matters more than a failed clean-up.
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

/// A new file beside `path` (same directory, so the rename is atomic), with a name no other
/// writer uses: `.NAME.PID-N.tmp`.
fn create_temporary(path: &Path) -> Result<(std::path::PathBuf, File)> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static SERIAL: AtomicU64 = AtomicU64::new(0);
    let fail = |e: &std::io::Error| io_error(&path.display().to_string(), e);
    let name = path.file_name().ok_or_else(|| Error::Io {
        path: path.display().to_string(),
        message: "the path names no file".into(),
    })?;
    let directory = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let permissions = std::fs::metadata(path)
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.permissions());
    loop {
        let serial = SERIAL.fetch_add(1, Ordering::Relaxed);
        let mut temporary_name = std::ffi::OsString::from(".");
        temporary_name.push(name);
        temporary_name.push(format!(".{}-{serial}.tmp", std::process::id()));
        let temporary = directory.join(temporary_name);
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temporary)
        {
            Ok(file) => {
                if let Some(p) = permissions {
                    file.set_permissions(p).map_err(|e| {
                        let _ = std::fs::remove_file(&temporary);
                        fail(&e)
                    })?;
                }
                return Ok((temporary, file));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(fail(&e)),
        }
    }
}

// ---- shared plumbing -------------------------------------------------------------------------

/// The `path` of [`Error::Io`] for a reader or writer given by the caller.
const INPUT: &str = "<input>";
const OUTPUT: &str = "<output>";

fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| io_error(&path.display().to_string(), &e))
}

/// Replaces the placeholder path of a writer's error by the file's.
fn with_path<T>(result: Result<T>, path: &Path) -> Result<T> {
    result.map_err(|e| match e {
        Error::Io { message, .. } => Error::Io {
            path: path.display().to_string(),
            message,
        },
        other => other,
    })
}

pub(crate) fn read_all(mut reader: impl Read) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|e| io_error(INPUT, &e))?;
    Ok(bytes)
}

pub(crate) fn io_error(path: &str, e: &std::io::Error) -> Error {
    Error::Io {
        path: path.to_string(),
        message: e.to_string(),
    }
}

/// Runs `body` on a buffered writer and flushes it, turning any failure into [`Error::Io`].
pub(crate) fn buffered<W: Write>(
    writer: W,
    body: impl FnOnce(&mut BufWriter<W>) -> std::io::Result<()>,
) -> Result<()> {
    let mut w = BufWriter::new(writer);
    body(&mut w)
        .and_then(|()| w.flush())
        .map_err(|e| io_error(OUTPUT, &e))
}

pub(crate) fn at_line(format: &'static str, line: usize, message: impl Into<String>) -> Error {
    Error::Parse {
        format,
        location: format!("line {line}"),
        message: message.into(),
    }
}

pub(crate) fn at_byte(format: &'static str, byte: usize, message: impl Into<String>) -> Error {
    Error::Parse {
        format,
        location: format!("byte {byte}"),
        message: message.into(),
    }
}

/// One colour per vertex, or the mismatch.
pub(crate) fn check_colors(mesh: &TriMesh, colors: &[[u8; 3]]) -> Result<()> {
    if colors.len() == mesh.vertex_count() {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            what: "vertex colours",
            expected: mesh.vertex_count(),
            found: colors.len(),
        })
    }
}

/// Appends the fan triangulation `(v0, v_k, v_k+1)` of a polygon.
pub(crate) fn fan(polygon: &[u32], faces: &mut Vec<[u32; 3]>) {
    for k in 1..polygon.len().saturating_sub(1) {
        faces.push([polygon[0], polygon[k], polygon[k + 1]]);
    }
}

/// Capacity to reserve for `count` records of at least `min_size` bytes in `available` bytes:
/// a header may lie about its counts, the data cannot.
pub(crate) fn capped(count: usize, min_size: usize, available: usize) -> usize {
    count.min(available / min_size.max(1))
}
