//! Sparse algebra, the crate's bottom layer: the CSR matrix ([`SparseMatrix`]), the engines that
//! assemble rows computed in parallel into one, the SIMD ranker that sorts a row into place, and the
//! splitter that cuts output arrays into the pieces parallel workers own.
//!
//! It knows nothing of meshes or operators: a row's validity is any [`RowStatus`], and a row's
//! room comes from offsets the caller passes (a topology's rings, a symbolic pattern).

mod assemble;
mod blocks;
mod csr;
mod rank;

pub use csr::SparseMatrix;

pub(crate) use assemble::{
    assemble_adjacency, assemble_bounded, assemble_rows, compact_rows, BoundedRows, RowBuilder,
    RowSlots,
};
pub(crate) use blocks::{carve, carve_by_offsets, row_blocks};
pub(crate) use csr::{all_finite, check_size, Structure};
pub(crate) use rank::{Ranker, Slots};

/// What the engines need to know of a row's status: whether the row is kept, and the status of a
/// row that came out non-finite.
pub(crate) trait RowStatus: Copy + Send + Sync {
    /// The status rows start with.
    const VALID: Self;
    /// The status of a row whose formula gave a non-finite value.
    const DEGENERATE: Self;
    /// Whether the row is kept.
    fn is_valid(self) -> bool;
}
