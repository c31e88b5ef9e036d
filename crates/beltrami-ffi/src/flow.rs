//! Flows, fairing and hole filling.

use std::ffi::c_void;

use super::beltrami_status;
use super::mesh::{beltrami_mesh, invalid_option};
use super::operator::{scheme_from_raw, scheme_to_c, RawScheme};
use super::{boundary, handle, handle_mut, input, non_null, FfiResult};
use beltrami::fairing::{self, Continuity, FairOptions};
use beltrami::flow::{self, Constraint, Flow, FlowOptions, StepControl, Stepping};

/// A geometric flow. The values are part of the ABI.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_flow {
    /// Mean curvature flow `∂x/∂t = Δx` ("mcf").
    BELTRAMI_FLOW_MEAN_CURVATURE = 0,
    /// Averaged (volume-preserving) mean curvature flow ("amcf").
    BELTRAMI_FLOW_AVERAGED_MEAN_CURVATURE = 1,
    /// Surface diffusion `∂x/∂t = −Δ(Δx)` ("sdf").
    BELTRAMI_FLOW_SURFACE_DIFFUSION = 2,
    /// Willmore flow ("willmore").
    BELTRAMI_FLOW_WILLMORE = 3,
    /// Fairing and hole filling only: the steady state `Δᵏx = 0` solved directly (k = 1, 2, 3 for
    /// G0, G1, G2), no time step; the default of `beltrami_fair_options_default`.
    BELTRAMI_FLOW_STEADY_STATE = 4,
}

/// How a faired region joins the fixed mesh.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_continuity {
    /// Positions match: the region's boundary vertices stay fixed.
    BELTRAMI_CONTINUITY_G0 = 0,
    /// Tangent planes match too: the ring just outside the region stays fixed as well.
    BELTRAMI_CONTINUITY_G1 = 1,
    /// Curvature matches too (steady state only; a flow treats it as G1).
    BELTRAMI_CONTINUITY_G2 = 2,
}

/// A `beltrami_flow` as it crosses the boundary (checked; see `RawScheme`).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawFlow(pub u32);

/// A `beltrami_continuity` as it crosses the boundary (checked; see `RawScheme`).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawContinuity(pub u32);

/// Options of `beltrami_smooth`, `beltrami_fair_region` and `beltrami_fill_holes`. Start from
/// `beltrami_flow_options_default` and change what you need.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct beltrami_flow_options {
    /// The flow.
    pub flow: RawFlow,
    /// The operator the flow is discretized with.
    pub scheme: RawScheme,
    /// Exponent of `BELTRAMI_SCHEME_UMBRELLA_EDGE` (ignored by the other schemes).
    pub alpha: f64,
    /// Number of time steps.
    pub steps: usize,
    /// Time step.
    pub dt: f64,
    /// Non-zero: semi-implicit steps (a sparse solve each step); zero: explicit steps.
    pub implicit: u8,
    /// Non-zero: scale the time step to the mesh's curvature.
    pub adaptive: u8,
    /// Non-zero: rescale after each step to keep the enclosed volume.
    pub preserve_volume: u8,
    /// For fairing and hole filling: how the patch joins the rest of the mesh.
    pub continuity: RawContinuity,
}

/// A progress callback: called with the step just finished and the total; a non-zero return cancels
/// (the call then returns `BELTRAMI_CANCELLED` and leaves the mesh unchanged).
pub type beltrami_progress_fn =
    Option<unsafe extern "C" fn(step: usize, total: usize, user_data: *mut c_void) -> i32>;

fn flow_of(raw: RawFlow) -> FfiResult<Flow> {
    use beltrami_flow::*;
    Ok(match raw.0 {
        v if v == BELTRAMI_FLOW_STEADY_STATE as u32 => {
            return Err(invalid_option(
                "BELTRAMI_FLOW_STEADY_STATE is for fairing and hole filling only",
            ))
        }
        v if v == BELTRAMI_FLOW_MEAN_CURVATURE as u32 => Flow::MeanCurvature,
        v if v == BELTRAMI_FLOW_AVERAGED_MEAN_CURVATURE as u32 => Flow::AveragedMeanCurvature,
        v if v == BELTRAMI_FLOW_SURFACE_DIFFUSION as u32 => Flow::SurfaceDiffusion,
        v if v == BELTRAMI_FLOW_WILLMORE as u32 => Flow::Willmore,
        v => {
            return Err(invalid_option(format!(
                "flow value {v} is not a beltrami_flow"
            )))
        }
    })
}

