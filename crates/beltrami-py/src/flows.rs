//! Flows, fairing and hole filling: long computations with a progress callback, run with the GIL
//! released on a copy of the mesh, so a failed or cancelled call leaves the caller's data as it was.

use beltrami::fairing::{self, Continuity, FairOptions};
use beltrami::flow::{self, Constraint, Flow, FlowOptions, StepControl, Stepping};
use beltrami::Scheme;
use numpy::{PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::arrays::{faces_array, mask, vec3_array};
use crate::errors::{self, IntoPy};
use crate::NativeMesh;

/// Calls the Python progress callback after each step, and checks for Ctrl-C even without one.
/// Whatever the callback (or the signal check) raised is kept and re-raised after the library has
/// stopped, in place of its `Cancelled`.
struct Progress {
    callback: Option<Py<PyAny>>,
    raised: Option<PyErr>,
}

impl Progress {
    fn new(callback: Option<Py<PyAny>>) -> Self {
        Self {
            callback,
            raised: None,
        }
    }

    /// Whether to go on: the callback returned a falsy value (or `None`) and no signal came.
    fn step(&mut self, step: usize, total: usize) -> bool {
        Python::attach(|py| {
            if let Err(e) = py.check_signals() {
                self.raised = Some(e);
                return false;
            }
            let Some(callback) = &self.callback else {
                return true;
            };
            match callback
                .call1(py, (step, total))
                .and_then(|r| r.bind(py).is_truthy())
            {
                Ok(stop) => !stop,
                Err(e) => {
                    self.raised = Some(e);
                    false
                }
            }
        })
    }

    /// The library's result, with an exception the callback raised taking precedence.
    fn finish<T>(self, py: Python<'_>, result: beltrami::Result<T>) -> PyResult<T> {
        match (result, self.raised) {
            (Err(_), Some(raised)) => Err(raised),
            (result, _) => result.py_err(py, None),
        }
    }
}

fn scheme_of(py: Python<'_>, name: &str, alpha: f64) -> PyResult<Scheme> {
    Scheme::from_name(name, alpha).py_err(py, None)
}

fn constraint_of(py: Python<'_>, name: &str) -> PyResult<Constraint> {
    match name {
        "free" => Ok(Constraint::Free),
        "boundary" => Ok(Constraint::FixedBoundary),
        "boundary-ring" => Ok(Constraint::FixedBoundaryRing),
        other => Err(errors::to_py(
            py,
            beltrami::Error::InvalidOption {
                name: "constraint",
                message: format!(
                    "unknown constraint '{other}'; known: free, boundary, boundary-ring"
                ),
            },
            None,
        )),
    }
}

/// The options of [`smooth`]; `dt` `None` takes the semi-implicit default of the mesh's scale
/// (implicit) or half the stability bound before each step (explicit).
#[allow(clippy::too_many_arguments)]
fn flow_options(
    py: Python<'_>,
    m: &NativeMesh,
    flow: &str,
    scheme: &str,
    alpha: f64,
    steps: usize,
    dt: Option<f64>,
    implicit: bool,
) -> PyResult<FlowOptions> {
    let mut o = FlowOptions::default();
    o.flow = Flow::from_name(flow).py_err(py, None)?;
    o.scheme = scheme_of(py, scheme, alpha)?;
    o.steps = steps;
    o.stepping = if implicit {
        Stepping::SemiImplicit
    } else {
        Stepping::Explicit
    };
    o.dt = match (dt, implicit) {
        (Some(dt), _) => dt,
        (None, true) => flow::implicit_time_step(&m.mesh, &m.topology, o.flow).py_err(py, None)?,
        (None, false) => {
            o.step_control = StepControl::StabilityFraction(0.5);
            f64::MAX
        }
    };
    Ok(o)
}

/// New positions after `steps` steps of `flow`.
#[pyfunction]
#[pyo3(signature = (mesh, flow, scheme, alpha, steps, dt, implicit, adaptive, preserve_volume,
                    constraint, fixed, progress))]
#[allow(clippy::too_many_arguments)]
fn smooth<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, NativeMesh>,
    flow: &str,
    scheme: &str,
    alpha: f64,
    steps: usize,
    dt: Option<f64>,
    implicit: bool,
    adaptive: bool,
    preserve_volume: bool,
    constraint: &str,
    fixed: Option<PyReadonlyArray1<'py, bool>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = mesh.get();
    let mut options = flow_options(py, m, flow, scheme, alpha, steps, dt, implicit)?;
    options.adaptive = adaptive;
    options.preserve_volume = preserve_volume;
    options.constraint = constraint_of(py, constraint)?;
    let fixed = fixed
        .map(|f| mask(&f, m.mesh.vertex_count(), "fixed"))
        .transpose()?;
    let mut progress = Progress::new(progress);
    let mut work = m.mesh.clone();
    let result = py.detach(|| {
        flow::evolve(
            &mut work,
            &m.topology,
            &options,
            fixed.as_deref(),
            &mut |s, t| progress.step(s, t),
        )
    });
    progress.finish(py, result)?;
    vec3_array(py, work.into_parts().0)
}

