//! ∇ᴬ (4.1)–(4.2) and ∇ᴸ (Section 4.2): discrete surface gradients as `3N × N` operators.
//! (Being written.)

use crate::error::{Error, Result};
use crate::mesh::{Topology, TriMesh};
use crate::operator::Operator;

/// ∇ᴬ, the area-averaged face gradient (4.2), as a `3N × N` operator.
///
/// # Errors
/// Not yet available.
pub fn averaged_gradient(_mesh: &TriMesh, _topology: &Topology) -> Result<Operator> {
    Err(Error::Unsupported(
        "averaged-gradient is not implemented yet".into(),
    ))
}

/// ∇ᴸ, the Loop limit gradient (Section 4.2), as a `3N × N` operator.
///
/// # Errors
/// Not yet available.
pub fn loop_gradient(_mesh: &TriMesh, _topology: &Topology) -> Result<Operator> {
    Err(Error::Unsupported(
        "loop-gradient is not implemented yet".into(),
    ))
}
