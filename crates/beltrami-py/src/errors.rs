//! The one mapping from the library's [`beltrami::Error`] to the Python exceptions of
//! `beltrami._errors`, with the elements at fault as attributes.

use beltrami::Error;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The Python exception for `err`; `argument` (the Python argument the error is about, such as
/// `"V"` or `"F"`) prefixes the message and is kept as the exception's `argument`.
pub(crate) fn to_py(py: Python<'_>, err: Error, argument: Option<&str>) -> PyErr {
    // Only when the package's `_errors` is not registered (the compiled module used on its own).
    build(py, &err, argument).unwrap_or_else(|_| PyRuntimeError::new_err(err.to_string()))
}

/// The package's `_errors` module, registered by the package when it imports this module: by the
/// module object, not by name, since the package may live under another name (vendored inside the
/// Blender add-on, whose own name is `beltrami`).
static ERRORS: std::sync::OnceLock<Py<PyModule>> = std::sync::OnceLock::new();

/// Registers the exception classes' module (once; later calls are ignored).
#[pyfunction]
pub(crate) fn _register_errors(module: Bound<'_, PyModule>) {
    let _ = ERRORS.set(module.unbind());
}

/// `Result<T, Error>` to `PyResult<T>`.
pub(crate) trait IntoPy<T> {
    fn py_err(self, py: Python<'_>, argument: Option<&str>) -> PyResult<T>;
}

impl<T> IntoPy<T> for beltrami::Result<T> {
    fn py_err(self, py: Python<'_>, argument: Option<&str>) -> PyResult<T> {
        self.map_err(|e| to_py(py, e, argument))
    }
}

fn build(py: Python<'_>, err: &Error, argument: Option<&str>) -> PyResult<PyErr> {
    let fields = PyDict::new(py);
    let kind = describe(err, &fields)?;
    let class = match err {
        Error::Cancelled { .. } => "Cancelled",
        Error::Diverged { .. }
        | Error::FactorizationFailed { .. }
        | Error::External { .. }
        | Error::Io { .. } => "BeltramiError",
        _ => "InvalidInputError",
    };
    let message = match argument {
        Some(a) => format!("{a}: {err}"),
        None => err.to_string(),
    };
    fields.set_item("kind", kind)?;
    fields.set_item("argument", argument)?;
    let module = ERRORS
        .get()
        .ok_or_else(|| PyRuntimeError::new_err("no exception classes registered"))?;
    let class = module.bind(py).getattr(class)?;
    let value = class.call((message,), Some(&fields))?;
    Ok(PyErr::from_value(value))
}

/// The error's kind (snake case) and its fields, put into `fields`.
// One arm per variant of `Error`: a table, which reads best whole.
fn describe(err: &Error, fields: &Bound<'_, PyDict>) -> PyResult<&'static str> {
    let set = |k: &str, v: usize| fields.set_item(k, v);
    Ok(match err {
        Error::EmptyMesh { vertices, faces } => {
            set("vertex_count", *vertices)?;
            set("face_count", *faces)?;
            "empty_mesh"
        }
        Error::IndexOutOfBounds {
            face,
            vertex,
            vertex_count,
        } => {
            set("face", *face)?;
            set("vertex", *vertex)?;
            set("vertex_count", *vertex_count)?;
            "index_out_of_bounds"
        }
        Error::RepeatedVertex { face, vertex } => {
            set("face", *face)?;
            set("vertex", *vertex)?;
            "repeated_vertex"
        }
        Error::NonFiniteCoordinate { vertex } => {
            set("vertex", *vertex)?;
            "non_finite_coordinate"
        }
        Error::DegenerateTriangle { face } => {
            set("face", *face)?;
            "degenerate_triangle"
        }
        Error::DuplicateFace { face, first } => {
            set("face", *face)?;
            set("other_face", *first)?;
            "duplicate_face"
        }
        Error::NonManifoldEdge { a, b } => {
            fields.set_item("edge", (*a, *b))?;
            "non_manifold_edge"
        }
        Error::InconsistentOrientation { a, b, other, face } => {
            fields.set_item("edge", (*a, *b))?;
            set("face", *face)?;
            set("other_face", *other)?;
            "inconsistent_orientation"
        }
        Error::NonManifoldVertex { vertex, fans } => {
            set("vertex", *vertex)?;
            set("fans", *fans)?;
            "non_manifold_vertex"
        }
        Error::LengthMismatch {
            what,
            expected,
            found,
        } => {
            fields.set_item("what", *what)?;
            set("expected", *expected)?;
            set("found", *found)?;
            "length_mismatch"
        }
        Error::InvalidOption { name, .. } => {
            fields.set_item("option", *name)?;
            "invalid_option"
        }
        Error::Parse { .. } => "parse",
        Error::Io { path, .. } => {
            fields.set_item("path", path)?;
            "io"
        }
        Error::FactorizationFailed { .. } => "factorization_failed",
        Error::Diverged {
            step, suggested_dt, ..
        } => {
            set("step", *step)?;
            fields.set_item("suggested_dt", *suggested_dt)?;
            "diverged"
        }
        Error::Cancelled { step } => {
            set("step", *step)?;
            "cancelled"
        }
        Error::Unsupported(_) => "unsupported",
        Error::External { library, .. } => {
            fields.set_item("library", *library)?;
            "external"
        }
        _ => "other",
    })
}
