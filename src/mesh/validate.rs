//! Whole-mesh checks that report every problem at once (for `beltrami info`), where the
//! constructors stop at the first.

use crate::error::Error;
use crate::mesh::{Topology, TriMesh};

/// How serious a [`Finding`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Worth knowing; computations go on (an isolated vertex).
    Note,
    /// Operators cannot be built on this mesh until it is mended.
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

/// Checks geometry and connectivity and lists every problem: zero-area faces, connectivity errors and
/// isolated vertices (a note, not fatal). Topology stops at its first error, so at most one
/// connectivity error is listed.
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
