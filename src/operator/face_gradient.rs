//! The per-face gradient `G` of piecewise-linear functions and its divergence `D = −Gᵀ·M_F`, the
//! pair libigl's `grad` and pmp give (the discrete exterior calculus one).
//!
//! On face `f = (i, j, k)` with unit normal `n` and area `A`, the hat function of corner `i` has the
//! constant gradient `∇φ_i = n × (p_k − p_j) / 2A`. `G` is `3F × N`, rows `3f, 3f+1, 3f+2` holding the
//! x, y, z components on face `f`. `M_F` is the face-area mass, `A_f` on the three rows of face `f`,
//! and `D = −Gᵀ·M_F` is `N × 3F`; then `D·G = −Gᵀ M_F G` is exactly the cotangent stiffness matrix
//! `C` of [`crate::operator::cotan_pair::cotan_stiffness`] (the finite-element identity
//! `∫ ∇φ_i · ∇φ_j = −C_ij`). A face of zero area has zero rows, as it adds nothing to `C`.
//!
//! Use (the heat method of Crane et al.): solve `(M − tC) u = δ`, take `X = −Gu/|Gu|` per face and
//! solve `C φ = D X`; `φ` is the geodesic distance up to a constant (tested in `tests/laplacians.rs`).

use crate::geometry::{cross, norm, scale, sub};
use crate::mesh::TriMesh;
use crate::sparse::SparseMatrix;

/// The area of every face.
pub fn face_areas(mesh: &TriMesh) -> Vec<f64> {
    (0..mesh.face_count()).map(|f| mesh.face_area(f)).collect()
}

/// The gradient `G` (`3F × N`).
pub fn face_gradient(mesh: &TriMesh) -> SparseMatrix {
    let p = mesh.positions();
    let nf = mesh.face_count();
    let mut offsets = Vec::with_capacity(3 * nf + 1);
    offsets.push(0u32);
    let mut cols = Vec::with_capacity(9 * nf);
    let mut vals = Vec::with_capacity(9 * nf);
    for f in mesh.faces() {
        let q = f.map(|v| p[v as usize]);
        let normal = cross(sub(q[1], q[0]), sub(q[2], q[0]));
        let twice_area = norm(normal);
        let mut grads = [[0.0; 3]; 3];
        let sound =
            crate::operator::cotan_pair::face_half_cotangents(q).is_some() && twice_area > 0.0;
        if sound {
            let n = scale(normal, 1.0 / twice_area);
            for c in 0..3 {
                let edge = sub(q[(c + 2) % 3], q[(c + 1) % 3]);
                grads[c] = scale(cross(n, edge), 1.0 / twice_area);
            }
        }
        // Columns sorted within each row.
        let mut order = [0usize, 1, 2];
        order.sort_unstable_by_key(|&c| f[c]);
        for axis in 0..3 {
            if sound {
                for &c in &order {
                    cols.push(f[c]);
                    vals.push(grads[c][axis]);
                }
            }
            offsets.push(cols.len() as u32);
        }
    }
    SparseMatrix::from_parts_unchecked(3 * nf, mesh.vertex_count(), offsets, cols, vals)
}

/// The divergence `D = −Gᵀ·M_F` (`N × 3F`) of a per-face vector field.
pub fn face_divergence(mesh: &TriMesh) -> SparseMatrix {
    let g = face_gradient(mesh);
    let areas = face_areas(mesh);
    let mut d = g.transpose();
    // Row r of Gᵀ holds the face-rows' columns; scale each by −A of its face.
    let (offsets, cols): (Vec<u32>, Vec<u32>) =
        (d.row_offsets().to_vec(), d.col_indices().to_vec());
    let values = d.values_mut();
    for r in 0..offsets.len() - 1 {
        for e in offsets[r] as usize..offsets[r + 1] as usize {
            values[e] *= -areas[cols[e] as usize / 3];
        }
    }
    d
}
