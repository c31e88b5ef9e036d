//! Δᴬ and Δᴸ: the indirect discretization (3.3) of the Gauss formula (3.2),
//!
//! `Δf(p_i) = 1/(2𝒜(p_i)) Σ_j n̄_jᵀ [∇f(p_j) + ∇f(p_{j₊})]`,
//!
//! with `n̄_j` the outward normal of the edge `[p_j p_{j₊}]` in the face `(i, j, j₊)`, of length
//! `‖p_j − p_{j₊}‖` ((3.6); computed as `e × n`, `e = p_{j₊} − p_j`, `n` the unit face normal, from
//! the two cross products ∇ᴬ is made of, `gradient::fan_face_crosses`), and
//! `𝒜(p_i)` the total area of the fan. The gradient is ∇ᴬ (4.2) for Δᴬ, ∇ᴸ (Section 4.2) for Δᴸ
//! ([`super::gradient`]); the row is composed from the gradient operator's rows, so
//! `Δ = D·G` exactly, with `D` the `N × 3N` edge-flux matrix. Neighbour `j_k` receives
//! `(n̄_{k−1} + n̄_k)/(2𝒜)` against its three gradient rows.
//!
//! Convention: the crate's (Δ = div ∇, `L·1 = 0` to rounding, `Δx = −(κ₁+κ₂) n`). Exact (zero) for
//! linear `f` on planar meshes. Convergent (Corollary 3.1) where the neighbours' gradients are
//! `O(h²)`, i.e. under (4.4) at every neighbour — the four- and three-directional grids.
//!
//! **Boundary and validity:** vertex `i` is valid iff it is interior with a non-degenerate fan and
//! every neighbour is interior with a valid gradient row. A boundary neighbour's ∇ᴬ is defined but
//! only first-order (no fan symmetry), which Corollary 3.1 does not allow, so such vertices are
//! [`VertexStatus::NearBoundary`] for both Δᴬ and Δᴸ; a neighbour with a degenerate gradient makes
//! the vertex [`VertexStatus::Degenerate`]. A vertex whose two-ring ball has more than
//! [`crate::operator::MAX_TWO_RING_SUPPORT`] vertices (next to a vertex of very high valence) is
//! [`VertexStatus::SupportTooLarge`], which bounds the work and the matrix near-linearly.
//!
//! Cost: O(Σ_j valence(j)) per vertex (two-ring support, about 19 columns at valence 6; at most
//! `MAX_TWO_RING_SUPPORT` columns). Δᴬ and
//! Δᴸ never build the gradient matrix: each block of rows computes the gradients it needs once and
//! writes its rows straight from them (`fused.rs`; [`divergence_of`] composes with an assembled
//! one). A caller who assembles repeatedly on one connectivity (a flow, at every step) builds a
//! [`TwoRingPattern`] once and passes it to [`crate::operator::assemble_with_pattern`]: the rows'
//! columns, and where each gradient entry adds, then come from it (`pattern.rs`).

mod fused;
mod pattern;

pub(crate) use pattern::TwoRing;
pub use pattern::TwoRingPattern;

use std::cell::RefCell;

use rayon::prelude::*;

use crate::error::Result;
use crate::geometry::{add, scale, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::gradient::fan_face_crosses;
use crate::operator::support::support_too_large;
use crate::operator::{assemble_rows, one_ring_status, Operator, RowBuilder, Scheme, VertexStatus};

/// Δᴬ: (3.3) on the averaged gradient ∇ᴬ.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn averaged_gradient_laplacian(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    fused_laplacian(mesh, topology, Scheme::AveragedGradient, None)
}

/// Δᴸ: (3.3) on the Loop limit gradient ∇ᴸ.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn loop_gradient_laplacian(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    fused_laplacian(mesh, topology, Scheme::LoopGradient, None)
}

/// Δᴬ or Δᴸ (`scheme`), on the two-ring pattern when one is given.
pub(crate) fn fused_laplacian(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
    pattern: Option<&TwoRing>,
) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let averaged = scheme == Scheme::AveragedGradient;
    let op = fused::compose_fused(mesh, topology, averaged, scheme, pattern)?;
    Ok(op.with_non_manifold(topology, true))
}

/// (3.3) on an arbitrary `3N × N` gradient operator `grad` (rows `3j..3j+2` = x, y, z at `p_j`):
/// the divergence of `grad` over each interior fan. Rows follow the validity rule of the module docs.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `grad` or `topology` does not match `mesh`.
pub fn divergence_of(
    mesh: &TriMesh,
    topology: &Topology,
    grad: &Operator,
    scheme: Scheme,
) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    if grad.matrix().nrows() != 3 * n || grad.matrix().ncols() != n || grad.status().len() != n {
        return Err(crate::Error::LengthMismatch {
            what: "gradient operator rows",
            expected: 3 * n,
            found: grad.matrix().nrows(),
        });
    }
    let (matrix, status) = assemble_rows(n, n, 1, |i, row| {
        divergence_row(mesh, topology, grad, i, row)
    })?;
    Ok(Operator::new(scheme, matrix, status).with_non_manifold(topology, true))
}

