//! Geometric flows of the paper's Section 6: mean curvature flow, averaged (volume-preserving) mean
//! curvature flow, surface diffusion and Willmore flow, with any of the crate's discrete Δ.
//!
//! # Conventions (the one place for them)
//! The crate's: `L ≈ Δ = div ∇`, `Δx = −(κ₁+κ₂) n = −2H n` for the outward unit normal `n`,
//! `H = (κ₁+κ₂)/2 > 0` on a sphere. `K = κ₁κ₂` (angle defect over the mixed area). The flows, as
//! velocities of the vertices:
//!
//! | flow | CLI | velocity `∂x/∂t` | on a sphere of radius `r` |
//! |---|---|---|---|
//! | mean curvature | `mcf` | `a·Δx = −2aH n` | shrinks: `r(t)² = r₀² − 4t` |
//! | averaged mean curvature | `amcf` | `a·Δx + c n`, `c` keeping the volume | stays |
//! | surface diffusion | `sdf` | `a·(Δ_M H) n` | stays |
//! | Willmore | `willmore` | `a·(Δ_M H + 2H(H² − K)) n` | stays |
//!
//! `a(x) = A_i/Ā` (the paper's adaptive speed: barycentric vertex area over its mean) when
//! [`FlowOptions::adaptive`] is set, else 1. In the paper's words the last two are "normal velocity
//! `−Δ_M H`" and "`−(Δ_M H + 2H(H²−K))`" along the mean curvature normal `−n` (inward on convex
//! parts). The paper writes the smoothing flow as `∂x/∂t = −a(x)Δ_M x` with the opposite sign of
//! Δ; both shrink spheres. Mean curvature flow moves along the full `Δx` (which has a small
//! tangential part on irregular meshes); the fourth-order flows move along vertex normals only.
//! `H_i = −½⟨(Lx)_i, n_i⟩` with the area-weighted vertex normal; `Δ_M H` is `L` applied to it.
//!
//! # Time stepping
//! - [`Stepping::Explicit`]: forward Euler. Before each step the stability bound is estimated from
//!   the operator by Gershgorin's theorem, `ρ = maxᵢ aᵢ(|Lᵢᵢ| + Σⱼ|Lᵢⱼ|)`: `dt ≤ 2/ρ` for the
//!   second-order flows, `dt ≤ 4/ρ²` for the fourth-order ones (their operator is `≈ ½aL²`).
//!   The bound is conservative by up to about 2 (4 for fourth order) on regular meshes.
//! - [`Stepping::SemiImplicit`]: the operator (and the normals) are assembled on the current surface,
//!   the new positions solved implicitly, as in Desbrun et al.'s implicit fairing. Second order:
//!   `(I − dt·A·L) x⁺ = x`. When the scheme has a stiffness/mass pair `L = M⁻¹C` with a lumped
//!   `M` (the cotangent family `umbrella-cot`, `polthier`, `desbrun`, `meyer`; the other umbrellas,
//!   `C` their unnormalised weights and `M` the weight sums; `robust`, `intrinsic-delaunay`), the
//!   step takes `C` and `M` from the operator ([`Operator::stiffness`], [`Operator::mass`]) and
//!   solves the symmetric positive definite `(M A⁻¹ − dt C) x⁺ = M A⁻¹ x` over the moving
//!   vertices (the fixed ones' terms on the right), exactly symmetric by construction, by sparse
//!   Cholesky (ordered by nested dissection above 20 000 unknowns, by minimum degree below;
//!   supernodal on large systems). Only this step assembles the pair; explicit steps and the
//!   fourth-order splitting use `L` alone. Other schemes (Δ², Xu's Δᴬ Δᴸ Δᴰ Δᶠ, `fitting-2ring`,
//!   `auto`, `jet`) are not symmetric: sparse LU of `(I − dt·A·L)`. Fourth order: the splitting
//!   into two second-order systems `H⁺ = −½ n·L x⁺`, `Y⁺ = L H⁺`, `x⁺ = x + dt·a·(Y⁺ + g) n`
//!   (normals frozen; `g = 2H(H²−K)` for Willmore, explicit; 0 for surface diffusion), with `x⁺`
//!   eliminated: one sparse LU of size `|H unknowns| + |free vertices|`.
//!   The pattern is analysed symbolically once ([`SparseSolver`]) and refactored numerically each
//!   step while it does not change. Each step assembles the operator once: the one assembled on
//!   the new surface serves the energy guard and the next step.
//!
//! # Constraints and invalid rows
//! A vertex moves only when it is not fixed by the caller, not fixed by the [`Constraint`]
//! (boundary for G⁰; boundary and its one-ring for G¹), **and its operator row is valid**: vertices
//! whose row is invalid (boundary, support leaving the mesh, degenerate) are held fixed, so they
//! never move free vertices into garbage. In the fourth-order flows `H` is taken as 0 at vertices
//! with invalid rows (a Navier-type condition at an open boundary); under
//! [`Constraint::FixedBoundaryRing`] the fixed ring has valid rows, so `H` there comes from the
//! surface and the result joins it with G¹ continuity.
//!
//! With [`StepControl::StabilityFraction`] every explicit step takes that fraction of its own
//! bound (at most `dt`): the bound is estimated again before each step, since it shrinks as the flow
//! makes triangles smaller.
//!
//! Willmore flow needs `H` and `K` as curvatures, so it refuses the schemes whose rows are not
//! divided by a vertex area (the umbrellas and Polthier's):
//! with them `H² − K` mixes units and the flow blows up in its first step.
//!
//! # Divergence guard
//! An explicit step above the stability bound, a step producing a non-finite position, one moving a
//! vertex by more than half the bounding-box diagonal, one moving a vertex away from its neighbours'
//! mean motion by more than [`LOCAL_JUMP`] times its mean edge length (a spike growing from one
//! vertex, which the global tests miss on a large mesh), or one raising the energy (area; `∫H²dA` for
//! Willmore) by more than 5 % (100 % for surface diffusion with held vertices, whose area may
//! legitimately grow to meet G¹ data) stops with [`Error::Diverged`] naming the step and a suggested dt; the
//! mesh is left at the last good positions. A progress callback returning `false` stops with
//! [`Error::Cancelled`], also at the last good positions.

