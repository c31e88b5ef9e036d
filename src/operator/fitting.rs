//! Δᶠ, the LBO of a local quadratic least-squares fit — paper Section 3.2B, (3.11) — on the one-ring
//! (`fitting`) or the two-ring (`fitting-2ring`), and the fit's principal curvatures.
//!
//! # One-ring fit (the paper's steps 1–4)
//! 1. Angles `α_k = ∠(p_{j_k} − p_i, p_{j_{k+1}} − p_i)`, normalised to `β_k = 2π α_k / Σα`.
//! 2. Parameters `q_0 = (0, 0)`, `q_k = ‖p_{j_k} − p_i‖ (cos θ_k, sin θ_k)`, `θ_k = β_1 + … + β_{k−1}`
//!    (counter-clockwise, so `t₁ × t₂` follows the mesh orientation).
//! 3. Basis `{1, ξ₁, ξ₂, ½ξ₁², ξ₁ξ₂, ½ξ₂²}`; positions and `f` are fitted in the least-squares sense
//!    by the normal equations `AᵀA c = Aᵀ P`.
//! 4. `Δᶠf(p_i)` is the LBO of the fitted `f̃` over the fitted surface `G̃` at `(0, 0)`:
//!    `Δf = g^{ij}(∂ᵢⱼf − Γᵏᵢⱼ ∂ₖf)` with `Γᵏᵢⱼ = g^{kl}⟨t_l, t_ij⟩` (equivalent to (2.4)/(2.5)). That
//!    is `λᵀ d` for the fitted coefficients `d = (AᵀA)⁻¹Aᵀ f`, with
//!    `λ = (0, −g^{1l}s_l, −g^{2l}s_l, g^{11}, 2g^{12}, g^{22})`, `s_l = g^{ij}⟨t_l, t_ij⟩`, so the row
//!    is `w_k = (AᵀA)⁻¹λ · B(q_k)` — the matrix `C` of (3.11) is never formed.
//!
//! The parameters are divided by the mean edge length before fitting (the LBO does not depend on the
//! parameterisation), so the conditioning test below is scale-invariant.
//!
//! # Fallbacks (paper, cases a and b)
//! - **Valence 3 or 4**: the reduced basis `{1, ξ₁, ξ₂, ½(ξ₁² + ξ₂²)}` ([`VertexStatus::ReducedBasis`]);
//!   then `t₁₁ = t₂₂`, `t₁₂ = 0` and `∂₁₁f = ∂₂₂f`, `∂₁₂f = 0`. Such rows do not converge in general.
//! - **(Nearly) singular normal equations**: when Cholesky fails or the reciprocal 1-norm condition
//!   number of the (scaled) `AᵀA` is below [`MIN_RCOND`] = 10⁻¹⁰, the minimum-norm least-squares
//!   solution `(AᵀA)⁺Aᵀ` from the eigen-decomposition of `AᵀA`, eigenvalues below `MIN_RCOND · λ_max`
//!   discarded ([`VertexStatus::MinimumNorm`]; takes precedence over `ReducedBasis`).
//! - A fitted surface with (nearly) parallel tangents (`det G ≤ 10⁻¹² g₁₁g₂₂`) is
//!   [`VertexStatus::Degenerate`].
//!
//! # Two-ring fit
//! Samples: `p_i`, its one-ring and its second ring. Parameterisation: orthogonal projection onto
//! the plane through `p_i` normal to the area-weighted fan normal, with `ξ₁` along the projection of
//! `p_{j_1} − p_i` (a local graph parameterisation, smooth as `h → 0`, so the fit is exact for
//! quadratic data and converges at every valence, 3 and 4 included). Full basis always; the same
//! minimum-norm fallback. A vertex with a boundary neighbour (incomplete two-ring) is
//! [`VertexStatus::NearBoundary`]; one whose two-ring ball has more than
//! [`crate::operator::MAX_TWO_RING_SUPPORT`] vertices is [`VertexStatus::SupportTooLarge`].
//!
//! # Convention, boundary, cost
//! The crate's convention: Δ = div ∇, `L·1 = 0` to rounding, `Δx = −(κ₁+κ₂) n`. Exact for quadratic
//! `f` on planar fans of valence ≥ 5 (and on planar two-rings). Boundary vertices:
//! [`VertexStatus::Boundary`], zero row. Cost: O(valence) (two-ring: O(Σ valence of the
//! neighbours)) plus one 6×6 Cholesky per vertex (one 6×6 eigen-decomposition on the fallback
//! path), no per-vertex allocation.
// Fans are cyclic (k and k + 1 index the ring together), and `!(x > t)` is the comparison that
// also rejects NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use std::cell::RefCell;