/// Writes vertex `i`'s row of (3.3) on the gradient operator `grad` and returns its status.
pub(crate) fn divergence_row(
    mesh: &TriMesh,
    topology: &Topology,
    grad: &Operator,
    i: usize,
    row: &mut RowBuilder,
) -> VertexStatus {
    if let Some(s) = one_ring_status(mesh, topology, i) {
        return s;
    }
    if support_too_large(topology, i) {
        return VertexStatus::SupportTooLarge;
    }
    let pos = mesh.positions();
    let g = grad.matrix();
    let ring = topology.one_ring(i);
    let m = ring.len();
    for &j in ring {
        let j = j as usize;
        if topology.is_boundary(j) {
            return VertexStatus::NearBoundary;
        }
        if !grad.status()[j].is_valid() {
            return VertexStatus::Degenerate;
        }
    }
    let p = pos[i];
    let at = |k: usize| pos[ring[k % m] as usize];
    // n̄_k of face (i, j_k, j_{k+1}), and its doubled area.
    let face = |k: usize| {
        let (a, b, l) = fan_face_crosses(sub(at(k), p), sub(at(k + 1), p));
        (sub(a, b), l)
    };
    let area2: f64 = (0..m).map(|k| face(k).1).sum();
    // 1/(2𝒜) = 1/area2.
    let s = 1.0 / area2;
    SCRATCH.with(|cell| {
        let (slot, acc) = &mut *cell.borrow_mut();
        if slot.len() < g.ncols() {
            slot.resize(g.ncols(), u32::MAX);
        }
        acc.clear();
        let mut prev = face(m - 1).0;
        for k in 0..m {
            let cur = face(k).0;
            // j_k borders the edges k−1 and k.
            add_gradient_rows(g, ring[k] as usize, scale(add(prev, cur), s), slot, acc);
            prev = cur;
        }
        for &(c, _) in acc.iter() {
            slot[c as usize] = u32::MAX;
        }
        // Sorted input is the assembler's cheap case.
        acc.sort_unstable_by_key(|e| e.0);
        for &(c, v) in acc.iter() {
            row.push(c, v);
        }
    });
    VertexStatus::Valid
}

/// Column → slot map and merged `(column, value)` entries.
type Scratch = (Vec<u32>, Vec<(u32, f64)>);

thread_local! {
    /// Per thread: column → slot in the row being merged (`u32::MAX` when absent; reset after each
    /// row), and the merged entries. Merging here leaves the assembler about 19 entries to sort at
    /// valence 6 instead of about 42.
    static SCRATCH: RefCell<Scratch> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// Adds `w · [row 3j; row 3j+1; row 3j+2]` of the gradient matrix to the merged row `acc`.
#[inline]
fn add_gradient_rows(
    g: &crate::sparse::SparseMatrix,
    j: usize,
    w: [f64; 3],
    slot: &mut [u32],
    acc: &mut Vec<(u32, f64)>,
) {
    let mut add = |c: u32, v: f64| {
        let s = &mut slot[c as usize];
        if *s == u32::MAX {
            *s = acc.len() as u32;
            acc.push((c, v));
        } else {
            acc[*s as usize].1 += v;
        }
    };
    let (c0, v0) = g.row(3 * j);
    let (c1, v1) = g.row(3 * j + 1);
    let (c2, v2) = g.row(3 * j + 2);
    if c0 == c1 && c1 == c2 {
        // The gradient schemes store the same columns in all three rows.
        for (idx, &c) in c0.iter().enumerate() {
            add(c, w[0] * v0[idx] + w[1] * v1[idx] + w[2] * v2[idx]);
        }
    } else {
        for (r, (cs, vs)) in [(c0, v0), (c1, v1), (c2, v2)].into_iter().enumerate() {
            for (&c, &v) in cs.iter().zip(vs) {
                add(c, w[r] * v);
            }
        }
    }
}

/// Per face, whether it is degenerate: each face is in three fans, and each fan is checked as a
/// row's and as a gradient's.
pub(crate) fn degenerate_faces(mesh: &TriMesh) -> Vec<bool> {
    const CHUNK: usize = 4096;
    let (pos, faces) = (mesh.positions(), mesh.faces());
    let mut flags = vec![false; faces.len()];
    flags
        .par_chunks_mut(CHUNK)
        .zip(faces.par_chunks(CHUNK))
        .for_each(|(flags, faces)| {
            for (flag, f) in flags.iter_mut().zip(faces) {
                let [a, b, c] = f.map(|v| pos[v as usize]);
                *flag = crate::geometry::is_degenerate(a, b, c);
            }
        });
    flags
}
