//! `auto`: per vertex, a row from an operator whose convergence theorem's conditions hold there
//! (the paper's Section 4.3 advice, applied vertex by vertex).
//!
//! The theorems' conditions are on a parameter domain the mesh does not carry; they are tested on the
//! mesh through their first-order image. For a smooth parameterisation, a parameter-domain identity
//! `Σ c_k q_k = 0` (with `Σ c_k = 0`) gives `Σ c_k p_k = O(h²)`, and the `O(h²)` part of a smooth
//! surface is dominated by its curvature, i.e. normal to the surface; a violated identity shows up
//! first-order and tangentially. So a defect `d` passes when its component tangent to the fan's
//! area-weighted normal is at most [`AUTO_TOLERANCE`] `= 0.05` times the mean one-ring edge length
//! (and `‖d‖` itself at most half of it, which rules out creases).
//!
//! In order:
//! 1. **Δ⁴** ([`VertexStatus::AutoMeyer`]): valence 6 and Theorem 2.1's `q_j = q_{j−} + q_{j₊} − q_i`,
//!    tested as `d_j = p_j + p_i − p_{j−} − p_{j₊}` for every neighbour.
//! 2. **Δᴬ** ([`VertexStatus::AutoAveragedGradient`]): Corollary 3.1 needs `O(h²)` gradients at every
//!    neighbour, which Theorem 4.1 gives under (4.4); so `i` and each neighbour must be interior with
//!    even valence `2m` and `d_k = p_{k+m} + p_k − 2p_i` passing for `k = 1 … m`.
//! 3. **Δᶠ** on the one-ring ([`VertexStatus::AutoFitting`]) at valence ≥ 5. When its normal equations
//!    are singular, the two-ring fit if valid ([`VertexStatus::AutoFitting2Ring`]), else the
//!    minimum-norm row ([`VertexStatus::MinimumNorm`]).
//! 4. **Δᶠ on the two-ring** ([`VertexStatus::AutoFitting2Ring`]) at valence 3 and 4, where the
//!    one-ring fit does not converge. Without a complete two-ring no convergent choice is left:
//!    [`VertexStatus::NearBoundary`], zero row.
//!
//! Boundary, isolated and degenerate vertices keep those statuses and zero rows. Convention: the
//! crate's (Δ = div ∇, `Δx = −(κ₁+κ₂) n`). Cost: O(N): the tests are O(valence) (O(two-ring) for
//! Δᴬ); Δ⁴ and ∇ᴬ are assembled once if any vertex needs them and their rows are copied or composed;
//! fitting rows are computed only where chosen.

use rayon::prelude::*;

use crate::error::Result;
use crate::geometry::{add, cross, dot, norm, scale, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::fitting::{fitting_row, fitting_two_ring_row};
use crate::operator::gradient::averaged_gradient;
use crate::operator::indirect::divergence_row;
use crate::operator::meyer::meyer;
use crate::operator::{assemble_rows, one_ring_status, Operator, Scheme, VertexStatus};

/// Largest tangential defect, relative to the mean one-ring edge length, for which `auto` treats a
/// parameter-domain condition (Theorem 2.1's, or the symmetry (4.4)) as holding.
pub const AUTO_TOLERANCE: f64 = 0.05;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Choice {
    Meyer,
    Averaged,
    Fitting,
    Fitting2,
    None(VertexStatus),
}

/// The `auto` scheme (see the module docs for the rules).
///
/// # Errors
/// [`crate::Error::LengthMismatch`] when `topology` belongs to another mesh.
pub fn auto(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    let symmetric: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|i| one_ring_status(mesh, topology, i).is_none() && is_symmetric(mesh, topology, i))
        .collect();
    let choice: Vec<Choice> = (0..n)
        .into_par_iter()
        .map(|i| {
            if let Some(s) = one_ring_status(mesh, topology, i) {
                return Choice::None(s);
            }
            let ring = topology.one_ring(i);
            if meets_theorem_2_1(mesh, topology, i) {
                Choice::Meyer
            } else if symmetric[i] && ring.iter().all(|&j| symmetric[j as usize]) {
                Choice::Averaged
            } else if ring.len() >= 5 {
                Choice::Fitting
            } else {
                Choice::Fitting2
            }
        })
        .collect();
    let meyer_op = if choice.contains(&Choice::Meyer) {
        Some(meyer(mesh, topology)?)
    } else {
        None
    };
    let grad = if choice.contains(&Choice::Averaged) {
        Some(averaged_gradient(mesh, topology)?)
    } else {
        None
    };
    let (matrix, status) = assemble_rows(n, n, 1, |i, row| match choice[i] {
        Choice::None(s) => s,
        Choice::Meyer => {
            let op = meyer_op.as_ref().expect("assembled when chosen");
            let (cols, vals) = op.matrix().row(i);
            for (&c, &v) in cols.iter().zip(vals) {
                row.push(c, v);
            }
            if op.status()[i].is_valid() {
                VertexStatus::AutoMeyer
            } else {
                op.status()[i]
            }
        }
        Choice::Averaged => {
            let grad = grad.as_ref().expect("assembled when chosen");
            match divergence_row(mesh, topology, grad, i, row) {
                s if s.is_valid() => VertexStatus::AutoAveragedGradient,
                s => s,
            }
        }
        Choice::Fitting => match fitting_row(mesh, topology, i, row) {
            VertexStatus::Valid => VertexStatus::AutoFitting,
            VertexStatus::MinimumNorm => {
                // Rare: rebuild the row from the two-ring fit, or from the one-ring again.
                row.clear();
                if fitting_two_ring_row(mesh, topology, i, row) == VertexStatus::Valid {
                    VertexStatus::AutoFitting2Ring
                } else {
                    row.clear();
                    fitting_row(mesh, topology, i, row)
                }
            }
            s => s,
        },
        Choice::Fitting2 => match fitting_two_ring_row(mesh, topology, i, row) {
            VertexStatus::Valid => VertexStatus::AutoFitting2Ring,
            s => s,
        },
    });
    Ok(Operator::new(Scheme::Auto, matrix, status))
}

