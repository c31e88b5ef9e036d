//! One time step of each flow: the explicit updates, the two semi-implicit systems, the volume
//! correction and the position checks of the divergence guard. Conventions: see [`super`].

use super::measure::{self, vertex_areas};
use super::solver::SparseSolver;
use super::{Flow, FlowOptions, Stepping};
use crate::error::{Error, Result};
use crate::geometry::{add, dot, norm, scale, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::{Operator, TwoRingPattern};

/// Everything a step needs from the current surface.
pub(crate) struct State {
    pub op: Operator,
    /// `(Lx)_i`.
    pub dx: Vec<[f64; 3]>,
    /// Unit area-weighted vertex normals.
    pub normals: Vec<[f64; 3]>,
    /// `H_i = −½⟨(Lx)_i, n_i⟩`, 0 at invalid rows and prescribed vertices.
    pub h: Vec<f64>,
    /// Gaussian curvature (Willmore flow only, else empty).
    pub gauss: Vec<f64>,
    /// The speed factor `a_i` (1 unless adaptive).
    pub speed: Vec<f64>,
    /// The flow's energy.
    pub energy: f64,
}

impl State {
    /// The state on `mesh`; `stepping` when it is for a step (with the stiffness/mass pair the
    /// step solves with), not only for a bound.
    pub fn new(
        mesh: &TriMesh,
        topology: &Topology,
        options: &FlowOptions,
        h_zero: Option<&[bool]>,
        pattern: Option<&TwoRingPattern>,
        stepping: bool,
    ) -> Result<Self> {
        // Only the semi-implicit second-order step solves with (C, M).
        let with_pair = stepping
            && options.stepping == Stepping::SemiImplicit
            && !options.flow.is_fourth_order();
        let op = super::operator_for(mesh, topology, options.scheme, pattern, with_pair)?;
        let pos = mesh.positions();
        let dx = op.apply_vec3(pos)?;
        let normals = measure::unit_normals(mesh);
        let mut h = measure::normal_mean_curvature(&dx, &normals, &op);
        if let Some(z) = h_zero {
            for (hi, &zi) in h.iter_mut().zip(z) {
                if zi {
                    *hi = 0.0;
                }
            }
        }
        let areas = vertex_areas(pos, mesh.faces());
        let gauss = if options.flow == Flow::Willmore {
            let (k, valid) = crate::curvature::gaussian_curvature(mesh, topology)?;
            k.into_iter()
                .zip(valid)
                .map(|(k, v)| if v { k } else { 0.0 })
                .collect()
        } else {
            Vec::new()
        };
        let speed = if options.adaptive {
            let used: Vec<f64> = areas.iter().copied().filter(|&a| a > 0.0).collect();
            let mean = used.iter().sum::<f64>() / used.len().max(1) as f64;
            areas
                .iter()
                .map(|&a| if mean > 0.0 { a / mean } else { 1.0 })
                .collect()
        } else {
            vec![1.0; pos.len()]
        };
        let energy = if options.flow == Flow::Willmore {
            measure::willmore_energy(&h, &areas, &op)
        } else {
            measure::area(pos, mesh.faces())
        };
        Ok(Self {
            op,
            dx,
            normals,
            h,
            gauss,
            speed,
            energy,
        })
    }

    /// The explicit lower-order normal speed `g` (Willmore: `2H(H² − K)`).
    fn lower_order(&self, flow: Flow, i: usize) -> f64 {
        if flow == Flow::Willmore {
            let h = self.h[i];
            2.0 * h * (h * h - self.gauss[i])
        } else {
            0.0
        }
    }
}

/// Gershgorin row bound `|L_ii| + Σ_j |L_ij|` of row `i`.
fn gershgorin(op: &Operator, i: usize) -> f64 {
    op.matrix().row(i).1.iter().map(|v| v.abs()).sum()
}

/// Vertices that move this step: not held, with a valid row.
fn moving_mask(state: &State, held: &[bool]) -> Vec<bool> {
    held.iter()
        .enumerate()
        .map(|(i, &h)| !h && state.op.is_valid(i))
        .collect()
}

/// The explicit stability bound (module docs of [`super`]).
pub(crate) fn explicit_bound(
    state: &State,
    options: &FlowOptions,
    held: &[bool],
    _h_zero: Option<&[bool]>,
) -> f64 {
    let moving = moving_mask(state, held);
    let n = moving.len();
    if options.flow.is_fourth_order() {
        let a_max = (0..n)
            .filter(|&i| moving[i])
            .map(|i| state.speed[i])
            .fold(0.0, f64::max);
        let rho = (0..n)
            .filter(|&i| state.op.is_valid(i))
            .map(|i| gershgorin(&state.op, i))
            .fold(0.0, f64::max);
        4.0 / (a_max * rho * rho)
    } else {
        let rho = (0..n)
            .filter(|&i| moving[i])
            .map(|i| state.speed[i] * gershgorin(&state.op, i))
            .fold(0.0, f64::max);
        2.0 / rho
    }
}

/// How the rows of the second-order system are scaled (see [`Engine::second_order`]).
#[derive(Clone, Copy)]
enum RowScale<'a> {
    /// By the lumped mass over the speed: the rows of `C`.
    Pair(&'a [f64]),
    /// Not at all: the rows of `L`.
    Operator,
}

/// Reusable solver and buffers across steps.
#[derive(Default)]
pub(crate) struct Engine {
    pub solver: SparseSolver,
    row_offsets: Vec<usize>,
    cols: Vec<usize>,
    values: Vec<f64>,
    rhs: Vec<f64>,
}

impl Engine {
    /// Computes the positions after step `k`, and which vertices were allowed to move.
    pub fn step(
        &mut self,
        mesh: &TriMesh,
        state: &State,
        options: &FlowOptions,
        held: &[bool],
        h_zero: Option<&[bool]>,
        k: usize,
    ) -> Result<(Vec<[f64; 3]>, Vec<bool>)> {
        let moving = moving_mask(state, held);
        let pos = mesh.positions();
        let next = match options.stepping {
            Stepping::Explicit => {
                let bound = explicit_bound(state, options, held, h_zero);
                if options.dt > bound {
                    return Err(Error::Diverged {
                        step: k,
                        reason: format!(
                            "explicit time step {:.3e} exceeds the stability bound {:.3e} of the operator",
                            options.dt, bound
                        ),
                        suggested_dt: 0.9 * bound,
                    });
                }
                explicit(state, options, pos, &moving)
            }
            Stepping::SemiImplicit if options.flow.is_fourth_order() => {
                self.fourth_order(state, options, pos, &moving, h_zero)?
            }
            Stepping::SemiImplicit => self.second_order(state, options, pos, &moving)?,
        };
        Ok((next, moving))
    }

    /// `(I − dt·A·L) x⁺ = x` over the moving vertices: with the operator's lumped pair
    /// `L = M⁻¹C`, the symmetric positive definite `(M A⁻¹ − dt C) x⁺ = M A⁻¹ x` by Cholesky,
    /// else by LU. The fixed vertices' terms go to the right-hand side.
    fn second_order(
        &mut self,
        state: &State,
        options: &FlowOptions,
        pos: &[[f64; 3]],
        moving: &[bool],
    ) -> Result<Vec<[f64; 3]>> {
        let n = pos.len();
        let (local, nf) = local_indices(moving);
        let mut next = pos.to_vec();
        if nf == 0 {
            return Ok(next);
        }
        let op = &state.op;
        let pair = op.stiffness().zip(op.mass().and_then(|m| m.diagonal()));
        // Row i is d_i·x⁺_i − dt·k_i·Σ_j V_ij x⁺_j = d_i·x_i: (V, d, k) = (C, M_ii/a_i, 1) with the
        // pair, (L, 1, a_i) without.
        let (matrix, row_scale) = match pair {
            Some((c, m)) => (c, RowScale::Pair(m)),
            None => (op.matrix(), RowScale::Operator),
        };
        let dt = options.dt;
        self.row_offsets.clear();
        self.cols.clear();
        self.values.clear();
        self.rhs.clear();
        self.rhs.resize(3 * nf, 0.0);
        self.row_offsets.push(0);
        for i in (0..n).filter(|&i| moving[i]) {
            let a = state.speed[i];
            let (d, k) = match row_scale {
                RowScale::Pair(m) => (m[i] / a, 1.0),
                RowScale::Operator => (1.0, a),
            };
            let li = local[i] as usize;
            let (cols, vals) = matrix.row(i);
            let mut diagonal_done = false;
            let mut b = scale(pos[i], d);
            for (&j, &v) in cols.iter().zip(vals) {
                let j = j as usize;
                if !diagonal_done && j >= i {
                    if j != i {
                        self.cols.push(li);
                        self.values.push(d);
                    }
                    diagonal_done = true;
                }
                if moving[j] {
                    let delta = if j == i { d } else { 0.0 };
                    self.cols.push(local[j] as usize);
                    self.values.push(delta - dt * k * v);
                } else {
                    b = add(b, scale(pos[j], dt * k * v));
                }
            }
            if !diagonal_done {
                self.cols.push(li);
                self.values.push(d);
            }
            self.row_offsets.push(self.cols.len());
            for (c, bc) in b.iter().enumerate() {
                self.rhs[c * nf + li] = *bc;
            }
        }
        self.solver.factorize(
            nf,
            &self.row_offsets,
            &self.cols,
            &self.values,
            pair.is_some(),
        )?;
        self.solver.solve_in_place(&mut self.rhs, 3)?;
        for i in (0..n).filter(|&i| moving[i]) {
            let li = local[i] as usize;
            next[i] = [self.rhs[li], self.rhs[nf + li], self.rhs[2 * nf + li]];
        }
        Ok(next)
    }

    /// The fourth-order splitting: unknowns `H` at the valid, unprescribed vertices in the support of
    /// the moving rows, and `Y = L H` at the moving vertices; `x⁺` eliminated.
    fn fourth_order(
        &mut self,
        state: &State,
        options: &FlowOptions,
        pos: &[[f64; 3]],
        moving: &[bool],
        h_zero: Option<&[bool]>,
    ) -> Result<Vec<[f64; 3]>> {
        let n = pos.len();
        let m = state.op.matrix();
        let dt = options.dt;
        let (flocal, nf) = local_indices(moving);
        let mut next = pos.to_vec();
        if nf == 0 {
            return Ok(next);
        }
        let mut in_s = vec![false; n];
        for i in (0..n).filter(|&i| moving[i]) {
            for &s in m.row(i).0 {
                let s = s as usize;
                in_s[s] = state.op.is_valid(s) && !h_zero.is_some_and(|z| z[s]);
            }
        }
        let (slocal, ns) = local_indices(&in_s);
        // b̂: the explicit part of the new positions.
        let bhat: Vec<[f64; 3]> = (0..n)
            .map(|j| {
                if moving[j] {
                    let g = state.lower_order(options.flow, j);
                    add(pos[j], scale(state.normals[j], dt * state.speed[j] * g))
                } else {
                    pos[j]
                }
            })
            .collect();
        self.row_offsets.clear();
        self.cols.clear();
        self.values.clear();
        self.rhs.clear();
        self.rhs.resize(ns + nf, 0.0);
        self.row_offsets.push(0);
        for s in (0..n).filter(|&s| in_s[s]) {
            let ns_ = state.normals[s];
            let (cols, vals) = m.row(s);
            self.cols.push(slocal[s] as usize);
            self.values.push(1.0);
            let mut lb = [0.0; 3];
            for (&j, &l) in cols.iter().zip(vals) {
                let j = j as usize;
                lb = add(lb, scale(bhat[j], l));
                if moving[j] {
                    self.cols.push(ns + flocal[j] as usize);
                    self.values
                        .push(0.5 * dt * dot(ns_, state.normals[j]) * state.speed[j] * l);
                }
            }
            self.rhs[slocal[s] as usize] = -0.5 * dot(ns_, lb);
            self.row_offsets.push(self.cols.len());
        }
        for i in (0..n).filter(|&i| moving[i]) {
            let (cols, vals) = m.row(i);
            for (&s, &l) in cols.iter().zip(vals) {
                let s = s as usize;
                if in_s[s] {
                    self.cols.push(slocal[s] as usize);
                    self.values.push(-l);
                }
            }
            self.cols.push(ns + flocal[i] as usize);
            self.values.push(1.0);
            self.row_offsets.push(self.cols.len());
        }
        self.solver
            .factorize(ns + nf, &self.row_offsets, &self.cols, &self.values, false)?;
        self.solver.solve_in_place(&mut self.rhs, 1)?;
        for i in (0..n).filter(|&i| moving[i]) {
            let y = self.rhs[ns + flocal[i] as usize];
            next[i] = add(bhat[i], scale(state.normals[i], dt * state.speed[i] * y));
        }
        Ok(next)
    }
}

/// Forward Euler.
fn explicit(
    state: &State,
    options: &FlowOptions,
    pos: &[[f64; 3]],
    moving: &[bool],
) -> Vec<[f64; 3]> {
    let dt = options.dt;
    let mut next = pos.to_vec();
    if options.flow.is_fourth_order() {
        let y = state
            .op
            .apply(&state.h)
            .expect("H has one value per vertex");
        for i in (0..pos.len()).filter(|&i| moving[i]) {
            let v = y[i] + state.lower_order(options.flow, i);
            next[i] = add(pos[i], scale(state.normals[i], dt * state.speed[i] * v));
        }
    } else {
        for i in (0..pos.len()).filter(|&i| moving[i]) {
            next[i] = add(pos[i], scale(state.dx[i], dt * state.speed[i]));
        }
    }
    next
}

/// Consecutive local indices of the flagged vertices (`u32::MAX` elsewhere) and their count.
fn local_indices(mask: &[bool]) -> (Vec<u32>, usize) {
    let mut count = 0usize;
    let local = mask
        .iter()
        .map(|&m| {
            if m {
                count += 1;
                (count - 1) as u32
            } else {
                u32::MAX
            }
        })
        .collect();
    (local, count)
}

/// A uniform normal offset of the moving vertices bringing the volume to `target` (Newton on the
/// exact discrete volume, three iterations).
pub(crate) fn restore_volume(
    next: &mut [[f64; 3]],
    faces: &[[u32; 3]],
    moving: &[bool],
    target: f64,
) {
    let mut grad = vec![[0.0; 3]; next.len()];
    for _ in 0..3 {
        measure::volume_gradient(next, faces, &mut grad);
        let denom: f64 = (0..next.len())
            .filter(|&i| moving[i])
            .map(|i| norm(grad[i]))
            .sum();
        if denom <= 0.0 || denom.is_nan() {
            return;
        }
        let c = (target - measure::volume(next, faces)) / denom;
        for i in (0..next.len()).filter(|&i| moving[i]) {
            let l = norm(grad[i]);
            if l > 0.0 {
                next[i] = add(next[i], scale(grad[i], c / l));
            }
        }
    }
}

/// The local test of the divergence guard: a step may move a vertex away from the mean motion of
/// its neighbours by at most this many times its mean edge length. A smoothing step moves
/// neighbours alike (a noisy vertex by a fraction of an edge); a spike growing from one vertex
/// does not.
pub const LOCAL_JUMP: f64 = 2.0;

/// The local test of the divergence guard ([`LOCAL_JUMP`]) on a topology.
pub(crate) struct LocalLengths<'a> {
    topology: &'a Topology,
}