/// The options of [`fair_region`] and [`fill_holes`]; `flow` `None` solves the steady state.
#[allow(clippy::too_many_arguments)]
fn fair_options(
    py: Python<'_>,
    flow: Option<&str>,
    continuity: &str,
    scheme: &str,
    alpha: f64,
    steps: usize,
    dt: Option<f64>,
) -> PyResult<FairOptions> {
    let mut o = FairOptions::default();
    o.flow = flow.map(Flow::from_name).transpose().py_err(py, None)?;
    o.continuity = Continuity::from_name(continuity).py_err(py, None)?;
    o.scheme = scheme_of(py, scheme, alpha)?;
    o.steps = steps;
    o.dt = match dt {
        Some(dt) if !(dt > 0.0 && dt.is_finite()) => {
            return Err(errors::to_py(
                py,
                beltrami::Error::InvalidOption {
                    name: "dt",
                    message: format!("must be positive and finite, got {dt}"),
                },
                None,
            ))
        }
        Some(dt) => dt,
        None => 0.0,
    };
    Ok(o)
}

/// New positions with the vertices of `region` faired.
#[pyfunction]
#[pyo3(signature = (mesh, region, flow, continuity, scheme, alpha, steps, dt, progress))]
#[allow(clippy::too_many_arguments)]
fn fair_region<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, NativeMesh>,
    region: PyReadonlyArray1<'py, bool>,
    flow: Option<&str>,
    continuity: &str,
    scheme: &str,
    alpha: f64,
    steps: usize,
    dt: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = mesh.get();
    let options = fair_options(py, flow, continuity, scheme, alpha, steps, dt)?;
    let region = mask(&region, m.mesh.vertex_count(), "region")?;
    let mut progress = Progress::new(progress);
    let mut work = m.mesh.clone();
    let result = py.detach(|| {
        fairing::fair_region(&mut work, &m.topology, &region, &options, &mut |s, t| {
            progress.step(s, t)
        })
    });
    progress.finish(py, result)?;
    vec3_array(py, work.into_parts().0)
}

/// One hole's report: `(hole, vertices, outcome, new_vertices, new_faces, continuity, message)`,
/// the outcome `"filled"`, `"skipped"` or `"failed"`; the message is the reason, or a filled
/// patch's note.
type HoleRow = (usize, usize, &'static str, usize, usize, String, String);

type FilledWithReports<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
    Vec<HoleRow>,
);

/// The mesh with the loops `holes` filled (indices of the mesh's boundary loops; `None`: all), and
/// one report per hole: a hole left open is reported, not an error. Uses the mesh's connectivity as
/// built. The library fills all holes in one call, so the callback is asked once, `(1, 1)`, when
/// it is done (and Ctrl-C is checked then).
#[pyfunction]
#[pyo3(signature = (mesh, holes, flow, continuity, scheme, alpha, steps, dt, max_hole_vertices, progress))]
#[allow(clippy::too_many_arguments)]
fn fill_holes_report<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, NativeMesh>,
    holes: Option<Vec<usize>>,
    flow: Option<&str>,
    continuity: &str,
    scheme: &str,
    alpha: f64,
    steps: usize,
    dt: Option<f64>,
    max_hole_vertices: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<FilledWithReports<'py>> {
    let m = mesh.get();
    let mut options = fair_options(py, flow, continuity, scheme, alpha, steps, dt)?;
    options.max_hole_vertices = max_hole_vertices;
    let selection: Option<Vec<fairing::Hole>> =
        holes.map(|h| h.into_iter().map(fairing::Hole::new).collect());
    let mut progress = Progress::new(progress);
    let result = py
        .detach(|| {
            fairing::fill_holes_report_with(&m.mesh, &m.topology, selection.as_deref(), &options)
        })
        .and_then(|filled| {
            if progress.step(1, 1) {
                Ok(filled)
            } else {
                Err(beltrami::Error::Cancelled { step: 1 })
            }
        });
    let (filled, reports) = progress.finish(py, result)?;
    let rows = reports
        .into_iter()
        .map(|r| match r.outcome {
            fairing::HoleOutcome::Filled {
                new_vertices,
                new_faces,
                continuity,
                note,
            } => {
                // `G1` → `g1`, the name `continuity` takes.
                let reached = format!("{continuity:?}").to_lowercase();
                (
                    r.hole,
                    r.vertices,
                    "filled",
                    new_vertices,
                    new_faces,
                    reached,
                    note,
                )
            }
            fairing::HoleOutcome::Skipped(why) => {
                (r.hole, r.vertices, "skipped", 0, 0, String::new(), why)
            }
            fairing::HoleOutcome::Failed(why) => {
                (r.hole, r.vertices, "failed", 0, 0, String::new(), why)
            }
        })
        .collect();
    let (positions, faces) = filled.into_parts();
    Ok((vec3_array(py, positions)?, faces_array(py, &faces)?, rows))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(smooth, m)?)?;
    m.add_function(wrap_pyfunction!(fair_region, m)?)?;
    m.add_function(wrap_pyfunction!(fill_holes_report, m)?)?;
    Ok(())
}
