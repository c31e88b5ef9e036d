//! `auto`: per vertex, a row from an operator whose convergence theorem's conditions hold there
//! (the paper's Section 4.3 advice, applied vertex by vertex).
//!
//! The theorems' conditions are on a parameter domain the mesh does not carry; they are tested on the
//! mesh through their image. For a smooth parameterisation, a parameter-domain identity
//! `Σ c_k q_k = 0` (with `Σ c_k = 0`) gives a defect `Σ c_k p_k = O(h²)`, where a violated identity
//! gives `O(h)`. On a curved, stretched surface an `O(h²)` defect can still be large next to the
//! edge length `h` (on a steep graph it is mostly tangential), so a defect is never judged by its own
//! size: each test compares defects that share their `O(h²)` part, which makes its answer the same
//! at every mesh size. Tolerances are [`AUTO_TOLERANCE`] `= 0.05` times the mean one-ring edge length;
//! a defect over half of it rules a vertex out (a crease, or a surface not resolved at all).
//!
//! In order:
//! 1. **Δ⁴** ([`VertexStatus::AutoMeyer`]): valence 6 and Theorem 2.1's `q_j = q_{j−} + q_{j₊} − q_i`,
//!    tested through `d_j = p_j + p_i − p_{j−} − p_{j₊}`: opposite neighbours' defects must agree.
//! 2. **Δᴬ** ([`VertexStatus::AutoAveragedGradient`]): Corollary 3.1 needs `O(h²)` gradients at every
//!    neighbour, which Theorem 4.1 gives under (4.4); so `i` and each neighbour must be interior with
//!    even valence `2m` and the defects `d_k = p_{k+m} + p_k − 2p_i` must be explained by one
//!    quadratic form in the chords: the fan's own at valence ≥ 8, one varying linearly over the
//!    two-ring at valence 4 and 6.
//! 3. **Δᶠ** on the one-ring ([`VertexStatus::AutoFitting`]) at valence ≥ 5. When its normal equations
//!    are singular, the two-ring fit if valid ([`VertexStatus::AutoFitting2Ring`]), else the
//!    minimum-norm row ([`VertexStatus::MinimumNorm`]).
//! 4. **Δᶠ on the two-ring** ([`VertexStatus::AutoFitting2Ring`]) at valence 3 and 4, where the
//!    one-ring fit does not converge. Without a complete two-ring no convergent choice is left:
//!    [`VertexStatus::NearBoundary`], zero row.
//!
//! Where the two-ring ball has more than [`crate::operator::MAX_TWO_RING_SUPPORT`] vertices (next
//! to a vertex of very high valence) the two-ring rows are not used: Δᴬ is not chosen, and the
//! one-ring fit takes the place of the two-ring one (at valence 3 and 4 its reduced basis,
//! [`VertexStatus::ReducedBasis`]).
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
use crate::operator::support::support_too_large;
use crate::operator::{
    assemble_rows, fan_normal_and_mean_edge, one_ring_status, Operator, Scheme, VertexStatus,
};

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
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn auto(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    let symmetric: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|i| one_ring_status(mesh, topology, i).is_none() && is_symmetric(mesh, topology, i))
        .collect();
    let choice: Vec<Choice> = (0..n)
        .into_par_iter()
        .map(|i| choose(mesh, topology, &symmetric, i))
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
            // A two-ring that reaches a non-manifold vertex: the one-ring fit is still usable.
            VertexStatus::NearBoundary
                if topology
                    .one_ring(i)
                    .iter()
                    .any(|&j| topology.is_non_manifold(j as usize)) =>
            {
                row.clear();
                match fitting_row(mesh, topology, i, row) {
                    VertexStatus::Valid => VertexStatus::AutoFitting,
                    s => s,
                }
            }
            s => s,
        },
    })?;
    Ok(Operator::new(Scheme::Auto, matrix, status))
}

/// The scheme `auto` uses at vertex `i` (`symmetric`: where the one-ring has the symmetry (4.4)).
fn choose(mesh: &TriMesh, topology: &Topology, symmetric: &[bool], i: usize) -> Choice {
    match one_ring_status(mesh, topology, i) {
        // No theorem holds at a non-manifold vertex; Δ⁴'s natural row is the one row there.
        Some(VertexStatus::NonManifold) => return Choice::Meyer,
        Some(s) => return Choice::None(s),
        None => {}
    }
    let ring = topology.one_ring(i);
    if meets_theorem_2_1(mesh, topology, i) {
        Choice::Meyer
    } else if symmetric[i]
        && ring.iter().all(|&j| symmetric[j as usize])
        && !support_too_large(topology, i)
    {
        Choice::Averaged
    } else if ring.len() >= 5 || support_too_large(topology, i) {
        Choice::Fitting
    } else {
        Choice::Fitting2
    }
}