/// The fan's unit area-weighted normal and mean edge length.
fn frame(mesh: &TriMesh, topology: &Topology, i: usize) -> ([f64; 3], f64) {
    let pos = mesh.positions();
    let ring = topology.one_ring(i);
    let m = ring.len();
    let p = pos[i];
    let at = |k: usize| pos[ring[k % m] as usize];
    let mut nn = [0.0; 3];
    let mut len = 0.0;
    for k in 0..m {
        nn = add(nn, cross(sub(at(k), p), sub(at(k + 1), p)));
        len += norm(sub(at(k), p));
    }
    (scale(nn, 1.0 / norm(nn)), len / m as f64)
}

/// Whether defect `d` passes the test of the module docs.
#[inline]
fn passes(d: [f64; 3], normal: [f64; 3], h: f64) -> bool {
    let tangential = sub(d, scale(normal, dot(d, normal)));
    norm(tangential) <= AUTO_TOLERANCE * h && norm(d) <= 0.5 * h
}

fn meets_theorem_2_1(mesh: &TriMesh, topology: &Topology, i: usize) -> bool {
    let pos = mesh.positions();
    let ring = topology.one_ring(i);
    let m = ring.len();
    if m != 6 {
        return false;
    }
    let (normal, h) = frame(mesh, topology, i);
    let at = |k: usize| pos[ring[k % m] as usize];
    let defect = |k: usize| sub(add(at(k), pos[i]), add(at(k + m - 1), at(k + 1)));
    // On a smooth three-directional parameterisation the defects of opposite neighbours share their
    // O(h²) part (it is even in the stencil) and differ at O(h³); a first-order violation makes them
    // differ at O(h). Comparing the pair is therefore sharp at any mesh size, where the size of a
    // single defect relative to the edge is O(h) on a curved, stretched parameterisation and would make
    // the choice flip with refinement.
    (0..3).all(|k| {
        let (a, b) = (defect(k), defect(k + 3));
        norm(sub(a, b)) <= AUTO_TOLERANCE * h
            && loosely_second_order(a, normal, h)
            && loosely_second_order(b, normal, h)
    })
}

/// A defect too large to be a second-order term on any reasonably resolved surface: a crease or a
/// first-order violation of the stencil.
#[inline]
fn loosely_second_order(d: [f64; 3], normal: [f64; 3], h: f64) -> bool {
    let tangential = sub(d, scale(normal, dot(d, normal)));
    norm(tangential) <= 5.0 * AUTO_TOLERANCE * h && norm(d) <= 0.5 * h
}

/// Even valence with the symmetry (4.4) at interior vertex `i`.
///
/// Under (4.4) on a smooth parameterisation, `d_k = p_{k+m} + p_k − 2p_i = Q(a_k, a_k) + O(h⁴)` for
/// one vector-valued quadratic form `Q` and the half-chords `a_k ≈ (p_k − p_{k+m})/2`; a violated
/// symmetry adds a first-order term that no such `Q` explains. With `m ≥ 4` chords `Q` is
/// over-determined, so the least-squares residual is sharp at every mesh size. With `m = 3`
/// (valence 6) it is not, and the defects themselves are tested.
fn is_symmetric(mesh: &TriMesh, topology: &Topology, i: usize) -> bool {
    let pos = mesh.positions();
    let ring = topology.one_ring(i);
    let m = ring.len();
    if m % 2 != 0 || m < 4 {
        return false;
    }
    let (normal, h) = frame(mesh, topology, i);
    let half = m / 2;
    let defect = |k: usize| {
        sub(
            add(pos[ring[k] as usize], pos[ring[k + half] as usize]),
            scale(pos[i], 2.0),
        )
    };
    if half < 4 {
        return (0..half).all(|k| passes(defect(k), normal, h));
    }
    if !(0..half).all(|k| loosely_second_order(defect(k), normal, h)) {
        return false;
    }
    // Tangent frame for the chords' coordinates.
    let seed = if normal[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t1 = {
        let t = sub(seed, scale(normal, dot(seed, normal)));
        scale(t, 1.0 / norm(t))
    };
    let t2 = cross(normal, t1);
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atd = nalgebra::Matrix3::<f64>::zeros();
    let mut rows = Vec::with_capacity(half);
    for k in 0..half {
        let chord = scale(
            sub(pos[ring[k] as usize], pos[ring[k + half] as usize]),
            0.5 / h,
        );
        let (u, v) = (dot(chord, t1), dot(chord, t2));
        let basis = nalgebra::Vector3::new(u * u, 2.0 * u * v, v * v);
        let d = nalgebra::Vector3::from(scale(defect(k), 1.0 / h));
        ata += basis * basis.transpose();
        atd += basis * d.transpose();
        rows.push((basis, d));
    }
    let Some(inverse) = ata.try_inverse() else {
        return false;
    };
    let q = inverse * atd;
    rows.iter()
        .all(|(basis, d)| (q.transpose() * basis - d).norm() <= AUTO_TOLERANCE)
}
