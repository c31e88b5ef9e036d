//! Option builders: opaque handles with one checked setter per option, so that an option can be
//! added without changing the layout of anything a caller compiled against.
//!
//! The paragraphs between `// <option-doc …>` and `// </option-doc>` are the Rust core's own
//! descriptions of the options, copied by `scripts/gen-option-docs` (which also writes the
//! Blender add-on's tooltips from them); a test fails when they are stale.

use super::beltrami_status;
use super::flow::{continuity_of, flow_of, RawContinuity, RawFlow};
use super::mesh::invalid_option;
use super::operator::{scheme_from_raw, RawScheme};
use super::{boundary, handle_mut, non_null, release, FfiResult};
use beltrami::fairing::FairOptions;
use beltrami::flow::{FlowOptions, Stepping};

/// Options of `beltrami_smooth` (opaque). `beltrami_flow_options_new` makes one with the defaults
/// of the Rust `FlowOptions` (mean curvature flow with Meyer's operator, 10 semi-implicit steps of
/// `dt = 1e-3`, not adaptive, no volume correction); the `beltrami_flow_options_set_*` functions
/// change one option each; `beltrami_flow_options_free` releases it.
pub struct beltrami_flow_options {
    pub(crate) options: FlowOptions,
}

/// Options of `beltrami_fair_region`, `beltrami_fill_holes` and `beltrami_fill_selected_holes`
/// (opaque). `beltrami_fair_options_new` makes one with the defaults of the Rust `FairOptions`
/// (the steady state `BELTRAMI_FLOW_STEADY_STATE` solved directly, G1 continuity; for a flow:
/// Meyer's operator, 20 semi-implicit steps, `dt = 0`); the `beltrami_fair_options_set_*`
/// functions change one option each; `beltrami_fair_options_free` releases it.
pub struct beltrami_fair_options {
    pub(crate) options: FairOptions,
}

/// Makes smoothing options with the defaults, into `*out`.
///
/// # Safety
/// `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_new(
    out: *mut *mut beltrami_flow_options,
) -> beltrami_status {
    boundary(|| {
        non_null(out, "out")?;
        let options = beltrami_flow_options {
            options: FlowOptions::default(),
        };
        unsafe { *out = Box::into_raw(Box::new(options)) };
        Ok(())
    })
}

/// Releases smoothing options. NULL is accepted and ignored.
///
/// # Safety
/// `options` must be NULL or a handle from `beltrami_flow_options_new` not yet freed.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_free(options: *mut beltrami_flow_options) {
    release(|| {
        if !options.is_null() {
            drop(unsafe { Box::from_raw(options) });
        }
    });
}

/// Changes one option of a live handle: the handle is checked, then `set` runs (it checks the
/// value before writing, so a rejected value leaves the options as they were).
///
/// # Safety
/// `ptr` must be NULL or a live handle not used by another thread during the call.
unsafe fn set<T>(ptr: *mut T, set: impl FnOnce(&mut T) -> FfiResult) -> beltrami_status {
    boundary(|| set(unsafe { handle_mut(ptr, "options") }?))
}

fn steps_of(steps: usize) -> FfiResult<usize> {
    if steps == 0 {
        return Err(invalid_option("steps must be at least 1, got 0"));
    }
    Ok(steps)
}

/// Sets the flow (not `BELTRAMI_FLOW_STEADY_STATE`, which is for fairing only).
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (the message gives the value).
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_set_flow(
    options: *mut beltrami_flow_options,
    flow: RawFlow,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.flow = flow_of(flow)?;
            Ok(())
        })
    }
}

/// Sets the operator the flow is discretized with; `alpha` is the exponent of
/// `BELTRAMI_SCHEME_UMBRELLA_EDGE` and ignored by the other schemes.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (the message gives the value).
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_set_scheme(
    options: *mut beltrami_flow_options,
    scheme: RawScheme,
    alpha: f64,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.scheme = scheme_from_raw(scheme, alpha)?;
            Ok(())
        })
    }
}

/// Sets the number of steps:
// <option-doc FlowOptions::steps>
/// Number of time steps.
// </option-doc>
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (0).
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_set_steps(
    options: *mut beltrami_flow_options,
    steps: usize,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.steps = steps_of(steps)?;
            Ok(())
        })
    }
}

/// Sets the time step, which must be finite and positive:
// <option-doc FlowOptions::dt>
/// Time step (in the mesh's units: length² for second order, length⁴ for fourth).
// </option-doc>
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (the message gives the value).
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_set_dt(
    options: *mut beltrami_flow_options,
    dt: f64,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(invalid_option(format!(
                    "dt must be finite and positive, got {dt}"
                )));
            }
            o.options.dt = dt;
            Ok(())
        })
    }
}

