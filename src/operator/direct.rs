//! Δᴰ: the direct Gauss-formula discretization (3.5)–(3.9). (Being written.)

use crate::error::{Error, Result};
use crate::mesh::{Topology, TriMesh};
use crate::operator::Operator;

/// Δᴰ.
///
/// # Errors
/// Not yet available.
pub fn direct(_mesh: &TriMesh, _topology: &Topology) -> Result<Operator> {
    Err(Error::Unsupported("direct is not implemented yet".into()))
}
