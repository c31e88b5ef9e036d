//! Whole-mesh checks that report every problem at once (for `beltrami info`), where the
//! constructors stop at the first.

use crate::error::Error;
use crate::mesh::{Topology, TriMesh};

/// How serious a [`Finding`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Worth knowing; computations go on (an isolated vertex).
    Note,
    /// Refused by the strict checks ([`Topology::strict`], [`TriMesh::check_geometry`]). The
    /// lenient [`Topology::new`] and the operators confine it to the vertices it touches, which get
    /// a status saying so.
    Fatal,
}

/// One problem found in a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// How serious it is.
    pub severity: Severity,
    /// What it is, naming the element at fault.
    pub error: Option<Error>,
    /// A human-readable description.
    pub message: String,
}

/// The strict checks, listing every problem: zero-area faces and every connectivity defect
/// ([`Topology::defects`]) as [`Severity::Fatal`] with the typed error the strict constructors give,
/// and isolated vertices as notes. A mesh with no fatal finding is accepted by [`Topology::strict`]
/// and [`TriMesh::check_geometry`].
pub fn validate(mesh: &TriMesh) -> Vec<Finding> {
    let mut findings = Vec::new();
    for f in 0..mesh.face_count() {
        if mesh.is_degenerate(f) {
            let e = Error::DegenerateTriangle { face: f };
            findings.push(Finding {
                severity: Severity::Fatal,
                message: e.to_string(),
                error: Some(e),
            });
        }
    }
    match Topology::new(mesh) {
        Ok(topology) => {
            for d in topology.defects() {
                findings.push(Finding {
                    severity: Severity::Fatal,
                    message: d.to_string(),
                    error: Some(d.to_error()),
                });
            }
            for &v in topology.isolated() {
                findings.push(Finding {
                    severity: Severity::Note,
                    error: None,
                    message: format!(
                        "vertex {v} is isolated (no face uses it); operators flag it invalid"
                    ),
                });
            }
        }
        Err(e) => findings.push(Finding {
            severity: Severity::Fatal,
            message: e.to_string(),
            error: Some(e),
        }),
    }
    findings
}
