//! Δᴬ and Δᴸ: the indirect discretization (3.3) built on ∇ᴬ and ∇ᴸ. (Being written.)

use crate::error::{Error, Result};
use crate::mesh::{Topology, TriMesh};
use crate::operator::Operator;

/// Δᴬ.
///
/// # Errors
/// Not yet available.
pub fn averaged_gradient_laplacian(_mesh: &TriMesh, _topology: &Topology) -> Result<Operator> {
    Err(Error::Unsupported(
        "averaged-gradient is not implemented yet".into(),
    ))
}

/// Δᴸ.
///
/// # Errors
/// Not yet available.
pub fn loop_gradient_laplacian(_mesh: &TriMesh, _topology: &Topology) -> Result<Operator> {
    Err(Error::Unsupported(
        "loop-gradient is not implemented yet".into(),
    ))
}