mod measure;
mod ordering;
mod solver;
mod step;

pub use measure::{
    area, mean_edge_length, normal_mean_curvature, vertex_areas, volume, willmore_energy,
};
pub use solver::{Factorization, SparseSolver};
pub use step::LOCAL_JUMP;

use crate::error::{Error, Result};
use crate::mesh::{Topology, TriMesh};
use crate::operator::cotan_pair::has_pair;
use crate::operator::{
    assemble, assemble_with_pair, assemble_with_pattern, Operator, Scheme, TwoRingPattern,
};

/// A geometric flow.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Mean curvature flow `∂x/∂t = Δx`: `mcf`.
    MeanCurvature,
    /// Averaged (volume-preserving) mean curvature flow: `amcf`.
    AveragedMeanCurvature,
    /// Surface diffusion `∂x/∂t = (Δ_M H) n`: `sdf`.
    SurfaceDiffusion,
    /// Willmore flow `∂x/∂t = (Δ_M H + 2H(H² − K)) n`: `willmore`.
    Willmore,
}

impl Flow {
    /// Every flow.
    pub const ALL: [Flow; 4] = [
        Flow::MeanCurvature,
        Flow::AveragedMeanCurvature,
        Flow::SurfaceDiffusion,
        Flow::Willmore,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Flow::MeanCurvature => "mcf",
            Flow::AveragedMeanCurvature => "amcf",
            Flow::SurfaceDiffusion => "sdf",
            Flow::Willmore => "willmore",
        }
    }

    /// Parses a CLI name.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] listing the known names.
    pub fn from_name(name: &str) -> Result<Self> {
        crate::error::find_by_name(Self::ALL.iter().copied(), Self::name, "flow", name)
    }

    /// Whether the flow is of fourth order (surface diffusion, Willmore).
    pub fn is_fourth_order(self) -> bool {
        matches!(self, Flow::SurfaceDiffusion | Flow::Willmore)
    }
}

impl std::str::FromStr for Flow {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Flow::from_name(s)
    }
}

/// The time-stepping scheme.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stepping {
    /// Forward Euler, with the stability bound checked before every step.
    Explicit,
    /// Operator on the current surface, positions solved implicitly (sparse Cholesky or LU).
    SemiImplicit,
}