/// `true` (the default): semi-implicit steps,
// <option-doc Stepping::SemiImplicit>
/// Operator on the current surface, positions solved implicitly (sparse Cholesky or LU).
// </option-doc>
/// `false`: explicit steps,
// <option-doc Stepping::Explicit>
/// Forward Euler, with the stability bound checked before every step.
// </option-doc>
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`.
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_set_implicit(
    options: *mut beltrami_flow_options,
    implicit: bool,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.stepping = if implicit {
                Stepping::SemiImplicit
            } else {
                Stepping::Explicit
            };
            Ok(())
        })
    }
}

/// Turns the adaptive speed on (`true`) or off (`false`, the default). On:
// <option-doc FlowOptions::adaptive>
/// Scale every vertex's velocity by the paper's adaptive speed `a_i = A_i/Ā`: its barycentric area
/// (a third of the area of its faces) over the mean of them, taken on the current surface at every
/// step. Vertices among large triangles move faster, those among small ones slower; the time step
/// itself is not changed (explicit steps check it against a stability bound that includes `a`).
// </option-doc>
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`.
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_set_adaptive(
    options: *mut beltrami_flow_options,
    adaptive: bool,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.adaptive = adaptive;
            Ok(())
        })
    }
}

/// Turns the volume correction on (`true`) or off (`false`, the default). On:
// <option-doc FlowOptions::preserve_volume>
/// After every step, a uniform normal offset of the moving vertices restores the initial volume
/// (any flow; averaged mean curvature flow keeps each step's volume anyway).
// </option-doc>
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`.
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_flow_options_set_preserve_volume(
    options: *mut beltrami_flow_options,
    preserve_volume: bool,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.preserve_volume = preserve_volume;
            Ok(())
        })
    }
}

/// Makes fairing and hole-filling options with the defaults, into `*out`.
///
/// # Safety
/// `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_options_new(
    out: *mut *mut beltrami_fair_options,
) -> beltrami_status {
    boundary(|| {
        non_null(out, "out")?;
        let options = beltrami_fair_options {
            options: FairOptions::default(),
        };
        unsafe { *out = Box::into_raw(Box::new(options)) };
        Ok(())
    })
}

/// Releases fairing options. NULL is accepted and ignored.
///
/// # Safety
/// `options` must be NULL or a handle from `beltrami_fair_options_new` not yet freed.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_options_free(options: *mut beltrami_fair_options) {
    release(|| {
        if !options.is_null() {
            drop(unsafe { Box::from_raw(options) });
        }
    });
}

/// Sets how the patch is faired: `BELTRAMI_FLOW_STEADY_STATE` solves the steady state directly,
/// any other flow runs that flow (always with semi-implicit steps).
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (the message gives the value).
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_options_set_flow(
    options: *mut beltrami_fair_options,
    flow: RawFlow,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.flow = if flow.0 == super::beltrami_flow::BELTRAMI_FLOW_STEADY_STATE as u32 {
                None
            } else {
                Some(flow_of(flow)?)
            };
            Ok(())
        })
    }
}

/// Sets how the patch joins the rest of the mesh (a `beltrami_continuity`).
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (the message gives the value).
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_options_set_continuity(
    options: *mut beltrami_fair_options,
    continuity: RawContinuity,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.continuity = continuity_of(continuity)?;
            Ok(())
        })
    }
}

/// Sets the operator of the flows (`alpha` as in `beltrami_flow_options_set_scheme`):
// <option-doc FairOptions::scheme>
/// The discrete Δ of the flows.
// </option-doc>
/// The steady state always uses the cotangent Laplacian with the mixed-area mass (Meyer's).
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (the message gives the value).
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_options_set_scheme(
    options: *mut beltrami_fair_options,
    scheme: RawScheme,
    alpha: f64,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.scheme = scheme_from_raw(scheme, alpha)?;
            Ok(())
        })
    }
}

/// Sets the number of steps:
// <option-doc FairOptions::steps>
/// Semi-implicit steps of a flow.
// </option-doc>
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (0).
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_options_set_steps(
    options: *mut beltrami_fair_options,
    steps: usize,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            o.options.steps = steps_of(steps)?;
            Ok(())
        })
    }
}

/// Sets the time step, which must be finite and not negative:
// <option-doc FairOptions::dt>
/// Time step of a flow; 0 chooses `D²/10` (second order) or `D⁴/100` (fourth order), `D` the
/// diagonal of the hole's own bounding box.
// </option-doc>
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (the message gives the value).
///
/// # Safety
/// `options` must be a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn beltrami_fair_options_set_dt(
    options: *mut beltrami_fair_options,
    dt: f64,
) -> beltrami_status {
    unsafe {
        set(options, |o| {
            if !(dt.is_finite() && dt >= 0.0) {
                return Err(invalid_option(format!(
                    "dt must be finite and not negative, got {dt}"
                )));
            }
            o.options.dt = dt;
            Ok(())
        })
    }
}
