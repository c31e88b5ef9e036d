//! `beltrami._native`: the compiled half of the `beltrami` Python package. The Python half
//! (`python/beltrami/__init__.py`) checks and converts arguments once and builds scipy matrices;
//! this module holds a mesh with its connectivity and runs the library on it with the GIL
//! released.

mod arrays;
mod errors;
mod flows;

use beltrami::operator::{cotan_pair, face_gradient, gradient, jet, MassKind};
use beltrami::{assemble, curvature, Scheme, Topology, TriMesh};
use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::arrays::{csr, faces_array, rows3, triangles, vec3_array, CsrParts};
use crate::errors::IntoPy;

/// A triangle mesh, checked once, with its connectivity built once (`beltrami.Mesh` wraps it).
#[pyclass(frozen, module = "beltrami._native", name = "NativeMesh")]
pub struct NativeMesh {
    pub(crate) mesh: TriMesh,
    pub(crate) topology: Topology,
}

#[pymethods]
impl NativeMesh {
    #[new]
    fn new(
        py: Python<'_>,
        vertices: PyReadonlyArray2<'_, f64>,
        faces: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let positions = rows3(&vertices, "V")?;
        let triangles = triangles(faces)?;
        py.detach(|| {
            let mesh = TriMesh::new(positions, triangles)?;
            let topology = Topology::new(&mesh)?;
            Ok(Self { mesh, topology })
        })
        .map_err(|e| {
            let argument = match e {
                beltrami::Error::NonFiniteCoordinate { .. } => "V",
                beltrami::Error::EmptyMesh { vertices: 0, .. } => "V",
                _ => "F",
            };
            errors::to_py(py, e, Some(argument))
        })
    }

    #[getter]
    fn vertex_count(&self) -> usize {
        self.mesh.vertex_count()
    }

    #[getter]
    fn face_count(&self) -> usize {
        self.mesh.face_count()
    }

    /// Positions as a new `(n, 3)` float64 array.
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        vec3_array(py, self.mesh.positions().to_vec())
    }

    /// Triangles as a new `(m, 3)` int64 array.
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        faces_array(py, self.mesh.faces())
    }

    /// `(kind, code, first, second, count, message)` per connectivity defect.
    fn defects(&self) -> Vec<(&'static str, u8, usize, usize, usize, String)> {
        self.topology
            .defects()
            .iter()
            .map(|d| {
                let (a, b, c) = d.elements();
                (d.kind(), d.code(), a, b, c, d.to_string())
            })
            .collect()
    }

    /// Faces of zero area (their vertices get the status `degenerate`).
    fn degenerate_faces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let faces: Vec<i64> = (0..self.mesh.face_count())
            .filter(|&f| self.mesh.is_degenerate(f))
            .map(|f| f as i64)
            .collect();
        PyArray1::from_vec(py, faces)
    }

    /// The boundary loops, each a vertex array.
    fn boundary_loops<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray1<u32>>> {
        self.topology
            .boundary_loops()
            .iter()
            .map(|l| PyArray1::from_slice(py, l))
            .collect()
    }
}

fn scheme_of(py: Python<'_>, name: &str, alpha: f64) -> PyResult<Scheme> {
    Scheme::from_name(name, alpha).py_err(py, None)
}

/// Δ of `scheme` as CSR parts.
#[pyfunction]
fn laplacian<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, NativeMesh>,
    scheme: &str,
    alpha: f64,
) -> PyResult<CsrParts<'py>> {
    let m = mesh.get();
    let scheme = scheme_of(py, scheme, alpha)?;
    let op = py
        .detach(|| assemble(&m.mesh, &m.topology, scheme))
        .py_err(py, None)?;
    Ok(csr(py, op.into_parts().0))
}

/// The per-vertex status codes of `scheme`'s operator.
#[pyfunction]
fn vertex_status<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, NativeMesh>,
    scheme: &str,
    alpha: f64,
) -> PyResult<Bound<'py, PyArray1<u8>>> {
    let m = mesh.get();
    let scheme = scheme_of(py, scheme, alpha)?;
    let op = py
        .detach(|| assemble(&m.mesh, &m.topology, scheme))
        .py_err(py, None)?;
    let codes: Vec<u8> = op.status().iter().map(|&s| s as u8).collect();
    Ok(PyArray1::from_vec(py, codes))
}

/// `(C, M)` as CSR parts; `mass` `None` takes the scheme's own.
#[pyfunction]
#[pyo3(signature = (mesh, scheme, alpha, mass=None))]
fn stiffness_mass<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, NativeMesh>,
    scheme: &str,
    alpha: f64,
    mass: Option<&str>,
) -> PyResult<(CsrParts<'py>, CsrParts<'py>)> {
    let m = mesh.get();
    let scheme = scheme_of(py, scheme, alpha)?;
    let kind = mass.map(MassKind::from_name).transpose().py_err(py, None)?;
    let (c, mass) = py
        .detach(|| {
            if Scheme::INTRINSIC.contains(&scheme) {
                let kind = kind.unwrap_or(MassKind::Barycentric);
                let op = beltrami::operator::assemble_pair(&m.mesh, scheme, kind)?;
                let c = op.stiffness().cloned().expect("assemble_pair keeps C");
                let mass = op.mass().expect("assemble_pair keeps M").to_sparse();
                Ok((c, mass))
            } else {
                let (c, mass) = cotan_pair::cotan_pair(&m.mesh, scheme, kind)?;
                Ok((c, mass.to_sparse()))
            }
        })
        .py_err(py, None)?;
    Ok((csr(py, c), csr(py, mass)))
}