fn continuity_of(raw: RawContinuity) -> FfiResult<Continuity> {
    use beltrami_continuity::*;
    Ok(match raw.0 {
        v if v == BELTRAMI_CONTINUITY_G0 as u32 => Continuity::G0,
        v if v == BELTRAMI_CONTINUITY_G1 as u32 => Continuity::G1,
        v if v == BELTRAMI_CONTINUITY_G2 as u32 => Continuity::G2,
        v => {
            return Err(invalid_option(format!(
                "continuity value {v} is not a beltrami_continuity"
            )))
        }
    })
}

fn flow_to_raw(flow: Flow) -> RawFlow {
    use beltrami_flow::*;
    #[allow(unreachable_patterns)] // `Flow` may grow; new flows map to the first.
    let c = match flow {
        Flow::MeanCurvature => BELTRAMI_FLOW_MEAN_CURVATURE,
        Flow::AveragedMeanCurvature => BELTRAMI_FLOW_AVERAGED_MEAN_CURVATURE,
        Flow::SurfaceDiffusion => BELTRAMI_FLOW_SURFACE_DIFFUSION,
        Flow::Willmore => BELTRAMI_FLOW_WILLMORE,
        _ => BELTRAMI_FLOW_MEAN_CURVATURE,
    };
    RawFlow(c as u32)
}

fn continuity_to_raw(c: Continuity) -> RawContinuity {
    use beltrami_continuity::*;
    #[allow(unreachable_patterns)]
    let c = match c {
        Continuity::G0 => BELTRAMI_CONTINUITY_G0,
        Continuity::G2 => BELTRAMI_CONTINUITY_G2,
        _ => BELTRAMI_CONTINUITY_G1,
    };
    RawContinuity(c as u32)
}

/// The flow options of the core, checked field by field before any work.
fn flow_options(o: &beltrami_flow_options) -> FfiResult<FlowOptions> {
    continuity_of(o.continuity)?;
    if !(o.dt.is_finite() && o.dt >= 0.0) {
        return Err(invalid_option(format!(
            "dt must be finite and not negative, got {}",
            o.dt
        )));
    }
    let mut options = FlowOptions::default();
    options.flow = flow_of(o.flow)?;
    options.scheme = scheme_from_raw(o.scheme, o.alpha)?;
    options.steps = o.steps;
    options.dt = o.dt;
    options.stepping = if o.implicit != 0 {
        Stepping::SemiImplicit
    } else {
        Stepping::Explicit
    };
    options.adaptive = o.adaptive != 0;
    options.preserve_volume = o.preserve_volume != 0;
    options.constraint = Constraint::Free;
    options.step_control = StepControl::Fixed;
    Ok(options)
}

fn fair_options(o: &beltrami_flow_options) -> FfiResult<FairOptions> {
    let steady = o.flow.0 == beltrami_flow::BELTRAMI_FLOW_STEADY_STATE as u32;
    let mut raw = *o;
    if steady {
        raw.flow = flow_to_raw(Flow::SurfaceDiffusion);
    }
    let f = flow_options(&raw)?;
    let mut options = FairOptions::default();
    options.flow = (!steady).then_some(f.flow);
    options.continuity = continuity_of(o.continuity)?;
    options.scheme = f.scheme;
    options.steps = f.steps;
    options.dt = f.dt;
    Ok(options)
}

/// The core's progress closure over a C callback: a non-zero return cancels.
fn progress_of(
    progress: beltrami_progress_fn,
    user_data: *mut c_void,
) -> impl FnMut(usize, usize) -> bool {
    move |step, total| match progress {
        // SAFETY: the caller promises a callable function and matching user data.
        Some(f) => (unsafe { f(step, total, user_data) }) == 0,
        None => true,
    }
}

/// A caller's per-vertex byte mask as booleans.
///
/// # Safety
/// When non-NULL, `ptr` must point to `len` readable bytes.
unsafe fn mask(ptr: *const u8, len: usize, n: usize, what: &str) -> FfiResult<Vec<bool>> {
    let bytes = unsafe { input(ptr, len, Some(n), what) }?;
    Ok(bytes.iter().map(|&b| b != 0).collect())
}

