//! Δ¹, the umbrella family of Taubin, Fujiwara and Desbrun et al., and Polthier's cotangent form —
//! the paper's (2.7):
//!
//! `Δ¹f(p_i) = Σ_{j ∈ N₁(i)} w_ij (f(p_j) − f(p_i))`, with `Σ_j w_ij = 1`.
//!
//! Weights: uniform `1/n`; the area of the two faces at edge `ij`; `‖p_i − p_j‖^α` (Fujiwara: α = −1);
//! `cot α_ij + cot β_ij` (Desbrun et al. 1999), each normalised to sum to one; and Polthier's
//! `½(cot α_ij + cot β_ij)`, not normalised.
//!
//! Convention: the crate's (Δ = div ∇, see [`crate::operator`]); `L·1 = 0`. As the paper notes, Δ¹
//! is not an approximation of Δ (its normalised rows make `Δ¹x → 0` as the mesh is refined); only
//! Polthier's, which equals the area-weighted Δ⁴ times the vertex area, scales like Δ.
//!
//! Boundary vertices: [`VertexStatus::Boundary`], zero row. Non-manifold vertices (see
//! [`Topology::is_non_manifold`]): the natural row, every face at the vertex adding its share of
//! each weight (and of the area) as in a per-face assembly such as libigl's `cotmatrix`; status
//! `valid` ([`natural_row`]). A non-manifold vertex with a true boundary edge is `boundary`. Normalised weights whose sum is not
//! positive (cotangent weights around a very obtuse fan) give [`VertexStatus::Degenerate`].
//! Cost: O(valence) per vertex, no allocation (fans up to [`STACK_VALENCE`] faces live on the stack).

use crate::error::Result;
use crate::geometry::{cross, dot, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::assemble_one_ring;
use crate::operator::{Operator, Scheme, VertexStatus};

/// Fans with at most this many faces are evaluated in stack buffers; larger ones fall back to the heap.
pub const STACK_VALENCE: usize = 16;

/// Assembles the Δ¹ operator for one of the umbrella schemes (any other scheme gives uniform weights).
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn umbrella(mesh: &TriMesh, topology: &Topology, scheme: Scheme) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let pos = mesh.positions();
    let (matrix, status) = assemble_one_ring(topology, |i, w| {
        match interior_fan(pos, topology, i, |fan| umbrella_row(fan, scheme, w)) {
            Ok(s) => s,
            Err(VertexStatus::NonManifold) => natural_row(pos, topology, i, scheme, w),
            Err(s) => s,
        }
    })?;
    Ok(Operator::new(scheme, matrix, status))
}

/// What the classic one-ring schemes need of one fan face `(i, a, b)`, computed once from the three
/// edge vectors: one square root and one division per face.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FanFace {
    /// `‖(p_a − p_i) × (p_b − p_i)‖`, twice the area.
    pub twice_area: f64,
    /// Cotangent of the angle at `a` (opposite the edge `[i, b]`).
    pub cot_a: f64,
    /// Cotangent of the angle at `b` (opposite the edge `[i, a]`).
    pub cot_b: f64,
    /// `‖p_a − p_i‖²`.
    pub len2_ia: f64,
    /// `‖p_b − p_a‖²`.
    pub len2_ab: f64,
}

