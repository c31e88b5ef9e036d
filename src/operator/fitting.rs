//! Δᶠ: biquadratic fitting (3.11). (Being written.)

use crate::error::{Error, Result};
use crate::mesh::{Topology, TriMesh};
use crate::operator::Operator;

/// Δᶠ on the one-ring.
///
/// # Errors
/// Not yet available.
pub fn fitting(_mesh: &TriMesh, _topology: &Topology) -> Result<Operator> {
    Err(Error::Unsupported("fitting is not implemented yet".into()))
}

/// Δᶠ on the two-ring.
///
/// # Errors
/// Not yet available.
pub fn fitting_two_ring(_mesh: &TriMesh, _topology: &Topology) -> Result<Operator> {
    Err(Error::Unsupported(
        "fitting-2ring is not implemented yet".into(),
    ))
}