/// Fills `*out` with the default options of `beltrami_smooth` (those of the Rust `FlowOptions`):
/// mean curvature flow with Meyer's operator, 10 semi-implicit steps of `dt = 1e-3`, not
/// adaptive, no volume correction; continuity G1.
///
/// # Safety
/// `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_default(
    out: *mut beltrami_flow_options,
) -> beltrami_status {
    boundary(|| {
        non_null(out, "out")?;
        let f = FlowOptions::default();
        let options = beltrami_flow_options {
            flow: flow_to_raw(f.flow),
            scheme: scheme_to_c(f.scheme)?.into(),
            alpha: -1.0,
            steps: f.steps,
            dt: f.dt,
            implicit: (f.stepping == Stepping::SemiImplicit) as u8,
            adaptive: f.adaptive as u8,
            preserve_volume: f.preserve_volume as u8,
            continuity: continuity_to_raw(FairOptions::default().continuity),
        };
        unsafe { *out = options };
        Ok(())
    })
}

/// Fills `*out` with the default options of `beltrami_fair_region` and `beltrami_fill_holes`
/// (those of the Rust `FairOptions`): the steady state solved directly
/// (`BELTRAMI_FLOW_STEADY_STATE`), G1 continuity; for a flow: Meyer's operator, 20 semi-implicit
/// steps, `dt = 0` (chosen from each hole's size).
///
/// # Safety
/// `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_options_default(
    out: *mut beltrami_flow_options,
) -> beltrami_status {
    boundary(|| {
        non_null(out, "out")?;
        let f = FairOptions::default();
        let options = beltrami_flow_options {
            flow: f.flow.map_or(
                RawFlow(beltrami_flow::BELTRAMI_FLOW_STEADY_STATE as u32),
                flow_to_raw,
            ),
            scheme: scheme_to_c(f.scheme)?.into(),
            alpha: -1.0,
            steps: f.steps,
            dt: f.dt,
            implicit: 1,
            adaptive: 0,
            preserve_volume: 0,
            continuity: continuity_to_raw(f.continuity),
        };
        unsafe { *out = options };
        Ok(())
    })
}

/// Runs a flow on `mesh`, updating its positions in place (unchanged on any error). `fixed` (`N`
/// bytes, non-zero = pinned) may be NULL. `progress` may be NULL. `continuity` is not used.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH`, `BELTRAMI_INVALID_OPTION`,
/// `BELTRAMI_DIVERGED` (the message names the step and suggests a time step),
/// `BELTRAMI_NUMERICAL_FAILURE`, `BELTRAMI_CANCELLED`, `BELTRAMI_UNSUPPORTED`.
///
/// # Safety
/// `mesh` must be a live handle not used by another thread during the call; `options` readable;
/// `fixed`, when non-NULL, `fixed_len` readable bytes.
#[no_mangle]
pub unsafe extern "C" fn beltrami_smooth(
    mesh: *mut beltrami_mesh,
    options: *const beltrami_flow_options,
    fixed: *const u8,
    fixed_len: usize,
    progress: beltrami_progress_fn,
    user_data: *mut c_void,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle_mut(mesh, "mesh") }?;
        let options = flow_options(unsafe { handle(options, "options") }?)?;
        let n = mesh.mesh.vertex_count();
        let fixed = if fixed.is_null() {
            None
        } else {
            Some(unsafe { mask(fixed, fixed_len, n, "fixed") }?)
        };
        let mut work = mesh.mesh.clone();
        flow::evolve(
            &mut work,
            &mesh.topology,
            &options,
            fixed.as_deref(),
            &mut progress_of(progress, user_data),
        )?;
        // Only a completed flow is kept: on error the caller's mesh is untouched.
        mesh.set_moved(work);
        Ok(())
    })
}

/// Fairs the vertices of `mesh` marked in `region` (`N` bytes, non-zero = may move) by the flow of
/// `options`; with `BELTRAMI_CONTINUITY_G1` the ring just outside the region stays fixed too.
/// Positions are updated in place and unchanged on any error. `implicit`, `adaptive` and
/// `preserve_volume` are not used (fairing is semi-implicit); `dt = 0` chooses the step.
///
/// # Safety
/// As for `beltrami_smooth`; `region` must hold `region_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_region(
    mesh: *mut beltrami_mesh,
    options: *const beltrami_flow_options,
    region: *const u8,
    region_len: usize,
    progress: beltrami_progress_fn,
    user_data: *mut c_void,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle_mut(mesh, "mesh") }?;
        let options = fair_options(unsafe { handle(options, "options") }?)?;
        let region = unsafe { mask(region, region_len, mesh.mesh.vertex_count(), "region") }?;
        let mut work = mesh.mesh.clone();
        fairing::fair_region(
            &mut work,
            &mesh.topology,
            &region,
            &options,
            &mut progress_of(progress, user_data),
        )?;
        mesh.set_moved(work);
        Ok(())
    })
}