/// The [`FanFace`] of `(p, pa, pb)` (vertex indices `(i, a, b)`), or `None` when it is degenerate in
/// the sense of [`crate::geometry::is_degenerate`].
///
/// Every vertex of the face gets bit-identical shared quantities: the dot products are the same
/// products up to exact negations, and the cross product is taken at the face's lowest-indexed
/// corner, in the face's cyclic order. So a symmetric scheme (Polthier) assembles an exactly
/// symmetric matrix, and all three corners agree on whether the face is degenerate.
#[inline]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN must count as degenerate
pub(crate) fn fan_face(
    p: [f64; 3],
    pa: [f64; 3],
    pb: [f64; 3],
    [i, a, b]: [u32; 3],
) -> Option<FanFace> {
    let (e1, e2, e3) = (sub(pa, p), sub(pb, p), sub(pb, pa));
    let (l1, l2, l3) = (dot(e1, e1), dot(e2, e2), dot(e3, e3));
    let c = if i < a && i < b {
        cross(e1, e2)
    } else if a < b {
        cross(e3, sub(p, pa))
    } else {
        cross(sub(p, pb), sub(pa, pb))
    };
    let twice_area = dot(c, c).sqrt();
    // Infinite when the edges' fourth powers overflow: cotangents would come out zero.
    if !(twice_area > 1e-14 * l1.max(l2).max(l3) && twice_area < f64::INFINITY) {
        return None;
    }
    let inv = 1.0 / twice_area;
    let (d13, d23) = (dot(e1, e3), dot(e2, e3));
    // At a the sides are −e1 and e3; at b they are −e2 and −e3.
    let (cot_a, cot_b) = (-d13 * inv, d23 * inv);
    Some(FanFace {
        twice_area,
        cot_a,
        cot_b,
        len2_ia: l1,
        len2_ab: l3,
    })
}

/// The closed one-ring of vertex `i`, or the status of a vertex that has none.
#[inline]
fn interior_ring(topology: &Topology, i: usize) -> std::result::Result<&[u32], VertexStatus> {
    let ring = topology.one_ring(i);
    if ring.is_empty() {
        Err(VertexStatus::Isolated)
    } else if topology.is_boundary(i) {
        Err(if topology.is_non_manifold(i) {
            VertexStatus::NonManifold
        } else {
            VertexStatus::Boundary
        })
    } else {
        Ok(ring)
    }
}

/// The row of a per-face scheme at non-manifold vertex `i`, into `w` (one slot per distinct
/// neighbour of [`Topology::one_ring`], then the diagonal): every face of every fan adds its share,
/// as a per-face assembly (libigl's `cotmatrix`, `massmatrix`) does, whatever the fans. Each
/// weight is the sum over the faces at edge `ij` of what the manifold formula takes from that face,
/// and each area the sum over all faces at `i`. A vertex with a true boundary edge is
/// [`VertexStatus::Boundary`], as elsewhere; a degenerate face makes it [`VertexStatus::Degenerate`].
#[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN sum is degenerate too
pub(crate) fn natural_row(
    positions: &[[f64; 3]],
    topology: &Topology,
    i: usize,
    scheme: Scheme,
    w: &mut [f64],
) -> VertexStatus {
    let Some(fans) = topology.fans(i) else {
        return VertexStatus::Boundary;
    };
    if topology.non_manifold_on_boundary(i) {
        return VertexStatus::Boundary;
    }
    let ring = topology.one_ring(i);
    let n = ring.len();
    let slot = |j: u32| ring.iter().position(|&x| x == j).unwrap_or(0);
    let p = positions[i];
    let (mut cot, mut area_w, mut mayer_w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut mixed, mut twice_area) = (0.0, 0.0);
    for fan in fans {
        let m = fan.ring.len();
        for (t, _) in fan.faces.iter().enumerate() {
            let (a, b) = (fan.ring[t], fan.ring[(t + 1) % m]);
            let (pa, pb) = (positions[a as usize], positions[b as usize]);
            let Some(face) = fan_face(p, pa, pb, [i as u32, a, b]) else {
                return VertexStatus::Degenerate;
            };
            let (sa, sb) = (slot(a), slot(b));
            // The angle at b faces the edge [i, a], the one at a the edge [i, b].
            cot[sa] += face.cot_b;
            cot[sb] += face.cot_a;
            area_w[sa] += 0.5 * face.twice_area;
            area_w[sb] += 0.5 * face.twice_area;
            let ab = face.len2_ab.sqrt();
            mayer_w[sa] += ab / face.len2_ia.sqrt();
            let ib = sub(pb, p);
            mayer_w[sb] += ab / dot(ib, ib).sqrt();
            mixed += crate::geometry::mixed_area_at(p, pa, pb);
            twice_area += face.twice_area;
        }
    }
    let (weights, scale): (Vec<f64>, f64) = match scheme {
        Scheme::Polthier => (cot, 0.5),
        Scheme::Mayer => (mayer_w, 0.5 / (0.5 * twice_area)),
        Scheme::Desbrun => (cot, 1.5 / (0.5 * twice_area)),
        Scheme::Meyer => (cot, 0.5 / mixed),
        _ => {
            let raw: Vec<f64> = match scheme {
                Scheme::UmbrellaArea => area_w,
                Scheme::UmbrellaCot => cot,
                Scheme::UmbrellaEdge { alpha } => ring
                    .iter()
                    .map(|&j| {
                        let d = sub(positions[j as usize], p);
                        dot(d, d).powf(0.5 * alpha)
                    })
                    .collect(),
                _ => vec![1.0; n],
            };
            let total: f64 = raw.iter().sum();
            if !(total > 0.0) {
                return VertexStatus::Degenerate;
            }
            (raw, 1.0 / total)
        }
    };
    write_row(w, scale, |k| weights[k]);
    VertexStatus::Valid
}