impl<'a> LocalLengths<'a> {
    pub fn new(topology: &'a Topology) -> Self {
        Self { topology }
    }

    /// The first vertex that moved from `old` to `new` away from its neighbours' mean motion by
    /// more than [`LOCAL_JUMP`] times its mean edge length (at `old`), as a reason.
    pub fn check_local(&self, old: &[[f64; 3]], new: &[[f64; 3]]) -> Option<String> {
        use rayon::prelude::*;
        let t = self.topology;
        let ratio = |i: usize| {
            let ring = t.one_ring(i);
            if ring.is_empty() {
                return 0.0;
            }
            let motion = |j: usize| sub(new[j], old[j]);
            let (mut mean, mut h) = ([0.0; 3], 0.0);
            for &j in ring {
                mean = add(mean, motion(j as usize));
                h += norm(sub(old[j as usize], old[i]));
            }
            let k = 1.0 / ring.len() as f64;
            let away = norm(sub(motion(i), scale(mean, k)));
            if away == 0.0 {
                0.0
            } else {
                away / (h * k)
            }
        };
        let worst = (0..old.len())
            .into_par_iter()
            .map(|i| (ratio(i), i))
            .filter(|&(r, _)| r > LOCAL_JUMP)
            .min_by_key(|&(_, i)| i)?;
        Some(format!(
            "vertex {} moved {:.3} times its mean edge length away from its neighbours' motion \
             (a spike; the limit is {LOCAL_JUMP})",
            worst.1, worst.0
        ))
    }
}

