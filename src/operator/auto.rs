//! `auto`: per vertex, an operator whose convergence theorem's conditions hold. (Being written.)

use crate::error::{Error, Result};
use crate::mesh::{Topology, TriMesh};
use crate::operator::Operator;

/// The `auto` scheme.
///
/// # Errors
/// Not yet available.
pub fn auto(_mesh: &TriMesh, _topology: &Topology) -> Result<Operator> {
    Err(Error::Unsupported("auto is not implemented yet".into()))
}