/// Evaluates `f` on the fan faces of vertex `i` (face `k` is `(i, j_k, j_{k+1})`), in a stack buffer
/// up to [`STACK_VALENCE`] faces. `Err` with the row's status when the vertex is isolated, on the
/// boundary, or has a degenerate face.
#[inline]
pub(crate) fn interior_fan<R>(
    positions: &[[f64; 3]],
    topology: &Topology,
    i: usize,
    f: impl FnOnce(&[FanFace]) -> R,
) -> std::result::Result<R, VertexStatus> {
    let ring = interior_ring(topology, i)?;
    let n = ring.len();
    let p = positions[i];
    let mut stack = [FanFace::default(); STACK_VALENCE];
    let mut heap = Vec::new();
    let faces: &mut [FanFace] = if n <= STACK_VALENCE {
        &mut stack[..n]
    } else {
        heap.resize(n, FanFace::default());
        &mut heap
    };
    let (mut ja, mut a) = (ring[0], positions[ring[0] as usize]);
    for k in 0..n {
        let jb = ring[if k + 1 == n { 0 } else { k + 1 }];
        let b = positions[jb as usize];
        faces[k] = fan_face(p, a, b, [i as u32, ja, jb]).ok_or(VertexStatus::Degenerate)?;
        (ja, a) = (jb, b);
    }
    Ok(f(faces))
}

/// A scheme `Σ_j s·(cot α_ij + cot β_ij)(f_j − f_i)` with the row scale `s = scale(mixed area,
/// doubled fan area)` at interior vertices, the natural per-face row at non-manifold ones (Δ³, Δ⁴).
pub(crate) fn cotangent_scheme(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
    scale: impl Fn(f64, f64) -> f64 + Sync,
) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let pos = mesh.positions();
    let (matrix, status) =
        crate::operator::assemble_one_ring(topology, |i, w| {
            match cot_weights(pos, topology, i, w) {
                Ok((mixed_area, twice_area)) => {
                    scale_row(w, scale(mixed_area, twice_area));
                    VertexStatus::Valid
                }
                Err(VertexStatus::NonManifold) => natural_row(pos, topology, i, scheme, w),
                Err(status) => status,
            }
        })?;
    Ok(Operator::new(scheme, matrix, status))
}