/// The position checks of the divergence guard: finite, and no jump larger than half the diagonal.
pub(crate) fn check_positions(old: &[[f64; 3]], new: &[[f64; 3]], diagonal: f64) -> Option<String> {
    for (i, (p, q)) in old.iter().zip(new).enumerate() {
        if !q.iter().all(|c| c.is_finite()) {
            return Some(format!("vertex {i} got a non-finite position"));
        }
        let d = norm(sub(*q, *p));
        if d > 0.5 * diagonal {
            return Some(format!(
                "vertex {i} moved by {d:.3e}, more than half the bounding-box diagonal"
            ));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn the_local_guard_catches_one_vertex_leaving_its_neighbours() {
        let mesh = shapes::icosphere(1.0, 3);
        let topology = Topology::new(&mesh).unwrap();
        let lengths = LocalLengths::new(&topology);
        let old = mesh.positions().to_vec();
        let ring = topology.one_ring(7);
        let h = ring
            .iter()
            .map(|&j| norm(sub(old[j as usize], old[7])))
            .sum::<f64>()
            / ring.len() as f64;
        // A rigid motion, a shrinking by a tenth and noise of a third of an edge pass.
        let moved: Vec<[f64; 3]> = old
            .iter()
            .map(|&p| add(scale(p, 0.9), [5.0, 0.0, -3.0]))
            .collect();
        assert_eq!(lengths.check_local(&old, &moved), None);
        let noisy: Vec<[f64; 3]> = old
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                add(
                    p,
                    scale([1.0, 0.5, -0.25], h / 3.0 * ((i % 3) as f64 - 1.0)),
                )
            })
            .collect();
        assert_eq!(lengths.check_local(&old, &noisy), None);
        // One vertex pulled out by three edge lengths: a spike, named.
        let mut spike = old.clone();
        spike[7] = add(spike[7], scale(old[7], 3.0 * h));
        let reason = lengths.check_local(&old, &spike).expect("caught");
        assert!(reason.contains("vertex 7"), "{reason}");
        // The global test alone misses it: far less than half the diagonal.
        assert_eq!(check_positions(&old, &spike, 2.0 * 3f64.sqrt()), None);
    }
}
