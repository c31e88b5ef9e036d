//! Flows, fairing and hole filling.

use std::ffi::c_void;

use super::beltrami_status;
use super::mesh::{beltrami_mesh, invalid_option};
use super::options::{beltrami_fair_options, beltrami_flow_options};
use super::{boundary, handle, handle_mut, input, non_null, FfiResult};
use beltrami::fairing::{self, Continuity};
use beltrami::flow::{self, Flow};

/// A geometric flow. The values are part of the ABI.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_flow {
    // <option-doc Flow::MeanCurvature>
    /// Mean curvature flow `∂x/∂t = Δx`: `mcf`.
    // </option-doc>
    BELTRAMI_FLOW_MEAN_CURVATURE = 0,
    // <option-doc Flow::AveragedMeanCurvature>
    /// Averaged (volume-preserving) mean curvature flow: `amcf`.
    // </option-doc>
    BELTRAMI_FLOW_AVERAGED_MEAN_CURVATURE = 1,
    // <option-doc Flow::SurfaceDiffusion>
    /// Surface diffusion `∂x/∂t = (Δ_M H) n`: `sdf`.
    // </option-doc>
    BELTRAMI_FLOW_SURFACE_DIFFUSION = 2,
    // <option-doc Flow::Willmore>
    /// Willmore flow `∂x/∂t = (Δ_M H + 2H(H² − K)) n`: `willmore`.
    // </option-doc>
    BELTRAMI_FLOW_WILLMORE = 3,
    /// Fairing and hole filling only: the steady state `Δᵏx = 0` solved directly (k = 1, 2, 3 for
    /// G0, G1, G2), no time step; the default of `beltrami_fair_options_new`.
    BELTRAMI_FLOW_STEADY_STATE = 4,
}

/// How a faired region joins the fixed mesh.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_continuity {
    // <option-doc Continuity::G0>
    /// Position only (membrane, `Δx = 0`).
    // </option-doc>
    /// The region's boundary vertices stay fixed.
    BELTRAMI_CONTINUITY_G0 = 0,
    // <option-doc Continuity::G1>
    /// Position and tangent plane (thin plate, `Δ²x = 0`).
    // </option-doc>
    /// The ring just outside the region stays fixed as well.
    BELTRAMI_CONTINUITY_G1 = 1,
    // <option-doc Continuity::G2>
    /// Position, tangent plane and curvature (`Δ³x = 0`).
    // </option-doc>
    /// Steady state only; a flow treats it as G1.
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

/// A progress callback: called with the step just finished and the total; a non-zero return cancels
/// (the call then returns `BELTRAMI_CANCELLED` and leaves the mesh unchanged).
pub type beltrami_progress_fn =
    Option<unsafe extern "C" fn(step: usize, total: usize, user_data: *mut c_void) -> i32>;

pub(crate) fn flow_of(raw: RawFlow) -> FfiResult<Flow> {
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

pub(crate) fn continuity_of(raw: RawContinuity) -> FfiResult<Continuity> {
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

/// Runs a flow on `mesh`, updating its positions in place (unchanged on any error). `fixed` (`N`
/// bytes, non-zero = pinned) may be NULL. `progress` may be NULL.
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
        let options = &unsafe { handle(options, "options") }?.options;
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
            options,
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
/// Positions are updated in place and unchanged on any error.
///
/// # Safety
/// As for `beltrami_smooth`; `region` must hold `region_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_region(
    mesh: *mut beltrami_mesh,
    options: *const beltrami_fair_options,
    region: *const u8,
    region_len: usize,
    progress: beltrami_progress_fn,
    user_data: *mut c_void,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle_mut(mesh, "mesh") }?;
        let options = &unsafe { handle(options, "options") }?.options;
        let region = unsafe { mask(region, region_len, mesh.mesh.vertex_count(), "region") }?;
        let mut work = mesh.mesh.clone();
        fairing::fair_region(
            &mut work,
            &mesh.topology,
            &region,
            options,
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
    options: *const beltrami_fair_options,
    out: *mut *mut beltrami_mesh,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        let options = &unsafe { handle(options, "options") }?.options;
        non_null(out, "out")?;
        let filled = beltrami_mesh::new(fairing::fill_holes(&mesh.mesh, options)?)?;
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
    options: *const beltrami_fair_options,
    holes: *const u32,
    holes_len: usize,
    max_hole_vertices: usize,
    outcomes: *mut u8,
    outcomes_len: usize,
    out: *mut *mut beltrami_mesh,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        let mut options = unsafe { handle(options, "options") }?.options.clone();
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
        let (filled, reports) = fairing::fill_holes_report_with(
            &mesh.mesh,
            &mesh.topology,
            selection.as_deref(),
            &options,
        )?;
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