/// The fan's unit area-weighted normal and mean edge length.
fn frame(mesh: &TriMesh, topology: &Topology, i: usize) -> ([f64; 3], f64) {
    let (nn, len) = fan_normal_and_mean_edge(mesh, topology, i);
    (scale(nn, 1.0 / norm(nn)), len)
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
/// symmetry adds a first-order term that no such `Q` explains. `Q` has three coefficients, so with
/// `m ≥ 4` chords it is over-determined and the least-squares residual (relative to the edge length:
/// at most `O(h²)` against `O(1)`) separates the two at every mesh size.
///
/// At valence 4 and 6 (`m` = 2, 3) the fan alone cannot: its defects are `O(h²)` whether or not it is
/// symmetric. So the chords of its even-valence neighbours join the fit, with `Q` varying linearly
/// over the two-ring (it is the surface's second derivative), which keeps a symmetric two-ring's
/// residual `O(h²)` and leaves a violation at `i`, whose chords are centred where the variation
/// vanishes, at `O(1)`.
fn is_symmetric(mesh: &TriMesh, topology: &Topology, i: usize) -> bool {
    let ring = topology.one_ring(i);
    let m = ring.len();
    // Only Δᴬ uses the answer, and it has no row where the support is too large; the chords of a
    // neighbour of very high valence would also make this test quadratic in that valence.
    if m % 2 != 0 || m < 4 || support_too_large(topology, i) {
        return false;
    }
    let (normal, h) = frame(mesh, topology, i);
    let mut fit = ChordFit::new(mesh.positions()[i], normal, h);
    if !fit.add_fan(mesh, topology, i) {
        return false;
    }
    if m >= 8 {
        return fit.explains_all::<3>();
    }
    for &j in ring {
        let j = j as usize;
        let v = topology.valence(j);
        // Only a closed fan of even valence has chords; other neighbours add none.
        if v % 2 == 0 && v >= 4 && !topology.is_boundary(j) && !fit.add_fan(mesh, topology, j) {
            return false;
        }
    }
    fit.explains_all::<9>()
}

/// A least-squares fit of `d = Q_x(u, v)` over chords in the tangent frame of one vertex `p`, in
/// units of its mean edge length `h`: each half-chord's tangent coordinates `(u, v)`, its centre `x`
/// (the fan's centre vertex) relative to `p`, and its defect, all over `h`.
struct ChordFit {
    p: [f64; 3],
    normal: [f64; 3],
    t1: [f64; 3],
    t2: [f64; 3],
    h: f64,
    /// `(u², 2uv, v²)`, the centre's tangent coordinates and the defect.
    rows: Vec<([f64; 3], [f64; 2], [f64; 3])>,
}

impl ChordFit {
    fn new(p: [f64; 3], normal: [f64; 3], h: f64) -> Self {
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
        Self {
            p,
            normal,
            t1,
            t2,
            h,
            rows: Vec::with_capacity(24),
        }
    }

    /// Adds the chords of `j`'s fan (even valence); `false` when a defect is too large to be a
    /// second-order term at all.
    fn add_fan(&mut self, mesh: &TriMesh, topology: &Topology, j: usize) -> bool {
        let pos = mesh.positions();
        let ring = topology.one_ring(j);
        let half = ring.len() / 2;
        let at = scale(sub(pos[j], self.p), 1.0 / self.h);
        let centre = [dot(at, self.t1), dot(at, self.t2)];
        for k in 0..half {
            let (a, b) = (pos[ring[k] as usize], pos[ring[k + half] as usize]);
            let defect = sub(add(a, b), scale(pos[j], 2.0));
            if !loosely_second_order(defect, self.normal, self.h) {
                return false;
            }
            let chord = scale(sub(a, b), 0.5 / self.h);
            let (u, v) = (dot(chord, self.t1), dot(chord, self.t2));
            self.rows.push((
                [u * u, 2.0 * u * v, v * v],
                centre,
                scale(defect, 1.0 / self.h),
            ));
        }
        true
    }

    /// Whether one `Q` explains every chord to [`AUTO_TOLERANCE`], with more chords than the model
    /// has coefficients: `Q` alone (`K = 3`), or `Q` varying linearly with the centre (`K = 9`;
    /// too few chords for it fall back to `Q` alone).
    fn explains_all<const K: usize>(&self) -> bool {
        let model = |(basis, centre, _): &([f64; 3], [f64; 2], [f64; 3])| {
            let mut row = nalgebra::SVector::<f64, K>::zeros();
            for (k, b) in basis.iter().enumerate() {
                row[k] = *b;
                if K == 9 {
                    row[3 + k] = b * centre[0];
                    row[6 + k] = b * centre[1];
                }
            }
            row
        };
        if self.rows.len() <= K {
            return K == 9 && self.explains_all::<3>();
        }
        let mut ata = nalgebra::SMatrix::<f64, K, K>::zeros();
        let mut atd = nalgebra::SMatrix::<f64, K, 3>::zeros();
        for r in &self.rows {
            let x = model(r);
            ata += x * x.transpose();
            atd += x * nalgebra::RowVector3::from(r.2);
        }
        let Some(inverse) = ata.try_inverse() else {
            return K == 9 && self.explains_all::<3>();
        };
        let q = inverse * atd;
        self.rows.iter().all(|r| {
            (q.transpose() * model(r) - nalgebra::Vector3::from(r.2)).norm() <= AUTO_TOLERANCE
        })
    }
}
