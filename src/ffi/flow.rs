//! Flows, fairing and hole filling.

use std::ffi::c_void;

use super::beltrami_status::{self, *};
use super::mesh::{beltrami_mesh, invalid_option};
use super::operator::{scheme_from_raw, RawScheme};
use super::{boundary, handle, non_null, Failure, FfiResult};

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
}

/// How a faired region joins the fixed mesh.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_continuity {
    /// Positions match: the region's boundary vertices stay fixed.
    BELTRAMI_CONTINUITY_G0 = 0,
    /// Tangent planes match too: the ring just outside the region stays fixed as well.
    BELTRAMI_CONTINUITY_G1 = 1,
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

fn flow_unavailable() -> Failure {
    Failure::new(
        BELTRAMI_UNSUPPORTED,
        "flows are not available in this build of beltrami yet",
    )
}

/// Checks every field so that a bad option is reported before any work.
fn check_options(o: &beltrami_flow_options) -> FfiResult {
    if o.flow.0 > beltrami_flow::BELTRAMI_FLOW_WILLMORE as u32 {
        return Err(invalid_option(format!(
            "flow value {} is not a beltrami_flow",
            o.flow.0
        )));
    }
    if o.continuity.0 > beltrami_continuity::BELTRAMI_CONTINUITY_G1 as u32 {
        return Err(invalid_option(format!(
            "continuity value {} is not a beltrami_continuity",
            o.continuity.0
        )));
    }
    scheme_from_raw(o.scheme, o.alpha)?;
    if !(o.dt.is_finite() && o.dt > 0.0) {
        return Err(invalid_option(format!(
            "dt must be finite and positive, got {}",
            o.dt
        )));
    }
    Ok(())
}

/// Fills `*out` with the default options: mean curvature flow with Meyer's operator, 10
/// semi-implicit steps of `dt = 1e-3`, G1 continuity.
///
/// # Safety
/// `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_default(
    out: *mut beltrami_flow_options,
) -> beltrami_status {
    boundary(|| {
        non_null(out, "out")?;
        let options = beltrami_flow_options {
            flow: RawFlow(beltrami_flow::BELTRAMI_FLOW_MEAN_CURVATURE as u32),
            scheme: super::beltrami_scheme::BELTRAMI_SCHEME_MEYER.into(),
            alpha: -1.0,
            steps: 10,
            dt: 1e-3,
            implicit: 1,
            adaptive: 0,
            preserve_volume: 0,
            continuity: RawContinuity(beltrami_continuity::BELTRAMI_CONTINUITY_G1 as u32),
        };
        unsafe { *out = options };
        Ok(())
    })
}

/// Runs a flow on `mesh`, updating its positions in place (unchanged on any error). `fixed` (`N`
/// bytes, non-zero = pinned) may be NULL. `progress` may be NULL.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH`, `BELTRAMI_INVALID_OPTION`,
/// `BELTRAMI_DIVERGED`, `BELTRAMI_NUMERICAL_FAILURE`, `BELTRAMI_CANCELLED`, `BELTRAMI_UNSUPPORTED`.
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
    let _ = (fixed, fixed_len, progress, user_data);
    boundary(|| {
        unsafe { handle(mesh.cast_const(), "mesh") }?;
        let options = unsafe { handle(options, "options") }?;
        check_options(options)?;
        Err(flow_unavailable())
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
    options: *const beltrami_flow_options,
    region: *const u8,
    region_len: usize,
    progress: beltrami_progress_fn,
    user_data: *mut c_void,
) -> beltrami_status {
    let _ = (region, region_len, progress, user_data);
    boundary(|| {
        unsafe { handle(mesh.cast_const(), "mesh") }?;
        let options = unsafe { handle(options, "options") }?;
        check_options(options)?;
        Err(flow_unavailable())
    })
}

/// Fills every hole of `mesh` with a fair patch, giving a new mesh in `*out`: the original vertices
/// keep their indices and positions, new vertices are appended.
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
        unsafe { handle(mesh, "mesh") }?;
        let options = unsafe { handle(options, "options") }?;
        non_null(out, "out")?;
        check_options(options)?;
        Err(flow_unavailable())
    })
}