/// A gradient operator as CSR parts: `loop`, `averaged` (3n × n) or `face` (3m × n).
#[pyfunction]
fn gradient_matrix<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, NativeMesh>,
    kind: &str,
) -> PyResult<CsrParts<'py>> {
    let m = mesh.get();
    let matrix = match kind {
        "face" => py.detach(|| face_gradient::face_gradient(&m.mesh)),
        "loop" => {
            py.detach(|| gradient::loop_gradient(&m.mesh, &m.topology))
                .py_err(py, None)?
                .into_parts()
                .0
        }
        "averaged" => {
            py.detach(|| gradient::averaged_gradient(&m.mesh, &m.topology))
                .py_err(py, None)?
                .into_parts()
                .0
        }
        other => {
            return Err(errors::to_py(
                py,
                beltrami::Error::InvalidOption {
                    name: "kind",
                    message: format!("unknown gradient '{other}'; known: loop, averaged, face"),
                },
                None,
            ))
        }
    };
    Ok(csr(py, matrix))
}

type CurvatureArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
);

/// `(½Δx, H, K, valid)`: valid where both the operator's row and the angle defect are.
#[pyfunction]
fn curvatures<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, NativeMesh>,
    scheme: &str,
    alpha: f64,
) -> PyResult<CurvatureArrays<'py>> {
    let m = mesh.get();
    let scheme = scheme_of(py, scheme, alpha)?;
    let (normal, h, k, valid) = py
        .detach(|| {
            let op = assemble(&m.mesh, &m.topology, scheme)?;
            let normal = curvature::mean_curvature_normal(&m.mesh, &op)?;
            let h = curvature::signed_mean_curvature(&m.mesh, &op, &normal)?;
            let (k, k_valid) = curvature::gaussian_curvature(&m.mesh, &m.topology)?;
            let valid: Vec<bool> = op
                .status()
                .iter()
                .zip(&k_valid)
                .map(|(s, &kv)| s.is_valid() && kv)
                .collect();
            Ok((normal, h, k, valid))
        })
        .py_err(py, None)?;
    Ok((
        vec3_array(py, normal)?,
        PyArray1::from_vec(py, h),
        PyArray1::from_vec(py, k),
        PyArray1::from_vec(py, valid),
    ))
}

type PrincipalArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u8>>,
);

/// `(d1, d2, k1, k2, status)` of the osculating jet, `k1 ≥ k2`.
#[pyfunction]
fn principal_curvatures<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, NativeMesh>,
) -> PyResult<PrincipalArrays<'py>> {
    let m = mesh.get();
    let pc = py
        .detach(|| jet::principal_curvatures(&m.mesh, &m.topology))
        .py_err(py, None)?;
    let status: Vec<u8> = pc.status.iter().map(|&s| s as u8).collect();
    Ok((
        vec3_array(py, pc.d1)?,
        vec3_array(py, pc.d2)?,
        PyArray1::from_vec(py, pc.k1),
        PyArray1::from_vec(py, pc.k2),
        PyArray1::from_vec(py, status),
    ))
}

/// Every scheme name, and every vertex status `(code, name, valid)`.
#[pyfunction]
fn tables() -> (Vec<&'static str>, Vec<(u8, &'static str, bool)>) {
    use beltrami::VertexStatus as S;
    let schemes = Scheme::ALL
        .iter()
        .chain(&Scheme::INTRINSIC)
        .map(|s| s.name())
        .collect();
    let statuses = [
        S::Valid,
        S::ReducedBasis,
        S::MinimumNorm,
        S::AutoMeyer,
        S::AutoAveragedGradient,
        S::AutoFitting,
        S::AutoFitting2Ring,
        S::Boundary,
        S::NearBoundary,
        S::Degenerate,
        S::Isolated,
        S::NonManifold,
        S::SupportTooLarge,
    ]
    .iter()
    .map(|&s| (s as u8, s.name(), s.is_valid()))
    .collect();
    (schemes, statuses)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<NativeMesh>()?;
    m.add_function(wrap_pyfunction!(laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(vertex_status, m)?)?;
    m.add_function(wrap_pyfunction!(stiffness_mass, m)?)?;
    m.add_function(wrap_pyfunction!(gradient_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(curvatures, m)?)?;
    m.add_function(wrap_pyfunction!(principal_curvatures, m)?)?;
    m.add_function(wrap_pyfunction!(tables, m)?)?;
    m.add_function(wrap_pyfunction!(errors::_register_errors, m)?)?;
    flows::register(m)
}