/// Writes `cot α_ij + cot β_ij` of each neighbour `j_k` of vertex `i` into `w[k]`, streaming the fan
/// without a buffer (the cotangent schemes need nothing else of it), and returns the sums over the
/// fan of Meyer's mixed area and of the doubled face area. `Err` with the row's status as in
/// [`interior_fan`].
///
/// Faces go two at a time through [`fan_face_pair`], one per SIMD lane; an odd last face shares the
/// pair with itself. (So unlike [`fan_face`], the doubled area is taken at `i`, not at the face's
/// lowest corner: these rows are not symmetric anyway.)
#[inline]
pub(crate) fn cot_weights(
    positions: &[[f64; 3]],
    topology: &Topology,
    i: usize,
    w: &mut [f64],
) -> std::result::Result<(f64, f64), VertexStatus> {
    let ring = interior_ring(topology, i)?;
    let n = ring.len();
    let p = positions[i];
    let at = |k: usize| positions[ring[if k >= n { k - n } else { k }] as usize];
    let (mut mixed, mut twice_area) = (0.0, 0.0);
    // The angle at j_{k+1} in face k goes to neighbour k, the one at j_k to neighbour k+1 (held
    // until that face's other angle comes; neighbour 0 gets face n−1's at the end).
    let mut held = 0.0;
    let mut k = 0;
    while k < n {
        let second = if k + 1 < n { k + 1 } else { k };
        let pair = fan_face_pair(p, [at(k), at(second)], [at(k + 1), at(second + 1)])
            .ok_or(VertexStatus::Degenerate)?;
        for (lane, face) in [k, second].into_iter().enumerate().take(1 + second - k) {
            w[face] = pair.cot_b[lane] + held;
            held = pair.cot_a[lane];
            mixed += pair.mixed[lane];
            twice_area += pair.twice_area[lane];
        }
        k += 2;
    }
    w[0] += held;
    Ok((mixed, twice_area))
}

/// The cotangent-scheme quantities of two fan faces `(p, a[l], b[l])`, lane `l` each.
pub(crate) struct FanFacePair {
    twice_area: [f64; 2],
    cot_a: [f64; 2],
    cot_b: [f64; 2],
    mixed: [f64; 2],
}