/// How explicit steps choose their time step.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepControl {
    /// Every step takes [`FlowOptions::dt`]; a step above the stability bound stops with
    /// [`Error::Diverged`].
    Fixed,
    /// Every step takes `min(dt, fraction × bound)`, with the stability bound estimated again on
    /// the current surface before the step (it shrinks as a flow makes triangles smaller). With
    /// `0 < fraction ≤ 1` no explicit step exceeds the bound. Semi-implicit steps ignore it.
    StabilityFraction(f64),
}

/// Which vertices are held besides the caller's.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    /// Only the caller's fixed vertices (and those with invalid rows).
    Free,
    /// G⁰: also every boundary vertex.
    FixedBoundary,
    /// G¹: also every boundary vertex and its one-ring.
    FixedBoundaryRing,
}

/// Options of [`evolve`].
#[non_exhaustive]
#[derive(Debug, Clone)]
pub struct FlowOptions {
    /// The flow. Default: [`Flow::MeanCurvature`].
    pub flow: Flow,
    /// The discrete Δ. Default: [`Scheme::Meyer`].
    pub scheme: Scheme,
    /// Number of time steps. Default: 10.
    pub steps: usize,
    /// Time step (in the mesh's units: length² for second order, length⁴ for fourth). Default: 1e-3,
    /// the paper's.
    pub dt: f64,
    /// Time stepping. Default: [`Stepping::SemiImplicit`].
    pub stepping: Stepping,
    /// Scale every vertex's velocity by the paper's adaptive speed `a_i = A_i/Ā`: its barycentric
    /// area (a third of the area of its faces) over the mean of them, taken on the current surface
    /// at every step. Vertices among large triangles move faster, those among small ones slower;
    /// the time step itself is not changed (explicit steps check it against a stability bound that
    /// includes `a`). Default: `false`.
    pub adaptive: bool,
    /// After every step, a uniform normal offset of the moving vertices restores the initial volume
    /// (any flow; averaged mean curvature flow keeps each step's volume anyway). Default: `false`.
    pub preserve_volume: bool,
    /// Vertices held besides the caller's. Default: [`Constraint::Free`].
    pub constraint: Constraint,
    /// How explicit steps choose their time step. Default: [`StepControl::Fixed`].
    pub step_control: StepControl,
}

impl Default for FlowOptions {
    fn default() -> Self {
        Self {
            flow: Flow::MeanCurvature,
            scheme: Scheme::Meyer,
            steps: 10,
            dt: 1e-3,
            stepping: Stepping::SemiImplicit,
            adaptive: false,
            preserve_volume: false,
            constraint: Constraint::Free,
            step_control: StepControl::Fixed,
        }
    }
}

/// What [`evolve`] did.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq)]
pub struct FlowReport {
    /// Steps completed.
    pub steps_taken: usize,
    /// The flow's energy before the first step and after each: area for mean curvature flow, its
    /// averaged form and surface diffusion; `∫H² dA` for Willmore flow.
    pub energy: Vec<f64>,
    /// Enclosed (signed cone) volume before the first step and after each.
    pub volume: Vec<f64>,
    /// Surface area before the first step and after each.
    pub area: Vec<f64>,
    /// The factorisation used by the semi-implicit steps (`None` for explicit ones).
    pub factorization: Option<Factorization>,
    /// Symbolic analyses done (1 when the pattern never changed).
    pub symbolic_factorizations: usize,
    /// Vertices held fixed in the last step (caller's, constraint's and invalid rows).
    pub held_fixed: usize,
    /// The time step of each step taken ([`FlowOptions::dt`] unless [`StepControl`] adapted it).
    pub time_steps: Vec<f64>,
}

