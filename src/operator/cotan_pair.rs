//! The stiffness and mass matrices `(C, M)` of the cotangent family, apart, so that `Δ = M⁻¹C`:
//!
//! | scheme | `M` | `Δ = M⁻¹C` |
//! |---|---|---|
//! | `meyer` | [`MassKind::Mixed`] | Δ⁴ |
//! | `desbrun` | [`MassKind::Barycentric`] | Δ³ (2.10) |
//! | `polthier` | identity | `½(cot α + cot β)` |
//! | `umbrella-cot` | `diag(Σ_j C_ij)`, the weight sums | Δ¹ with cotangent weights (2.7) |
//!
//! `C_ij = ½ Σ (cot α + cot β)` over the faces at edge `ij`, `C_ii = −Σ_j C_ij`: the finite-element
//! stiffness of the whole mesh, assembled face by face from the raw triangles (any soup), boundary
//! rows included (the natural Neumann condition), as libigl's `cotmatrix` and `massmatrix` give them.
//! `C` is symmetric and negative semi-definite. At interior vertices with no degenerate face the rows
//! of `M⁻¹C` are the scheme's own; where the operator's status is not valid (boundary, degenerate)
//! they are not the paper's formula, and the status says so. A face of zero area adds nothing to
//! `C` (libigl's weights would be infinite there); a needle adds its large, finite weights.

use crate::error::{Error, Result};
use crate::geometry::{norm, sub};
use crate::mesh::TriMesh;
use crate::operator::intrinsic_delaunay::laplacian_from_edges;
use crate::operator::mass::{mass_from_faces, MassKind, MassMatrix};
use crate::operator::Scheme;
use crate::sparse::SparseMatrix;

/// The cotangent stiffness matrix `C` of `mesh` (symmetric, negative semi-definite, `C·1 = 0`).
///
/// Each face's weights are computed as libigl's `cotmatrix` computes them (edge lengths, and the
/// doubled area from them by Kahan's formula), so the two agree to rounding even on needles.
pub fn cotan_stiffness(mesh: &TriMesh) -> SparseMatrix {
    let p = mesh.positions();
    let mut edges: Vec<(u32, u32, f64)> = Vec::with_capacity(3 * mesh.face_count());
    for f in mesh.faces() {
        let Some(half_cot) = face_half_cotangents(f.map(|v| p[v as usize])) else {
            continue;
        };
        for k in 0..3 {
            edges.push((f[(k + 1) % 3], f[(k + 2) % 3], half_cot[k]));
        }
    }
    laplacian_from_edges(mesh.vertex_count(), &edges)
}

/// `½ cot` of each corner of a face, or `None` when its area is zero (or not finite): libigl's
/// `cotmatrix_entries`, with the doubled area from the edge lengths by Kahan's stable Heron formula.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN must count as degenerate
pub(crate) fn face_half_cotangents(q: [[f64; 3]; 3]) -> Option<[f64; 3]> {
    let l = [0, 1, 2].map(|k| norm(sub(q[(k + 1) % 3], q[(k + 2) % 3])));
    let mut s = l;
    s.sort_unstable_by(|x, y| y.total_cmp(x));
    let (a, b, c) = (s[0], s[1], s[2]);
    let arg = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    let twice_area = 2.0 * 0.25 * arg.sqrt();
    if !(twice_area > 0.0) || !twice_area.is_finite() {
        return None;
    }
    Some([0, 1, 2].map(|k| {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        (l[i] * l[i] + l[j] * l[j] - l[k] * l[k]) / twice_area / 4.0
    }))
}

/// The mass matrix of `kind` on `mesh` (every face, whatever its connectivity).
pub fn mass_matrix(mesh: &TriMesh, kind: MassKind) -> MassMatrix {
    let p = mesh.positions();
    let faces = mesh.faces().iter().map(|f| {
        let q = f.map(|v| p[v as usize]);
        // As libigl's massmatrix: edge lengths, and the area from them by Kahan's formula.
        let l = [0, 1, 2].map(|k| norm(sub(q[(k + 2) % 3], q[(k + 1) % 3])));
        let mut s = l;
        s.sort_unstable_by(|x, y| y.total_cmp(x));
        let (a, b, c) = (s[0], s[1], s[2]);
        let arg = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
        let area = 0.25 * arg.max(0.0).sqrt();
        (*f, l.map(|x| x * x), area)
    });
    mass_from_faces(mesh.vertex_count(), faces, kind)
}

/// The scheme's own mass matrix (see the table above), or the mass of `kind` when one is given.
///
/// # Errors
/// [`Error::Unsupported`] for a scheme outside the cotangent family.
pub fn cotan_pair(
    mesh: &TriMesh,
    scheme: Scheme,
    kind: Option<MassKind>,
) -> Result<(SparseMatrix, MassMatrix)> {
    let c = cotan_stiffness(mesh);
    let m = match (kind, scheme) {
        (Some(k), Scheme::UmbrellaCot | Scheme::Polthier | Scheme::Desbrun | Scheme::Meyer) => {
            mass_matrix(mesh, k)
        }
        (None, Scheme::Meyer) => mass_matrix(mesh, MassKind::Mixed),
        (None, Scheme::Desbrun) => mass_matrix(mesh, MassKind::Barycentric),
        (None, Scheme::Polthier) => MassMatrix::Lumped(vec![1.0; mesh.vertex_count()]),
        (None, Scheme::UmbrellaCot) => MassMatrix::Lumped(
            (0..c.nrows())
                .map(|i| {
                    let d = -c.get(i, i);
                    if d > 0.0 {
                        d
                    } else {
                        // No weights (isolated, or only degenerate faces): its row is zero anyway.
                        1.0
                    }
                })
                .collect(),
        ),
        _ => {
            return Err(Error::Unsupported(format!(
                "{scheme} has no stiffness/mass pair; use umbrella-cot, polthier, desbrun, meyer, \
                 robust or intrinsic-delaunay"
            )))
        }
    };
    Ok((c, m))
}

/// `Δ = M⁻¹C` for a lumped `M`; rows where `M_ii` is not positive are left empty.
///
/// # Errors
/// [`Error::Unsupported`] for a Galerkin `M`, whose inverse is dense.
pub fn lumped_inverse_times(c: &SparseMatrix, m: &MassMatrix) -> Result<SparseMatrix> {
    let d = m.diagonal().ok_or_else(|| {
        Error::Unsupported(
            "M⁻¹C is dense for the Galerkin mass matrix; use C and M themselves".into(),
        )
    })?;
    let mut offsets = Vec::with_capacity(c.nrows() + 1);
    offsets.push(0u32);
    let (mut cols, mut vals) = (Vec::with_capacity(c.nnz()), Vec::with_capacity(c.nnz()));
    for r in 0..c.nrows() {
        let (rc, rv) = c.row(r);
        if d[r] > 0.0 && rv.iter().all(|v| v.is_finite()) {
            let inv = 1.0 / d[r];
            cols.extend_from_slice(rc);
            vals.extend(rv.iter().map(|v| v * inv));
        }
        offsets.push(cols.len() as u32);
    }
    Ok(SparseMatrix::from_parts_unchecked(
        c.nrows(),
        c.ncols(),
        offsets,
        cols,
        vals,
    ))
}