use nalgebra::{Matrix6, Matrix6x3, Vector6};

use crate::error::Result;
use crate::geometry::{add, angle_at, cross, dot, norm, principal_from_forms, scale, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::support::support_too_large;
use crate::operator::{assemble_rows, one_ring_status, Operator, RowBuilder, Scheme, VertexStatus};

/// Reciprocal condition number (1-norm, of the scaled `AᵀA`) below which the normal equations count
/// as singular and the minimum-norm solution is used; also the relative eigenvalue cut-off of that
/// solution.
pub const MIN_RCOND: f64 = 1e-10;

/// One fitted point: parameter (scaled), position relative to `p_i`, column.
#[derive(Debug, Clone, Copy)]
struct Sample {
    eta: [f64; 2],
    p: [f64; 3],
    col: u32,
}

thread_local! {
    static SAMPLES: RefCell<Vec<Sample>> = const { RefCell::new(Vec::new()) };
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Basis {
    Full,
    Reduced,
}

#[inline]
fn basis(eta: [f64; 2], b: Basis) -> Vector6<f64> {
    let (x, y) = (eta[0], eta[1]);
    match b {
        Basis::Full => Vector6::new(1.0, x, y, 0.5 * x * x, x * y, 0.5 * y * y),
        Basis::Reduced => Vector6::new(1.0, x, y, 0.5 * (x * x + y * y), 0.0, 0.0),
    }
}

/// The fitted surface's derivatives at `(0, 0)`.
#[derive(Debug, Clone, Copy)]
struct LocalGeometry {
    t1: [f64; 3],
    t2: [f64; 3],
    t11: [f64; 3],
    t12: [f64; 3],
    t22: [f64; 3],
    /// `G⁻¹` as `(g^{11}, g^{12}, g^{22})`.
    ginv: [f64; 3],
}

/// A solved fit: the (pseudo-)inverse of the normal matrix and the surface it gives.
struct Fit {
    minv: Matrix6<f64>,
    geometry: LocalGeometry,
    basis: Basis,
    min_norm: bool,
}

impl Fit {
    fn status(&self) -> VertexStatus {
        if self.min_norm {
            VertexStatus::MinimumNorm
        } else if self.basis == Basis::Reduced {
            VertexStatus::ReducedBasis
        } else {
            VertexStatus::Valid
        }
    }
}

fn solve(samples: &[Sample], b: Basis) -> std::result::Result<Fit, VertexStatus> {
    let mut m = Matrix6::<f64>::zeros();
    let mut r = Matrix6x3::<f64>::zeros();
    for s in samples {
        let v = basis(s.eta, b);
        m.ger(1.0, &v, &v, 1.0);
        for c in 0..3 {
            for l in 0..6 {
                r[(l, c)] += v[l] * s.p[c];
            }
        }
    }
    if b == Basis::Reduced {
        // The two unused coefficients are pinned to zero by an identity block.
        m[(4, 4)] = 1.0;
        m[(5, 5)] = 1.0;
    }
    let mut min_norm = true;
    let mut minv = Matrix6::<f64>::zeros();
    if let Some(ch) = m.cholesky() {
        let inv = ch.inverse();
        let rcond = 1.0 / (norm1(&m) * norm1(&inv));
        if rcond >= MIN_RCOND {
            minv = inv;
            min_norm = false;
        }
    }
    if min_norm {
        minv = pseudo_inverse(&m);
    }
    let c = minv * r;
    let row = |l: usize| [c[(l, 0)], c[(l, 1)], c[(l, 2)]];
    let (t11, t12, t22) = match b {
        Basis::Full => (row(3), row(4), row(5)),
        Basis::Reduced => (row(3), [0.0; 3], row(3)),
    };
    let (t1, t2) = (row(1), row(2));
    let (g11, g12, g22) = (dot(t1, t1), dot(t1, t2), dot(t2, t2));
    let det = g11 * g22 - g12 * g12;
    if !(det > 1e-12 * g11 * g22) {
        return Err(VertexStatus::Degenerate);
    }
    let ginv = [g22 / det, -g12 / det, g11 / det];
    Ok(Fit {
        minv,
        geometry: LocalGeometry {
            t1,
            t2,
            t11,
            t12,
            t22,
            ginv,
        },
        basis: b,
        min_norm,
    })
}

fn norm1(m: &Matrix6<f64>) -> f64 {
    (0..6)
        .map(|c| (0..6).map(|r| m[(r, c)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

fn pseudo_inverse(m: &Matrix6<f64>) -> Matrix6<f64> {
    let eig = m.symmetric_eigen();
    let lmax = eig.eigenvalues.iter().fold(0.0f64, |a, &l| a.max(l));
    let mut inv = Matrix6::<f64>::zeros();
    for k in 0..6 {
        let l = eig.eigenvalues[k];
        if l > MIN_RCOND * lmax {
            let v = eig.eigenvectors.column(k);
            inv.ger(1.0 / l, &v, &v, 1.0);
        }
    }
    inv
}

impl LocalGeometry {
    /// `λ` with `Δf = λᵀ d`, in the coefficients of `basis`.
    fn laplacian_functional(&self, b: Basis) -> Vector6<f64> {
        let [gi11, gi12, gi22] = self.ginv;
        let s = |t: [f64; 3]| {
            gi11 * dot(t, self.t11) + 2.0 * gi12 * dot(t, self.t12) + gi22 * dot(t, self.t22)
        };
        let (s1, s2) = (s(self.t1), s(self.t2));
        let l1 = -(gi11 * s1 + gi12 * s2);
        let l2 = -(gi12 * s1 + gi22 * s2);
        match b {
            Basis::Full => Vector6::new(0.0, l1, l2, gi11, 2.0 * gi12, gi22),
            Basis::Reduced => Vector6::new(0.0, l1, l2, gi11 + gi22, 0.0, 0.0),
        }
    }

    /// Unit normal `t₁ × t₂ / ‖·‖` and the principal curvatures and directions, `k1 ≥ k2`, positive
    /// where the surface bends away from the normal (a sphere with outward normal).
    fn principal(&self) -> PrincipalCurvatures {
        let nn = cross(self.t1, self.t2);
        let normal = scale(nn, 1.0 / norm(nn));
        let (b11, b12, b22) = (
            -dot(self.t11, normal),
            -dot(self.t12, normal),
            -dot(self.t22, normal),
        );
        let (k1, k2, d1) = principal_from_forms(self.ginv, [b11, b12, b22], self.t1, self.t2);
        PrincipalCurvatures {
            k1,
            k2,
            d1,
            d2: cross(normal, d1),
            normal,
            status: VertexStatus::Valid,
        }
    }
}

/// Fills `samples` with `p_i` and its one-ring, parameterised by the paper's steps 1–2.
fn one_ring_samples(pos: &[[f64; 3]], ring: &[u32], i: usize, samples: &mut Vec<Sample>) {
    let m = ring.len();
    let p = pos[i];
    let at = |k: usize| pos[ring[k % m] as usize];
    let total: f64 = (0..m).map(|k| angle_at(p, at(k), at(k + 1))).sum();
    let mean: f64 = (0..m).map(|k| norm(sub(at(k), p))).sum::<f64>() / m as f64;
    let (to_beta, inv_h) = (std::f64::consts::TAU / total, 1.0 / mean);
    samples.clear();
    samples.push(Sample {
        eta: [0.0, 0.0],
        p: [0.0; 3],
        col: i as u32,
    });
    let mut theta = 0.0f64;
    for k in 0..m {
        let d = sub(at(k), p);
        let r = norm(d) * inv_h;
        let (s, c) = theta.sin_cos();
        samples.push(Sample {
            eta: [r * c, r * s],
            p: d,
            col: ring[k],
        });
        theta += to_beta * angle_at(p, at(k), at(k + 1));
    }
}

/// Fills `samples` with `p_i`, its one-ring and second ring, projected onto the plane normal to the
/// area-weighted fan normal. `None` when that normal vanishes.
fn two_ring_samples(
    pos: &[[f64; 3]],
    topology: &Topology,
    i: usize,
    samples: &mut Vec<Sample>,
) -> Option<()> {
    let ring = topology.one_ring(i);
    let m = ring.len();
    let p = pos[i];
    let at = |k: usize| pos[ring[k % m] as usize];
    let mut nn = [0.0; 3];
    for k in 0..m {
        nn = add(nn, cross(sub(at(k), p), sub(at(k + 1), p)));
    }
    let l = norm(nn);
    let mean: f64 = (0..m).map(|k| norm(sub(at(k), p))).sum::<f64>() / m as f64;
    if !(l > 0.0) {
        return None;
    }
    let n = scale(nn, 1.0 / l);
    let d0 = sub(at(0), p);
    let e = sub(d0, scale(n, dot(d0, n)));
    let el = norm(e);
    if !(el > 1e-12 * mean) {
        return None;
    }
    let e1 = scale(e, 1.0 / el);
    let e2 = cross(n, e1);
    let inv_h = 1.0 / mean;
    samples.clear();
    let push = |v: u32, samples: &mut Vec<Sample>| {
        let d = sub(pos[v as usize], p);
        samples.push(Sample {
            eta: [dot(d, e1) * inv_h, dot(d, e2) * inv_h],
            p: d,
            col: v,
        });
    };
    // Each vertex once: marked with this row's stamp when pushed (a linear scan over the samples
    // would be quadratic in the size of the two-ring, which is large next to a high valence).
    SEEN.with(|cell| {
        let (seen, count) = &mut *cell.borrow_mut();
        if seen.len() < pos.len() {
            seen.resize(pos.len(), 0);
        }
        *count = count.wrapping_add(1);
        if *count == 0 {
            seen.fill(0);
            *count = 1;
        }
        let stamp = *count;
        let mut push_new = |v: u32, samples: &mut Vec<Sample>| {
            if std::mem::replace(&mut seen[v as usize], stamp) != stamp {
                push(v, samples);
            }
        };
        push_new(i as u32, samples);
        for &j in ring {
            push_new(j, samples);
        }
        for &j in ring {
            for &v in topology.one_ring(j as usize) {
                push_new(v, samples);
            }
        }
    });
    Some(())
}

thread_local! {
    /// Per thread: per vertex, the stamp of the last two-ring it was sampled in, and the last stamp.
    static SEEN: RefCell<(Vec<u32>, u32)> = const { RefCell::new((Vec::new(), 0)) };
}

fn push_weights(fit: &Fit, samples: &[Sample], row: &mut RowBuilder) {
    let mut u = fit.minv * fit.geometry.laplacian_functional(fit.basis);
    if fit.min_norm && !samples.is_empty() {
        // A pseudo-inverse reproduces constants only where the constant lies in the kept
        // eigenspace; shifting the constant coefficient restores Δ1 = 0 (every basis starts with 1).
        let sum: f64 = samples
            .iter()
            .map(|s| u.dot(&basis(s.eta, fit.basis)))
            .sum();
        u[0] -= sum / samples.len() as f64;
    }
    for s in samples {
        row.push(s.col, u.dot(&basis(s.eta, fit.basis)));
    }
}

/// Which neighbourhood a fit samples.
#[derive(Clone, Copy)]
enum Reach {
    OneRing,
    TwoRing,
}

/// The fit at vertex `i` over its one-ring (the reduced basis at valence 3–4) or its two-ring
/// (the full basis; refused near the boundary and where the support is too large).
fn fit_at(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    samples: &mut Vec<Sample>,
    reach: Reach,
) -> std::result::Result<Fit, VertexStatus> {
    if let Some(s) = one_ring_status(mesh, topology, i) {
        return Err(s);
    }
    let ring = topology.one_ring(i);
    match reach {
        Reach::OneRing => {
            one_ring_samples(mesh.positions(), ring, i, samples);
            let b = if ring.len() <= 4 {
                Basis::Reduced
            } else {
                Basis::Full
            };
            solve(samples, b)
        }
        Reach::TwoRing => {
            if ring.iter().any(|&j| topology.is_boundary(j as usize)) {
                return Err(VertexStatus::NearBoundary);
            }
            if support_too_large(topology, i) {
                return Err(VertexStatus::SupportTooLarge);
            }
            two_ring_samples(mesh.positions(), topology, i, samples)
                .ok_or(VertexStatus::Degenerate)?;
            solve(samples, Basis::Full)
        }
    }
}

/// Writes vertex `i`'s Δᶠ row (one-ring fit) and returns its status.
pub(crate) fn fitting_row(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    row: &mut RowBuilder,
) -> VertexStatus {
    row_from_fit(Reach::OneRing, mesh, topology, i, row)
}

/// Writes vertex `i`'s two-ring Δᶠ row and returns its status.
pub(crate) fn fitting_two_ring_row(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    row: &mut RowBuilder,
) -> VertexStatus {
    row_from_fit(Reach::TwoRing, mesh, topology, i, row)
}

/// Fits over `reach` on the thread's sample buffer and writes the resulting weights into `row`.
fn row_from_fit(
    reach: Reach,
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    row: &mut RowBuilder,
) -> VertexStatus {
    SAMPLES.with(|cell| {
        let samples = &mut cell.borrow_mut();
        match fit_at(mesh, topology, i, samples, reach) {
            Ok(fit) => {
                push_weights(&fit, samples, row);
                fit.status()
            }
            Err(s) => s,
        }
    })
}

/// Δᶠ on the one-ring (3.11).
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
///
/// # Examples
/// ```
/// use beltrami::{assemble, Scheme, Topology};
/// let mesh = beltrami::shapes::icosphere(1.0, 3);
/// let topology = Topology::new(&mesh)?;
/// let op = assemble(&mesh, &topology, Scheme::Fitting)?;
/// let dx = op.apply_vec3(mesh.positions())?;
/// // κ₁ + κ₂ = 2 on the unit sphere.
/// assert!((beltrami::geometry::norm(dx[100]) - 2.0).abs() < 0.02);
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn fitting(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    let (matrix, status) = assemble_rows(n, n, 1, |i, row| fitting_row(mesh, topology, i, row))?;
    Ok(Operator::new(Scheme::Fitting, matrix, status).with_non_manifold(topology, false))
}

/// Δᶠ fitted on the two-ring (see the module docs for the parameterisation).
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn fitting_two_ring(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    let (matrix, status) = assemble_rows(n, n, 1, |i, row| {
        fitting_two_ring_row(mesh, topology, i, row)
    })?;
    Ok(Operator::new(Scheme::Fitting2Ring, matrix, status).with_non_manifold(topology, true))
}

/// Principal curvatures of the quadratic fit at a vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalCurvatures {
    /// The larger principal curvature.
    pub k1: f64,
    /// The smaller principal curvature.
    pub k2: f64,
    /// Unit principal direction of `k1` (tangent to the fit).
    pub d1: [f64; 3],
    /// Unit principal direction of `k2`: `normal × d1`.
    pub d2: [f64; 3],
    /// Unit normal of the fit, `t₁ × t₂` normalised (outward for an outward-oriented mesh).
    pub normal: [f64; 3],
    /// How the fit was obtained; when invalid, every other field is zero.
    pub status: VertexStatus,
}

/// Principal curvatures, directions and normal of the quadratic fit at every vertex — the second
/// fundamental form of the surface Δᶠ differentiates. Sign: positive on a sphere with outward
/// normals (`k1 + k2 = −⟨Δᶠx, normal⟩`, the crate's `κ₁ + κ₂`).
///
/// Valence ≥ 5: the one-ring fit of [`fitting`] (statuses `Valid` or `MinimumNorm`). Valence 3–4:
/// the reduced basis cannot express unequal curvatures, so the two-ring fit of [`fitting_two_ring`]
/// is used when the two-ring is complete, else the reduced one-ring fit (`ReducedBasis`).
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn principal_curvatures(
    mesh: &TriMesh,
    topology: &Topology,
) -> Result<Vec<PrincipalCurvatures>> {
    use rayon::prelude::*;
    crate::operator::check_topology(mesh, topology)?;
    Ok((0..mesh.vertex_count())
        .into_par_iter()
        .map(|i| {
            SAMPLES.with(|cell| {
                let samples = &mut cell.borrow_mut();
                let mut fit = fit_at(mesh, topology, i, samples, Reach::OneRing);
                if topology.valence(i) <= 4 {
                    if let Ok(f2) = fit_at(mesh, topology, i, samples, Reach::TwoRing) {
                        fit = Ok(f2);
                    }
                }
                match fit {
                    Ok(f) => {
                        let mut pc = f.geometry.principal();
                        pc.status = f.status();
                        let finite = [pc.k1, pc.k2]
                            .iter()
                            .chain(pc.d1.iter())
                            .chain(pc.normal.iter())
                            .all(|v| v.is_finite());
                        if finite {
                            pc
                        } else {
                            invalid_curvatures(VertexStatus::Degenerate)
                        }
                    }
                    Err(s) => invalid_curvatures(s),
                }
            })
        })
        .collect())
}

/// The curvatures of a vertex without a usable fit: all zero, with its `status`.
pub(crate) fn invalid_curvatures(status: VertexStatus) -> PrincipalCurvatures {
    PrincipalCurvatures {
        k1: 0.0,
        k2: 0.0,
        d1: [0.0; 3],
        d2: [0.0; 3],
        normal: [0.0; 3],
        status,
    }
}