/// Evolves `mesh` by the flow of `options`. `fixed` (one flag per vertex) holds vertices in place;
/// `progress(step, total)` is called after every step and cancels by returning `false`.
///
/// # Errors
/// [`Error::InvalidOption`] for a non-positive or non-finite dt; [`Error::LengthMismatch`] for
/// `fixed` or `topology` of another size; the operator's errors ([`Error::Unsupported`] for a scheme
/// not available); [`Error::FactorizationFailed`]; [`Error::Diverged`]; [`Error::Cancelled`]. On
/// every error the mesh is left at its last good positions.
///
/// # Examples
/// ```
/// use beltrami::flow::{evolve, FlowOptions};
/// let mut mesh = beltrami::shapes::icosphere(1.0, 2);
/// let topology = beltrami::Topology::new(&mesh)?;
/// let mut options = FlowOptions::default();
/// options.dt = 0.01;
/// let report = evolve(&mut mesh, &topology, &options, None, &mut |_, _| true)?;
/// // Mean curvature flow shrinks the sphere: r² ≈ 1 − 4·0.1.
/// assert!(report.area.last().unwrap() < &report.area[0]);
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn evolve(
    mesh: &mut TriMesh,
    topology: &Topology,
    options: &FlowOptions,
    fixed: Option<&[bool]>,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<FlowReport> {
    evolve_with(mesh, topology, options, fixed, None, progress)
}

/// The explicit stability bound of [`evolve`]'s first step on `mesh` (see the module docs): a dt
/// at or below it passes the guard.
///
/// # Errors
/// The operator's errors; [`Error::LengthMismatch`].
pub fn stable_time_step(mesh: &TriMesh, topology: &Topology, options: &FlowOptions) -> Result<f64> {
    let held = constraint_mask(topology, options.constraint, None);
    let state = step::State::new(mesh, topology, options, None, None, false)?;
    Ok(step::explicit_bound(&state, options, &held, None))
}

/// The factor `c` of the default semi-implicit time step `dt = c·ℓ̄²` (`c·ℓ̄⁴` for the fourth-order
/// flows), `ℓ̄` the mean edge length: [`implicit_time_step`].
pub const IMPLICIT_DT_FACTOR: f64 = 1.0;

/// A semi-implicit time step set by the mesh's own length scale: `IMPLICIT_DT_FACTOR · ℓ̄²` for
/// the second-order flows, `IMPLICIT_DT_FACTOR · ℓ̄⁴` for the fourth-order ones, `ℓ̄` the mean edge
/// length. A semi-implicit step is stable at any dt, so dt is chosen by what it removes: a step
/// damps a wave of length `λ` on the surface by about `1/(1 + dt·(2π/λ)²)` (mean curvature flow),
/// so this one all but removes noise at the scale of an edge and visibly smooths features a few
/// edges wide, in a few steps, at any size of the mesh.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s, for a topology of another mesh.
pub fn implicit_time_step(mesh: &TriMesh, topology: &Topology, flow: Flow) -> Result<f64> {
    let l = mean_edge_length(mesh, topology)?;
    Ok(if flow.is_fourth_order() {
        IMPLICIT_DT_FACTOR * l * l * l * l
    } else {
        IMPLICIT_DT_FACTOR * l * l
    })
}

/// [`evolve`] with vertices where `H` is prescribed as 0 (`h_zero`, fourth-order flows): the G⁰
/// condition of fairing.
// Kept whole: each step's guards roll the mesh back to `last_good` and update the one running
// state, report and solver.
pub(crate) fn evolve_with(
    mesh: &mut TriMesh,
    topology: &Topology,
    options: &FlowOptions,
    fixed: Option<&[bool]>,
    h_zero: Option<&[bool]>,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<FlowReport> {
    check_inputs(mesh, topology, options, fixed, h_zero)?;
    let held = constraint_mask(topology, options.constraint, fixed);
    let diagonal = {
        let (lo, hi) = mesh.bounding_box();
        crate::geometry::norm(crate::geometry::sub(hi, lo))
    };
    let initial_volume = volume(mesh.positions(), mesh.faces());
    let mut engine = step::Engine::default();
    // The flow reassembles on one connectivity at every step, so a scheme with a two-ring pattern
    // builds it once when it will assemble more than once.
    let assemblies =
        1 + options.steps.saturating_sub(1) + usize::from(options.flow == Flow::Willmore);
    let pattern = (options.scheme.has_two_ring_pattern() && options.steps > 0 && assemblies > 1)
        .then(|| TwoRingPattern::new(topology));
    let pattern = pattern.as_ref();
    let mut state = step::State::new(mesh, topology, options, h_zero, pattern, true)?;
    let mut report = FlowReport {
        steps_taken: 0,
        energy: vec![state.energy],
        volume: vec![initial_volume],
        area: vec![area(mesh.positions(), mesh.faces())],
        factorization: None,
        symbolic_factorizations: 0,
        held_fixed: 0,
        time_steps: Vec::new(),
    };
    // Surface diffusion decreases the area only without held vertices (with G¹ data on a rim the
    // patch may have to grow): there the guard allows the area to double in one step.
    let jump = if options.flow == Flow::SurfaceDiffusion
        && (held.iter().any(|&h| h) || state.op.status().iter().any(|s| !s.is_valid()))
    {
        1.0
    } else {
        0.05
    };
    let lengths = step::LocalLengths::new(topology);
    let mut step_options = options.clone();
    for k in 0..options.steps {
        let last_good = mesh.positions().to_vec();
        step_options.dt = match (options.stepping, options.step_control) {
            (Stepping::Explicit, StepControl::StabilityFraction(f)) => options
                .dt
                .min(f * step::explicit_bound(&state, options, &held, h_zero)),
            _ => options.dt,
        };
        let options = &step_options;
        let (mut next, moving) = engine.step(mesh, &state, options, &held, h_zero, k)?;
        report.held_fixed = moving.iter().filter(|&&m| !m).count();
        let target = if options.preserve_volume {
            Some(initial_volume)
        } else if options.flow == Flow::AveragedMeanCurvature {
            Some(*report.volume.last().expect("initial volume"))
        } else {
            None
        };
        if let Some(v) = target {
            step::restore_volume(&mut next, mesh.faces(), &moving, v);
        }
        let suggested = if options.stepping == Stepping::Explicit {
            0.5 * options.dt
        } else {
            0.25 * options.dt
        };
        if let Some(reason) = step::check_positions(&last_good, &next, diagonal)
            .or_else(|| lengths.check_local(&last_good, &next))
        {
            return Err(Error::Diverged {
                step: k,
                reason,
                suggested_dt: suggested,
            });
        }
        mesh.set_positions(next)?;
        // The next step's operator is assembled once, here, and also gives Willmore's energy; after
        // the last step of an area-decreasing flow only the area is needed.
        let last = k + 1 == options.steps;
        let (new_state, new_energy, new_area) = if last && options.flow != Flow::Willmore {
            let a = area(mesh.positions(), mesh.faces());
            (None, a, a)
        } else {
            match step::State::new(mesh, topology, options, h_zero, pattern, true) {
                Ok(s) => {
                    let e = s.energy;
                    (Some(s), e, area(mesh.positions(), mesh.faces()))
                }
                Err(e) => {
                    mesh.set_positions(last_good)?;
                    return Err(e);
                }
            }
        };
        let scale = state.energy.abs().max(1e-300);
        if !new_energy.is_finite() || new_energy > state.energy + jump * scale {
            let reason = format!(
                "the energy jumped from {:.6e} to {:.6e}",
                state.energy, new_energy
            );
            mesh.set_positions(last_good)?;
            return Err(Error::Diverged {
                step: k,
                reason,
                suggested_dt: suggested,
            });
        }
        match new_state {
            Some(s) => state = s,
            None => state.energy = new_energy,
        }
        report.steps_taken = k + 1;
        report.time_steps.push(options.dt);
        report.energy.push(state.energy);
        report.volume.push(volume(mesh.positions(), mesh.faces()));
        report.area.push(new_area);
        report.factorization = engine.solver.factorization();
        report.symbolic_factorizations = engine.solver.symbolic_count();
        if !progress(k + 1, options.steps) {
            return Err(Error::Cancelled { step: k + 1 });
        }
    }
    Ok(report)
}

/// The errors [`evolve_with`] gives before it moves anything: a foreign topology, an unusable
/// option, or a mask of the wrong length.
fn check_inputs(
    mesh: &TriMesh,
    topology: &Topology,
    options: &FlowOptions,
    fixed: Option<&[bool]>,
    h_zero: Option<&[bool]>,
) -> Result<()> {
    crate::operator::check_topology(mesh, topology)?;
    if !(options.dt > 0.0 && options.dt.is_finite()) {
        return Err(Error::InvalidOption {
            name: "dt",
            message: format!("must be positive and finite, got {}", options.dt),
        });
    }
    if let StepControl::StabilityFraction(f) = options.step_control {
        if !(f > 0.0 && f <= 1.0) {
            return Err(Error::InvalidOption {
                name: "step_control",
                message: format!("the fraction of the stability bound must be in (0, 1], got {f}"),
            });
        }
    }
    if options.flow == Flow::Willmore && !is_area_normalized(options.scheme) {
        return Err(Error::InvalidOption {
            name: "scheme",
            message: format!(
                "willmore flow needs a Δ scaled like the Laplace–Beltrami operator (rows divided by \
                 a vertex area), so that H and H² − K are curvatures; the rows of {} are not \
                 (its H has the wrong unit and the flow blows up at once): use meyer, desbrun, \
                 mayer, fitting or auto",
                options.scheme
            ),
        });
    }
    let n = mesh.vertex_count();
    for (what, mask) in [("fixed", fixed), ("h_zero", h_zero)] {
        if let Some(m) = mask {
            if m.len() != n {
                return Err(Error::LengthMismatch {
                    what,
                    expected: n,
                    found: m.len(),
                });
            }
        }
    }
    Ok(())
}

/// Whether the scheme's rows are divided by a vertex area, so that `Lx ≈ −2H n` in units of
/// curvature: not the umbrellas (weights summing to one) nor Polthier's cotangents (no area).
fn is_area_normalized(scheme: Scheme) -> bool {
    !matches!(
        scheme,
        Scheme::UmbrellaUniform
            | Scheme::UmbrellaArea
            | Scheme::UmbrellaEdge { .. }
            | Scheme::UmbrellaCot
            | Scheme::Polthier
    )
}

/// The caller's fixed vertices plus those of the constraint.
fn constraint_mask(
    topology: &Topology,
    constraint: Constraint,
    fixed: Option<&[bool]>,
) -> Vec<bool> {
    let n = topology.vertex_count();
    let mut held: Vec<bool> = match fixed {
        Some(f) => f.to_vec(),
        None => vec![false; n],
    };
    match constraint {
        Constraint::Free => {}
        Constraint::FixedBoundary => {
            for (h, &b) in held.iter_mut().zip(topology.boundary_flags()) {
                *h |= b;
            }
        }
        Constraint::FixedBoundaryRing => {
            for i in 0..n {
                if topology.is_boundary(i) {
                    held[i] = true;
                    for &j in topology.one_ring(i) {
                        held[j as usize] = true;
                    }
                }
            }
        }
    }
    held
}

/// Assembles the operator, on the flow's two-ring pattern when it holds one, and fails early with
/// the scheme's own error. With `with_pair`, a scheme that has a stiffness/mass pair
/// ([`has_pair`]) comes with it.
pub(crate) fn operator_for(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
    pattern: Option<&TwoRingPattern>,
    with_pair: bool,
) -> Result<Operator> {
    match pattern {
        _ if with_pair && has_pair(scheme) => assemble_with_pair(mesh, topology, scheme, None),
        Some(p) => assemble_with_pattern(mesh, topology, scheme, p),
        None => assemble(mesh, topology, scheme),
    }
}

/// One explicit mean-curvature step on an assembled operator, fused into a single pass over the
/// matrix: `out_i = x_i + dt·(Lx)_i` at vertices with a valid row, `x_i` elsewhere. Returns the
/// stability bound `2/ρ` (Gershgorin, module docs) of the rows it used; the caller compares `dt`
/// with it. The building block of repeated explicit smoothing on a fixed operator.
///
/// # Errors
/// [`Error::LengthMismatch`] when `positions` or `out` do not match the operator.
pub fn explicit_mcf_step_into(
    op: &Operator,
    positions: &[[f64; 3]],
    dt: f64,
    out: &mut [[f64; 3]],
) -> Result<f64> {
    use rayon::prelude::*;
    let m = op.matrix();
    for (what, len) in [("positions", positions.len()), ("out", out.len())] {
        if len != m.nrows() || m.ncols() != m.nrows() {
            return Err(Error::LengthMismatch {
                what,
                expected: m.nrows(),
                found: len,
            });
        }
    }
    let (offsets, cols, vals) = (m.row_offsets(), m.col_indices(), m.values());
    let status = op.status();
    const CHUNK: usize = 4096;
    let rho = out
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(b, chunk)| {
            let mut rho: f64 = 0.0;
            for (k, o) in chunk.iter_mut().enumerate() {
                let i = b * CHUNK + k;
                let x = positions[i];
                if !status[i].is_valid() {
                    *o = x;
                    continue;
                }
                let mut acc = [0.0; 3];
                let mut g = 0.0;
                for idx in offsets[i] as usize..offsets[i + 1] as usize {
                    let w = vals[idx];
                    let p = positions[cols[idx] as usize];
                    acc[0] += w * p[0];
                    acc[1] += w * p[1];
                    acc[2] += w * p[2];
                    g += w.abs();
                }
                rho = rho.max(g);
                *o = [x[0] + dt * acc[0], x[1] + dt * acc[1], x[2] + dt * acc[2]];
            }
            rho
        })
        .reduce(|| 0.0, f64::max);
    Ok(2.0 / rho)
}
