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
//! stiffness of the whole mesh, boundary rows included (the natural Neumann condition), as libigl's
//! `cotmatrix` and `massmatrix` give them: each face's weights once, then the rows over a
//! topology's one-rings ([`cotan_pair_on`]), or from the face list on a soup whose topology dropped
//! faces ([`cotan_stiffness`]).
//! `C` is symmetric and negative semi-definite. At interior vertices with no degenerate face the rows
//! of `M⁻¹C` are the scheme's own; where the operator's status is not valid (boundary, degenerate)
//! they are not the paper's formula, and the status says so. A face of zero area adds nothing to
//! `C` (libigl's weights would be infinite there); a needle adds its large, finite weights.

use crate::error::{Error, Result};
use crate::geometry::{norm, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::intrinsic_delaunay::laplacian_from_edges;
use crate::operator::mass::{corner_shares, mass_from_faces, MassKind, MassMatrix};
use crate::operator::{Scheme, VertexStatus};
use crate::sparse::SparseMatrix;

/// The cotangent stiffness matrix `C` of `mesh` (symmetric, negative semi-definite, `C·1 = 0`).
///
/// Each face's weights are computed as libigl's `cotmatrix` computes them (edge lengths, and the
/// doubled area from them by Kahan's formula), so the two agree to rounding even on needles.
///
/// # Errors
/// [`crate::Error::InvalidOption`] when `C` would have more entries than a `u32` offset holds.
pub fn cotan_stiffness(mesh: &TriMesh) -> Result<SparseMatrix> {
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
/// On a mesh whose [`Topology`] keeps every face (no exact duplicates, which the topology drops
/// and libigl counts twice) the pair is assembled over the one-rings ([`cotan_pair_on`]); on other
/// soups from the face list.
///
/// # Errors
/// [`Error::Unsupported`] for a scheme outside the cotangent family.
pub fn cotan_pair(
    mesh: &TriMesh,
    scheme: Scheme,
    kind: Option<MassKind>,
) -> Result<(SparseMatrix, MassMatrix)> {
    check_cotan_scheme(scheme)?;
    match Topology::new(mesh) {
        Ok(topology) => cotan_pair_on(mesh, &topology, scheme, kind),
        Err(_) => cotan_pair_from_faces(mesh, scheme, kind),
    }
}

/// [`cotan_pair`] on a topology built beforehand: the rows of `C` and the lumped masses over the
/// topology's one-rings, each face's weights computed once ([`one_ring_pair`]); from the face list
/// when the topology dropped faces, and for the Galerkin mass.
///
/// # Errors
/// [`Error::Unsupported`] for a scheme outside the cotangent family; [`Error::LengthMismatch`] when
/// `topology` belongs to another mesh.
pub fn cotan_pair_on(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
    kind: Option<MassKind>,
) -> Result<(SparseMatrix, MassMatrix)> {
    check_cotan_scheme(scheme)?;
    crate::operator::check_topology(mesh, topology)?;
    if !topology.dropped_faces().is_empty() {
        return cotan_pair_from_faces(mesh, scheme, kind);
    }
    let lumped = match kind.or(own_lumped_kind(scheme)) {
        Some(MassKind::Galerkin) | None => MassKind::Barycentric,
        Some(k) => k,
    };
    let pair = one_ring_pair(mesh, topology, lumped)?;
    let m = match (kind, scheme) {
        (Some(MassKind::Galerkin), _) => mass_matrix(mesh, MassKind::Galerkin),
        (Some(_), _) | (None, Scheme::Meyer | Scheme::Desbrun) => MassMatrix::Lumped(pair.mass),
        (None, Scheme::Polthier) => MassMatrix::Lumped(vec![1.0; mesh.vertex_count()]),
        _ => weight_sums(&pair.stiffness),
    };
    Ok((pair.stiffness, m))
}

/// Whether [`crate::operator::assemble_with_pair`] gives `scheme` a stiffness/mass pair: the
/// cotangent family, the other umbrellas (their unnormalised weights,
/// [`crate::operator::umbrella::umbrella_pair`]) and the intrinsic schemes. Every one of them has
/// a lumped mass by default and a symmetric `C`.
pub fn has_pair(scheme: Scheme) -> bool {
    scheme.is_umbrella()
        || matches!(scheme, Scheme::Desbrun | Scheme::Meyer)
        || Scheme::INTRINSIC.contains(&scheme)
}

fn check_cotan_scheme(scheme: Scheme) -> Result<()> {
    if matches!(
        scheme,
        Scheme::UmbrellaCot | Scheme::Polthier | Scheme::Desbrun | Scheme::Meyer
    ) {
        Ok(())
    } else {
        Err(Error::Unsupported(format!(
            "{scheme} has no cotangent stiffness/mass pair; use umbrella-cot, polthier, desbrun, \
             meyer, robust or intrinsic-delaunay"
        )))
    }
}

/// The mass whose `M⁻¹C` is the scheme's Δ: mixed for Δ⁴, barycentric for Δ³.
fn own_lumped_kind(scheme: Scheme) -> Option<MassKind> {
    match scheme {
        Scheme::Meyer => Some(MassKind::Mixed),
        Scheme::Desbrun => Some(MassKind::Barycentric),
        _ => None,
    }
}

/// `diag(Σ_j C_ij) = diag(−C_ii)`, 1 where it is not positive.
fn weight_sums(c: &SparseMatrix) -> MassMatrix {
    MassMatrix::Lumped(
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
    )
}

/// [`cotan_pair`] from the face list alone (any soup): `C` by [`cotan_stiffness`].
pub(crate) fn cotan_pair_from_faces(
    mesh: &TriMesh,
    scheme: Scheme,
    kind: Option<MassKind>,
) -> Result<(SparseMatrix, MassMatrix)> {
    check_cotan_scheme(scheme)?;
    let c = cotan_stiffness(mesh)?;
    let m = match (kind, scheme) {
        (Some(k), _) => mass_matrix(mesh, k),
        (None, Scheme::Meyer) => mass_matrix(mesh, MassKind::Mixed),
        (None, Scheme::Desbrun) => mass_matrix(mesh, MassKind::Barycentric),
        (None, Scheme::Polthier) => MassMatrix::Lumped(vec![1.0; mesh.vertex_count()]),
        // umbrella-cot, the one scheme left.
        (None, _) => weight_sums(&c),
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

/// What the one-ring assembly needs of one face, computed once per face: the `½ cot` of each
/// corner (zero for a face of zero area, as in [`cotan_stiffness`]), each corner's lumped mass
/// share, and whether the face is sound for the fan schemes (the degeneracy test of Δ⁴'s fan faces).
///
#[derive(Debug, Clone, Copy)]
struct FaceCorners {
    half_cot: [f64; 3],
    share: [f64; 3],
    sound: bool,
}

/// One face's [`FaceCorners`], with libigl's arithmetic: the edge lengths, the area from them by
/// Kahan's formula, `½ cot` as [`face_half_cotangents`] and the shares as [`mass_matrix`] takes
/// them, so the one-ring pair equals the face-list one up to the order of the sums.
#[inline]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN must count as unsound
fn face_corners(q: [[f64; 3]; 3], kind: MassKind) -> FaceCorners {
    let l = [0, 1, 2].map(|k| norm(sub(q[(k + 1) % 3], q[(k + 2) % 3])));
    let l2 = l.map(|x| x * x);
    let (a, c) = (l[0].max(l[1]).max(l[2]), l[0].min(l[1]).min(l[2]));
    let b = l[0].min(l[1]).max(l[0].max(l[1]).min(l[2]));
    let arg = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    let root = arg.max(0.0).sqrt();
    let (area, twice_area) = (0.25 * root, 2.0 * 0.25 * root);
    let half_cot = if twice_area > 0.0 && twice_area.is_finite() {
        [0, 1, 2].map(|k| {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            (l2[i] + l2[j] - l2[k]) / twice_area / 4.0
        })
    } else {
        [0.0; 3]
    };
    FaceCorners {
        half_cot,
        share: corner_shares(l2, area, kind),
        sound: twice_area > 1e-14 * l2[0].max(l2[1]).max(l2[2]) && twice_area < f64::INFINITY,
    }
}

/// A row of the one-ring pair: whether `C` keeps it, the vertex's lumped mass, and the status of
/// the row of `M⁻¹C` (Δ⁴'s and Δ³'s rule).
#[derive(Debug, Clone, Copy)]
struct PairRow {
    kept: bool,
    mass: f64,
    status: VertexStatus,
}

impl crate::sparse::RowStatus for PairRow {
    const VALID: Self = PairRow {
        kept: true,
        mass: 0.0,
        status: VertexStatus::Valid,
    };
    const DEGENERATE: Self = PairRow {
        kept: false,
        mass: 0.0,
        status: VertexStatus::Degenerate,
    };
    fn is_valid(self) -> bool {
        self.kept
    }
}

/// `C`, the lumped mass of `kind` and the status of each row of `M⁻¹C`, assembled over the one-rings.
pub(crate) struct OneRingPair {
    pub stiffness: SparseMatrix,
    pub mass: Vec<f64>,
    pub status: Vec<VertexStatus>,
}

/// Assembles `C` row by row over the topology's one-rings with the engine of Δ⁴
/// (`assemble_adjacency` on the topology's rings): row `i` is the sum over every face at `i` (of every
/// fan, at interior, boundary and non-manifold vertices alike, as libigl's per-face `cotmatrix`)
/// of its `½ cot` weights, and `M_ii` the sum of the faces' shares, in the same pass. Each face's
/// weights are computed once beforehand, in parallel; a face's weights are bit-identical in the
/// rows of its three corners, so `C` is exactly symmetric wherever an edge has at most two faces.
/// The status is Δ⁴'s: `boundary` at an open fan (a non-manifold vertex with a true boundary
/// edge), `degenerate` next to an unsound face, `isolated`, else `valid`.
///
/// The topology must keep every face (see [`cotan_pair_on`]).
pub(crate) fn one_ring_pair(
    mesh: &TriMesh,
    topology: &Topology,
    kind: MassKind,
) -> Result<OneRingPair> {
    use crate::operator::umbrella::for_each_face_at;
    use rayon::prelude::*;
    let (pos, faces) = (mesh.positions(), mesh.faces());
    // Collected in parallel, each face written once where it lands: a filled table first would
    // cost a single-threaded pass over every page.
    let mut table = Vec::with_capacity(faces.len());
    crate::memory::advise_huge_pages(table.spare_capacity_mut());
    faces
        .par_iter()
        .with_min_len(4096)
        .map(|f| face_corners(f.map(|v| pos[v as usize]), kind))
        .collect_into_vec(&mut table);
    let (offsets, ring) = topology.ring_arrays();
    let (stiffness, rows) = crate::sparse::assemble_adjacency(offsets, ring, |i, w| {
        let n = topology.one_ring(i).len();
        if n == 0 {
            return PairRow {
                kept: false,
                mass: 0.0,
                status: VertexStatus::Isolated,
            };
        }
        let (mut mass, mut sound) = (0.0, true);
        let v = i as u32;
        for_each_face_at(topology, i, |sa, a, sb, b, f| {
            let (face, t) = (faces[f as usize], &table[f as usize]);
            let corner = |x: u32| {
                if face[0] == x {
                    0
                } else if face[1] == x {
                    1
                } else {
                    2
                }
            };
            // The angle at b faces the edge [i, a], the one at a the edge [i, b].
            w[sa] += t.half_cot[corner(b)];
            w[sb] += t.half_cot[corner(a)];
            mass += t.share[corner(v)];
            sound &= t.sound;
        });
        w[n] = -w[..n].iter().sum::<f64>();
        let open = match topology.fans(i) {
            None => topology.is_boundary(i),
            Some(_) => topology.non_manifold_on_boundary(i),
        };
        let status = if open {
            VertexStatus::Boundary
        } else if !sound || !(mass > 0.0) {
            VertexStatus::Degenerate
        } else {
            VertexStatus::Valid
        };
        PairRow {
            kept: true,
            mass,
            status,
        }
    })?;
    Ok(OneRingPair {
        stiffness,
        mass: rows.iter().map(|r| r.mass).collect(),
        status: rows.iter().map(|r| r.status).collect(),
    })
}

/// `M⁻¹C` at the rows whose status is valid, empty rows elsewhere (a row that comes out
/// non-finite is emptied and made `degenerate`), in parallel over blocks of rows.
pub(crate) fn inverse_mass_times_at_valid(
    c: &SparseMatrix,
    mass: &[f64],
    status: &mut [VertexStatus],
) -> SparseMatrix {
    use crate::sparse::{carve_by_offsets, row_blocks};
    use rayon::prelude::*;
    let n = c.nrows();
    let (c_offsets, c_cols, c_vals) = (c.row_offsets(), c.col_indices(), c.values());
    status
        .par_iter_mut()
        .enumerate()
        .with_min_len(4096)
        .for_each(|(r, s)| {
            let range = c_offsets[r] as usize..c_offsets[r + 1] as usize;
            let inv = 1.0 / mass[r];
            if s.is_valid() && !c_vals[range].iter().all(|v| (v * inv).is_finite()) {
                *s = VertexStatus::Degenerate;
            }
        });
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0u32);
    let mut total = 0u32;
    for r in 0..n {
        if status[r].is_valid() {
            total += c_offsets[r + 1] - c_offsets[r];
        }
        offsets.push(total);
    }
    let (mut cols, mut vals) = (vec![0u32; total as usize], vec![0.0f64; total as usize]);
    let blocks: Vec<_> = row_blocks(n, 4096).collect();
    let col_pieces = carve_by_offsets(&mut cols, &offsets, &blocks);
    let val_pieces = carve_by_offsets(&mut vals, &offsets, &blocks);
    let status = &*status;
    blocks
        .into_par_iter()
        .zip(col_pieces.into_par_iter().zip(val_pieces))
        .for_each(|((lo, hi), (cp, vp))| {
            let mut at = 0;
            for r in (lo..hi).filter(|&r| status[r].is_valid()) {
                let range = c_offsets[r] as usize..c_offsets[r + 1] as usize;
                let len = range.len();
                cp[at..at + len].copy_from_slice(&c_cols[range.clone()]);
                let inv = 1.0 / mass[r];
                for (o, &v) in vp[at..at + len].iter_mut().zip(&c_vals[range]) {
                    *o = v * inv;
                }
                at += len;
            }
        });
    SparseMatrix::from_parts_unchecked(n, n, offsets, cols, vals)
}

/// Δ⁴ or Δ³ with its own pair, from one one-ring assembly: `C` and `M` as [`one_ring_pair`], the
/// operator `M⁻¹C` at the valid rows. Equal to [`crate::operator::assemble`]'s matrix at its
/// valid rows up to rounding (the weights here take libigl's arithmetic, Δ⁴'s its own).
///
/// # Errors
/// [`Error::Unsupported`] for another scheme; [`Error::LengthMismatch`] when `topology` belongs to
/// another mesh.
pub(crate) fn own_pair_operator(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
) -> Result<crate::operator::Operator> {
    let kind = own_lumped_kind(scheme)
        .ok_or_else(|| Error::Unsupported(format!("{scheme} is not Δ⁴ or Δ³")))?;
    crate::operator::check_topology(mesh, topology)?;
    let OneRingPair {
        stiffness,
        mass,
        mut status,
    } = one_ring_pair(mesh, topology, kind)?;
    let matrix = inverse_mass_times_at_valid(&stiffness, &mass, &mut status);
    Ok(crate::operator::Operator::new(scheme, matrix, status)
        .with_pair(stiffness, MassMatrix::Lumped(mass)))
}