/// [`fan_face`]'s arithmetic on two faces at once (with the doubled area taken at `p`): about 60
/// floating-point operations, a square root and a division per face, which bound the Δ⁴ assembly,
/// done two to an instruction. `None` if either face is degenerate.
#[inline]
pub(crate) fn fan_face_pair(
    p: [f64; 3],
    a: [[f64; 3]; 2],
    b: [[f64; 3]; 2],
) -> Option<FanFacePair> {
    use wide::{f64x2, CmpGt, CmpLt};
    let lanes = |q: [[f64; 3]; 2], c: usize| f64x2::new([q[0][c], q[1][c]]);
    let dot = |u: [f64x2; 3], v: [f64x2; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let (a, b) = (
        [0, 1, 2].map(|c| lanes(a, c)),
        [0, 1, 2].map(|c| lanes(b, c)),
    );
    let p = p.map(f64x2::splat);
    let e1 = [0, 1, 2].map(|c| a[c] - p[c]);
    let e2 = [0, 1, 2].map(|c| b[c] - p[c]);
    let e3 = [0, 1, 2].map(|c| b[c] - a[c]);
    let (l1, l2, l3) = (dot(e1, e1), dot(e2, e2), dot(e3, e3));
    let normal = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    let twice_area = dot(normal, normal).sqrt();
    // NaN compares false, so it is degenerate too; an infinite doubled area (edges beyond about
    // 1e75, whose cross product squared overflows) would give zero cotangents, so it is refused.
    let sound = twice_area.cmp_gt(f64x2::splat(1e-14) * l1.max(l2).max(l3))
        & twice_area.cmp_lt(f64x2::splat(f64::INFINITY));
    if sound.move_mask() != 0b11 {
        return None;
    }
    let inv = f64x2::ONE / twice_area;
    let (d12, d13, d23) = (dot(e1, e2), dot(e1, e3), dot(e2, e3));
    // At a the sides are −e1 and e3; at b they are −e2 and −e3.
    let (cot_a, cot_b) = (-d13 * inv, d23 * inv);
    let area = f64x2::splat(0.5) * twice_area;
    let zero = f64x2::ZERO;
    let obtuse_here = d12.cmp_lt(zero);
    let obtuse_elsewhere = d13.cmp_gt(zero) | d23.cmp_lt(zero);
    let voronoi = (l2 * cot_a + l1 * cot_b) * f64x2::splat(0.125);
    let share = obtuse_here.blend(f64x2::splat(0.5), f64x2::splat(0.25));
    let mixed = (obtuse_here | obtuse_elsewhere).blend(share * area, voronoi);
    Some(FanFacePair {
        twice_area: twice_area.to_array(),
        cot_a: cot_a.to_array(),
        cot_b: cot_b.to_array(),
        mixed: mixed.to_array(),
    })
}

/// Scales the neighbour weights `w[..n]` by `scale` and writes minus their sum as the diagonal `w[n]`.
#[inline]
pub(crate) fn scale_row(w: &mut [f64], scale: f64) {
    let n = w.len() - 1;
    let mut diagonal = 0.0;
    for slot in &mut w[..n] {
        *slot *= scale;
        diagonal -= *slot;
    }
    w[n] = diagonal;
}

/// `cot α + cot β` of neighbour `k`: the angle at `j_{k+1}` in face `k` and at `j_{k−1}` in face `k−1`.
#[inline]
pub(crate) fn cot_sum(fan: &[FanFace], k: usize) -> f64 {
    let prev = if k == 0 { fan.len() - 1 } else { k - 1 };
    fan[k].cot_b + fan[prev].cot_a
}

/// Writes `scale · weight(k)` for each neighbour and minus their sum as the diagonal.
#[inline]
pub(crate) fn write_row(w: &mut [f64], scale: f64, weight: impl Fn(usize) -> f64) {
    let n = w.len() - 1;
    let mut diagonal = 0.0;
    for (k, slot) in w[..n].iter_mut().enumerate() {
        *slot = weight(k) * scale;
        diagonal -= *slot;
    }
    w[n] = diagonal;
}

#[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN sum is degenerate too
fn umbrella_row(fan: &[FanFace], scheme: Scheme, w: &mut [f64]) -> VertexStatus {
    let n = fan.len();
    let prev = |k: usize| if k == 0 { n - 1 } else { k - 1 };
    let weight = |k: usize| -> f64 {
        match scheme {
            Scheme::UmbrellaArea => 0.5 * (fan[prev(k)].twice_area + fan[k].twice_area),
            Scheme::UmbrellaEdge { alpha } => {
                let l2 = fan[k].len2_ia;
                if alpha == -1.0 {
                    1.0 / l2.sqrt()
                } else if alpha == 2.0 {
                    l2
                } else {
                    l2.powf(0.5 * alpha)
                }
            }
            Scheme::UmbrellaCot | Scheme::Polthier => cot_sum(fan, k),
            _ => 1.0,
        }
    };
    // Weights once into the row, then the scale (the sum, for the normalised ones) and diagonal.
    for (k, slot) in w[..n].iter_mut().enumerate() {
        *slot = weight(k);
    }
    let scale = if matches!(scheme, Scheme::Polthier) {
        0.5
    } else {
        let total: f64 = w[..n].iter().sum();
        if !(total > 0.0) {
            return VertexStatus::Degenerate;
        }
        1.0 / total
    };
    let mut diagonal = 0.0;
    for wk in &mut w[..n] {
        *wk *= scale;
        diagonal -= *wk;
    }
    w[n] = diagonal;
    VertexStatus::Valid
}

/// Calls `visit(slot_a, a, slot_b, b, face)` for every face `(i, a, b)` at vertex `i` (in the
/// topology's fan orientation), with `slot_a`, `slot_b` the places of `a` and `b` in
/// [`Topology::one_ring`]: the one fan of an interior or boundary vertex, every fan of a
/// non-manifold one. Faces the topology dropped (exact duplicates) are not visited.
#[inline]
pub(crate) fn for_each_face_at(
    topology: &Topology,
    i: usize,
    mut visit: impl FnMut(usize, u32, usize, u32, u32),
) {
    let ring = topology.one_ring(i);
    let n = ring.len();
    match topology.fans(i) {
        None => {
            for (k, &f) in topology.fan_faces(i).iter().enumerate() {
                if f != crate::mesh::NO_VERTEX {
                    let next = if k + 1 == n { 0 } else { k + 1 };
                    visit(k, ring[k], next, ring[next], f);
                }
            }
        }
        Some(fans) => {
            let slot = |j: u32| ring.iter().position(|&x| x == j).unwrap_or(0);
            for fan in fans {
                let m = fan.ring.len();
                for (t, &f) in fan.faces.iter().enumerate() {
                    let (a, b) = (fan.ring[t], fan.ring[(t + 1) % m]);
                    visit(slot(a), a, slot(b), b, f);
                }
            }
        }
    }
}

/// The stiffness/mass pair of `umbrella-uniform`, `umbrella-area` and `umbrella-edge`: `C_ij` the
/// scheme's unnormalised weight `w_ij` (1; the area of the faces at edge `ij`; `‖p_i − p_j‖^α`),
/// `C_ii = −Σ_j w_ij`, and `M = diag(Σ_j w_ij)`, so that `M⁻¹C` is Δ¹ at its valid rows. Every
/// vertex on a face has its row (boundary and non-manifold ones too); an isolated vertex has an
/// empty row and mass 1. Each weight is computed alike at both ends of its edge (the doubled face
/// area at the face's lowest corner, see [`fan_face`]), so `C` is symmetric to the last bit except
/// at an edge of three or more faces, whose area sums may differ by rounding.
///
/// # Errors
/// [`crate::Error::Unsupported`] for another scheme; [`crate::Error::LengthMismatch`] when
/// `topology` belongs to another mesh.
pub fn umbrella_pair(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
) -> Result<(crate::sparse::SparseMatrix, crate::operator::MassMatrix)> {
    crate::operator::check_topology(mesh, topology)?;
    if !matches!(
        scheme,
        Scheme::UmbrellaUniform | Scheme::UmbrellaArea | Scheme::UmbrellaEdge { .. }
    ) {
        return Err(crate::Error::Unsupported(format!(
            "{scheme} has no umbrella weight pair"
        )));
    }
    let pos = mesh.positions();
    let (c, status) = assemble_one_ring(topology, |i, w| {
        let ring = topology.one_ring(i);
        if ring.is_empty() {
            return VertexStatus::Isolated;
        }
        let n = ring.len();
        let p = pos[i];
        match scheme {
            Scheme::UmbrellaArea => for_each_face_at(topology, i, |sa, a, sb, b, _| {
                let face = fan_face(p, pos[a as usize], pos[b as usize], [i as u32, a, b]);
                let half_area = face.map_or(0.0, |f| 0.5 * f.twice_area);
                w[sa] += half_area;
                w[sb] += half_area;
            }),
            Scheme::UmbrellaEdge { alpha } => {
                for (slot, &j) in w[..n].iter_mut().zip(ring) {
                    let d = sub(pos[j as usize], p);
                    let l2 = dot(d, d);
                    *slot = if alpha == -1.0 {
                        1.0 / l2.sqrt()
                    } else if alpha == 2.0 {
                        l2
                    } else {
                        l2.powf(0.5 * alpha)
                    };
                }
            }
            _ => w[..n].fill(1.0),
        }
        w[n] = -w[..n].iter().sum::<f64>();
        VertexStatus::Valid
    })?;
    let mass = (0..c.nrows())
        .map(|i| {
            let d = if status[i].is_valid() {
                -c.get(i, i)
            } else {
                0.0
            };
            // No weights (isolated, or a fan of zero area): its row is zero anyway.
            if d > 0.0 {
                d
            } else {
                1.0
            }
        })
        .collect();
    Ok((c, crate::operator::MassMatrix::Lumped(mass)))
}