/// Fills every hole of `mesh` with a fair patch, giving a new mesh in `*out`: the original vertices
/// keep their indices and positions, new vertices are appended. A closed mesh comes back as a copy.
///
/// # Safety
/// `mesh` must be a live handle; `options` readable; `out` writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fill_holes(
    mesh: *const beltrami_mesh,
    options: *const beltrami_flow_options,
    out: *mut *mut beltrami_mesh,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        let options = fair_options(unsafe { handle(options, "options") }?)?;
        non_null(out, "out")?;
        let filled = beltrami_mesh::new(fairing::fill_holes(&mesh.mesh, &options)?)?;
        unsafe { *out = Box::into_raw(Box::new(filled)) };
        Ok(())
    })
}

/// What became of one hole in `beltrami_fill_selected_holes`. The values are part of the ABI.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_hole_outcome {
    /// Closed by a patch.
    BELTRAMI_HOLE_FILLED = 0,
    /// Not attempted (longer than `max_hole_vertices`, or a lone triangle's own loop).
    BELTRAMI_HOLE_SKIPPED = 1,
    /// Attempted and left open as it was (no patch passed the checks).
    BELTRAMI_HOLE_FAILED = 2,
}

/// Number of boundary loops (holes) of `mesh`, in the order `beltrami_fill_selected_holes` names
/// them.
///
/// # Safety
/// `mesh` must be a live handle; `out` writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_boundary_loop_count(
    mesh: *const beltrami_mesh,
    out: *mut usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        non_null(out, "out")?;
        unsafe { *out = mesh.topology.boundary_loops().len() };
        Ok(())
    })
}

/// Fills the holes listed in `holes` (`holes_len` boundary-loop indices; NULL: every hole), each
/// on its own, giving a new mesh in `*out`; holes with more than `max_hole_vertices` vertices are
/// skipped (0: no limit). `outcomes` (may be NULL) receives one `beltrami_hole_outcome` per hole
/// filled or not, in the order of `holes` (or of the loops); it must then hold that many bytes. A
/// hole that fails is left open and does not fail the call: the call fails only for bad
/// arguments or a bad mesh, and then writes neither `*out` nor `outcomes`.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH`, `BELTRAMI_INVALID_OPTION` (a hole
/// index that is not a loop, or named twice).
///
/// # Safety
/// `mesh` must be a live handle; `options` readable; `holes`, when non-NULL, `holes_len` readable
/// integers; `outcomes`, when non-NULL, `outcomes_len` writable bytes; `out` writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fill_selected_holes(
    mesh: *const beltrami_mesh,
    options: *const beltrami_flow_options,
    holes: *const u32,
    holes_len: usize,
    max_hole_vertices: usize,
    outcomes: *mut u8,
    outcomes_len: usize,
    out: *mut *mut beltrami_mesh,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        let mut options = fair_options(unsafe { handle(options, "options") }?)?;
        options.max_hole_vertices = max_hole_vertices;
        non_null(out, "out")?;
        let selection: Option<Vec<fairing::Hole>> = if holes.is_null() {
            None
        } else {
            let list = unsafe { input(holes, holes_len, None, "holes") }?;
            Some(
                list.iter()
                    .map(|&h| fairing::Hole::new(h as usize))
                    .collect(),
            )
        };
        let count = selection
            .as_ref()
            .map_or(mesh.topology.boundary_loops().len(), Vec::len);
        let outcomes =
            unsafe { super::optional_output(outcomes, outcomes_len, count, "outcomes") }?;
        let (filled, reports) =
            fairing::fill_holes_report(&mesh.mesh, selection.as_deref(), &options)?;
        let filled = beltrami_mesh::new(filled)?;
        if let Some(o) = outcomes {
            for (slot, r) in o.iter_mut().zip(&reports) {
                *slot = match r.outcome {
                    fairing::HoleOutcome::Filled { .. } => {
                        beltrami_hole_outcome::BELTRAMI_HOLE_FILLED
                    }
                    fairing::HoleOutcome::Skipped(_) => {
                        beltrami_hole_outcome::BELTRAMI_HOLE_SKIPPED
                    }
                    fairing::HoleOutcome::Failed(_) => beltrami_hole_outcome::BELTRAMI_HOLE_FAILED,
                } as u8;
            }
        }
        unsafe { *out = Box::into_raw(Box::new(filled)) };
        Ok(())
    })
}
