//! numpy in and out. The Python layer has already checked shapes and converted dtypes once
//! (`float64` positions, `uint32` faces, C order), so here arrays are read as slices in place and
//! results are handed to numpy as the vectors they were computed in.

use beltrami::SparseMatrix;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

/// The rows of an `(n, 3)` C-ordered array.
pub(crate) fn rows3<T: numpy::Element + Copy>(
    array: &PyReadonlyArray2<'_, T>,
    argument: &str,
) -> PyResult<Vec<[T; 3]>> {
    let shape = array.shape();
    if shape[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{argument} must have shape (n, 3), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    let flat = array
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("{argument} must be a C-contiguous array")))?;
    Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// The triangles of an `(m, 3)` C-ordered `uint32` or `int64` array, as `u32`. The Python layer has
/// checked the range; an index that still does not fit is an error naming `F`, not a wrap.
pub(crate) fn triangles(faces: &Bound<'_, PyAny>) -> PyResult<Vec<[u32; 3]>> {
    if let Ok(narrow) = faces.extract::<PyReadonlyArray2<'_, u32>>() {
        return rows3(&narrow, "F");
    }
    let wide = faces
        .extract::<PyReadonlyArray2<'_, i64>>()
        .map_err(|_| PyValueError::new_err("F must be a uint32 or int64 array"))?;
    let shape = wide.shape();
    if shape[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "F must have shape (m, 3), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    let flat = wide
        .as_slice()
        .map_err(|_| PyValueError::new_err("F must be a C-contiguous array"))?;
    let narrow = |c: &[i64]| -> Option<[u32; 3]> {
        Some([
            u32::try_from(c[0]).ok()?,
            u32::try_from(c[1]).ok()?,
            u32::try_from(c[2]).ok()?,
        ])
    };
    flat.par_chunks_exact(3)
        .map(narrow)
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| PyValueError::new_err("F holds an index outside 0..2³²"))
}

/// A per-vertex mask of `n` booleans.
pub(crate) fn mask(
    array: &PyReadonlyArray1<'_, bool>,
    n: usize,
    argument: &str,
) -> PyResult<Vec<bool>> {
    let flat = array
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("{argument} must be a C-contiguous array")))?;
    if flat.len() != n {
        return Err(PyValueError::new_err(format!(
            "{argument} has {} entries for {n} vertices",
            flat.len()
        )));
    }
    Ok(flat.to_vec())
}

/// `(n, 3)` float64 from per-vertex 3-vectors, without a copy.
pub(crate) fn vec3_array<'py>(
    py: Python<'py>,
    v: Vec<[f64; 3]>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = v.len();
    PyArray1::from_vec(py, v.into_flattened()).reshape([n, 3])
}

/// `(m, 3)` int64 from triangles (numpy's default integer, what libigl's bindings take).
pub(crate) fn faces_array<'py>(
    py: Python<'py>,
    f: &[[u32; 3]],
) -> PyResult<Bound<'py, PyArray2<i64>>> {
    let flat: Vec<i64> = f.iter().flatten().map(|&v| i64::from(v)).collect();
    PyArray1::from_vec(py, flat).reshape([f.len(), 3])
}

/// A CSR matrix as `(indptr, indices, data, (nrows, ncols))`, ready for
/// `scipy.sparse.csr_matrix((data, indices, indptr), shape)`. Indices are int32 when they fit (what
/// scipy would otherwise convert them to), else int64. In the int32 case the matrix's own vectors
/// become the numpy arrays: nothing is copied.
pub(crate) fn csr(py: Python<'_>, m: SparseMatrix) -> CsrParts<'_> {
    let shape = (m.nrows(), m.ncols());
    let small = m.nnz() <= i32::MAX as usize && m.ncols() <= i32::MAX as usize;
    let (offsets, columns, values) = m.into_raw_parts();
    let (indptr, indices) = if small {
        // Same size and alignment, and every index is below 2³¹: a reinterpretation, not a copy.
        let p: Vec<i32> = bytemuck::cast_vec(offsets);
        let i: Vec<i32> = bytemuck::cast_vec(columns);
        (
            PyArray1::from_vec(py, p).into_any(),
            PyArray1::from_vec(py, i).into_any(),
        )
    } else {
        let (p, i) = py.detach(|| rayon::join(|| widen(&offsets), || widen(&columns)));
        (
            PyArray1::from_vec(py, p).into_any(),
            PyArray1::from_vec(py, i).into_any(),
        )
    };
    (indptr, indices, PyArray1::from_vec(py, values), shape)
}

fn widen(v: &[u32]) -> Vec<i64> {
    v.par_iter().map(|&x| i64::from(x)).collect()
}

/// What [`csr`] gives.
pub(crate) type CsrParts<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyArray1<f64>>,
    (usize, usize),
);
