//! The C ABI: a thin, one-to-one wrapper of the Rust API for C, C++ and Python (ctypes) callers.
//!
//! The header `include/beltrami.h` is generated from this module by cbindgen (`scripts/gen-header`)
//! and committed; a test regenerates it and fails on any difference. Its preamble states the
//! conventions, repeated here:
//!
//! - Every symbol starts with `beltrami_`, every constant with `BELTRAMI_`.
//! - Objects are opaque handles made by `beltrami_*_new` and released by `beltrami_*_free`, which
//!   accepts NULL.
//! - Functions return a [`beltrami_status`]; on failure, [`beltrami_last_error_message`] explains it
//!   (thread-local; cleared when a status-returning function starts).
//! - Results come back through out-pointers, written only when the status is `BELTRAMI_OK`.
//! - Every buffer is a pointer followed by its length in elements; lengths must be exact. Output
//!   buffers that overlap inputs or each other give `BELTRAMI_INVALID_OPTION`.
//! - Results of variable size are read in two calls: pass NULL buffers to learn the sizes, then
//!   buffers of those sizes.
//! - Every entry point runs inside one `catch_unwind` boundary (`boundary`): a Rust panic comes out
//!   as `BELTRAMI_PANIC` with its message, never as an abort or an unwind into C, and nothing is
//!   printed (a panic hook, installed on the first call, stays silent for our calls and passes
//!   other panics to the hook before it).
//! - The release functions (`beltrami_*_free`) leave the last error as it was.
//! - Enumerations taken as arguments are checked: a value outside the enumeration gives
//!   `BELTRAMI_INVALID_OPTION`, not undefined behaviour (they travel as 32-bit integers).
//! - Options are opaque builders (`beltrami_flow_options`, `beltrami_fair_options`): `_new` gives
//!   the defaults, one `_set_*` function per option checks its value, so options can be added
//!   without breaking callers compiled against an older header.
//! - Exported sparse matrices use `uint32_t` for both row offsets and column indices (the mesh's
//!   own index type); a matrix with more than `UINT32_MAX` entries gives `BELTRAMI_TOO_LARGE`.
//!
//! Nothing here holds logic of its own: meshes are [`TriMesh`](beltrami::TriMesh) plus
//! [`Topology`](beltrami::Topology), operators are [`Operator`](beltrami::Operator)s.
#![allow(non_camel_case_types)]

mod mesh;
mod operator;
#[cfg(feature = "test-hooks")]
mod test_hooks;
#[cfg(test)]
mod tests;
#[cfg(feature = "test-hooks")]
pub use test_hooks::beltrami_debug_panic;
// Options, then flows, last: the header lists functions in module order.
mod options;
// (a blank line keeps rustfmt from sorting the two)

mod flow;

pub use flow::*;
pub use mesh::*;
pub use operator::*;
pub use options::*;

use std::cell::{Cell, RefCell};
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Once;

use beltrami::error::Error;

/// What a function did. The values are part of the ABI and never change.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_status {
    /// Success: out-pointers were written.
    BELTRAMI_OK = 0,
    /// A required pointer was NULL (or misaligned).
    BELTRAMI_NULL_ARGUMENT = 1,
    /// A buffer's length does not match what the call needs.
    BELTRAMI_INVALID_LENGTH = 2,
    /// The mesh is not a valid oriented manifold triangle mesh (the message names the element).
    BELTRAMI_INVALID_MESH = 3,
    /// An option, enumeration value or name is not valid.
    BELTRAMI_INVALID_OPTION = 4,
    /// A numerical step (a factorisation) failed.
    BELTRAMI_NUMERICAL_FAILURE = 5,
    /// A flow diverged; the message names the step and suggests a time step.
    BELTRAMI_DIVERGED = 6,
    /// The progress callback asked to stop.
    BELTRAMI_CANCELLED = 7,
    /// A file could not be read, written or parsed.
    BELTRAMI_IO = 8,
    /// A bug: Rust code panicked. The message holds the panic's text.
    BELTRAMI_PANIC = 9,
    /// The operation is not available (not built, or not applicable to this mesh).
    BELTRAMI_UNSUPPORTED = 10,
    /// A result does not fit the ABI's 32-bit indices (the message gives its size).
    BELTRAMI_TOO_LARGE = 11,
}

use beltrami_status::*;

/// A failed call: the status to return and the message to leave behind.
#[derive(Debug)]
pub(crate) struct Failure {
    status: beltrami_status,
    message: String,
}

impl Failure {
    pub(crate) fn new(status: beltrami_status, message: impl Into<String>) -> Self {
        Self {
            status,
            message: message.into(),
        }
    }
}

/// The status a core error maps to.
pub(crate) fn status_of(error: &Error) -> beltrami_status {
    #[allow(unreachable_patterns)] // `Error` may grow; new variants fall back below.
    match error {
        Error::EmptyMesh { .. }
        | Error::IndexOutOfBounds { .. }
        | Error::RepeatedVertex { .. }
        | Error::NonFiniteCoordinate { .. }
        | Error::DegenerateTriangle { .. }
        | Error::DuplicateFace { .. }
        | Error::NonManifoldEdge { .. }
        | Error::InconsistentOrientation { .. }
        | Error::NonManifoldVertex { .. } => BELTRAMI_INVALID_MESH,
        Error::LengthMismatch { .. } => BELTRAMI_INVALID_LENGTH,
        Error::InvalidOption { .. } => BELTRAMI_INVALID_OPTION,
        Error::Parse { .. } | Error::Io { .. } => BELTRAMI_IO,
        Error::FactorizationFailed { .. } => BELTRAMI_NUMERICAL_FAILURE,
        Error::Diverged { .. } => BELTRAMI_DIVERGED,
        Error::Cancelled { .. } => BELTRAMI_CANCELLED,
        Error::Unsupported(_) => BELTRAMI_UNSUPPORTED,
        _ => BELTRAMI_NUMERICAL_FAILURE,
    }
}

impl From<Error> for Failure {
    fn from(error: Error) -> Self {
        Self::new(status_of(&error), error.to_string())
    }
}

pub(crate) type FfiResult<T = ()> = std::result::Result<T, Failure>;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(message: &str) {
    // Interior NULs would truncate the C string silently; make them visible instead.
    let text = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = text);
}

fn clear_last_error() {
    LAST_ERROR.with(|e| {
        let mut e = e.borrow_mut();
        if !e.as_bytes().is_empty() {
            *e = CString::default();
        }
    });
}

/// Calls in progress inside [`boundary`] (any thread), and on this thread.
static CALLS_IN_PROGRESS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static CALLS_ON_THIS_THREAD: Cell<usize> = const { Cell::new(0) };
}

/// Whether a panic here belongs to a call of ours: on the calling thread inside the boundary, or on
/// a rayon worker while some call is in progress (the core's parallel loops run there, and rayon
/// hands their panics back to the calling thread).
fn panic_is_ours() -> bool {
    CALLS_ON_THIS_THREAD.with(Cell::get) > 0
        || (CALLS_IN_PROGRESS.load(Ordering::Relaxed) > 0
            && rayon::current_thread_index().is_some())
}

/// Installs, once, a panic hook that is silent for panics of ours (their message goes to the last
/// error, via the payload) and hands every other panic to the hook that was there before, so that
/// the host program's stderr is not written to.
fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !panic_is_ours() {
                previous(info);
            }
        }));
    });
}

/// Marks the calling thread as inside the boundary while it lives.
struct InBoundary;

impl InBoundary {
    fn enter() -> Self {
        install_panic_hook();
        CALLS_IN_PROGRESS.fetch_add(1, Ordering::Relaxed);
        CALLS_ON_THIS_THREAD.with(|c| c.set(c.get() + 1));
        InBoundary
    }
}

impl Drop for InBoundary {
    fn drop(&mut self) {
        CALLS_ON_THIS_THREAD.with(|c| c.set(c.get() - 1));
        CALLS_IN_PROGRESS.fetch_sub(1, Ordering::Relaxed);
    }
}

/// The boundary of the release functions (`beltrami_*_free`): like [`boundary`] but without a
/// status, and leaving the last error as it is, since a caller frees its handles after a failure
/// and before reading the message.
pub(crate) fn release(body: impl FnOnce()) {
    let _inside = InBoundary::enter();
    if let Err(payload) = catch_unwind(AssertUnwindSafe(body)) {
        set_last_error(&format!(
            "internal error (panic) while releasing a handle: {}",
            panic_text(&*payload)
        ));
    }
}

/// The text of a panic's payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".into())
}

/// The one boundary every entry point goes through: clears the last error, runs `body` under
/// `catch_unwind` (with the panic hook silent for it), and turns its outcome into a status (and
/// message).
pub(crate) fn boundary(body: impl FnOnce() -> FfiResult) -> beltrami_status {
    clear_last_error();
    let _inside = InBoundary::enter();
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => BELTRAMI_OK,
        Ok(Err(failure)) => {
            set_last_error(&failure.message);
            failure.status
        }
        Err(payload) => {
            set_last_error(&format!(
                "internal error (panic): {}",
                panic_text(&*payload)
            ));
            BELTRAMI_PANIC
        }
    }
}

/// A required handle or out-pointer: NULL or misaligned gives `BELTRAMI_NULL_ARGUMENT`.
pub(crate) fn non_null<T>(ptr: *const T, what: &str) -> FfiResult {
    if ptr.is_null() {
        return Err(Failure::new(
            BELTRAMI_NULL_ARGUMENT,
            format!("{what} is NULL"),
        ));
    }
    if !ptr.is_aligned() {
        return Err(Failure::new(
            BELTRAMI_NULL_ARGUMENT,
            format!("{what} is misaligned"),
        ));
    }
    Ok(())
}

/// Fails with `BELTRAMI_INVALID_LENGTH` unless `found == expected`.
pub(crate) fn check_len(what: &str, expected: usize, found: usize) -> FfiResult {
    if found != expected {
        return Err(Failure::new(
            BELTRAMI_INVALID_LENGTH,
            format!("{what} has length {found}, expected {expected}"),
        ));
    }
    Ok(())
}

fn check_size<T>(what: &str, len: usize) -> FfiResult {
    if len
        .checked_mul(std::mem::size_of::<T>().max(1))
        .map_or(true, |b| b > isize::MAX as usize)
    {
        return Err(Failure::new(
            BELTRAMI_INVALID_LENGTH,
            format!("{what} has length {len}, too large for memory"),
        ));
    }
    Ok(())
}

/// Fails with `BELTRAMI_INVALID_LENGTH` unless `len` is `expected` (when given) and `len`
/// elements of `T` fit in memory: checked before any slice is made of a caller's buffer, so that a
/// wrong length is reported, never read or written past.
fn check_buffer<T>(what: &str, len: usize, expected: Option<usize>) -> FfiResult {
    if let Some(expected) = expected {
        check_len(what, expected, len)?;
    }
    check_size::<T>(what, len)
}

/// The bytes a caller's buffer covers, named for error messages: calls with several buffers check
/// that no output shares memory with another buffer before any of them becomes a slice, since a
/// mutable slice over memory another live slice covers is undefined behaviour even unused.
#[derive(Clone, Copy)]
pub(crate) struct Span<'w> {
    start: usize,
    end: usize,
    what: &'w str,
}

impl<'w> Span<'w> {
    fn of<T>(ptr: *const T, len: usize, what: &'w str) -> Self {
        let start = ptr as usize;
        // Saturating: the size was checked to fit `isize`, the address is the caller's.
        let end = start.saturating_add(len * std::mem::size_of::<T>());
        Span { start, end, what }
    }

    fn overlaps(&self, other: &Span) -> bool {
        self.start < other.end && other.start < self.end
    }
}

/// A caller's input buffer whose pointer and length passed their checks, not yet a slice.
pub(crate) struct Input<'w, T> {
    ptr: *const T,
    len: usize,
    what: &'w str,
}

impl<'w, T> Input<'w, T> {
    /// Checks `ptr` (non-NULL, aligned) and `len` (`expected` when given, fits in memory), on the
    /// raw pointer: nothing is read.
    pub(crate) fn check(
        ptr: *const T,
        len: usize,
        expected: Option<usize>,
        what: &'w str,
    ) -> FfiResult<Self> {
        non_null(ptr, what)?;
        check_buffer::<T>(what, len, expected)?;
        Ok(Input { ptr, len, what })
    }

    pub(crate) fn span(&self) -> Span<'w> {
        Span::of(self.ptr, self.len, self.what)
    }

    /// # Safety
    /// `ptr` must point to `len` readable elements that stay valid and unchanged for `'a`, and no
    /// mutable slice over them may be live during `'a`.
    pub(crate) unsafe fn slice<'a>(self) -> &'a [T] {
        // SAFETY: non-NULL, aligned and sized as checked; validity is the caller's contract.
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

/// A caller's output buffer whose pointer and length passed their checks, not yet a slice.
pub(crate) struct Output<'w, T> {
    ptr: *mut T,
    len: usize,
    what: &'w str,
}

impl<'w, T> Output<'w, T> {
    /// Checks a required output of `expected` elements on the raw pointer: nothing is written.
    pub(crate) fn check(
        ptr: *mut T,
        len: usize,
        expected: usize,
        what: &'w str,
    ) -> FfiResult<Self> {
        non_null(ptr, what)?;
        check_buffer::<T>(what, len, Some(expected))?;
        Ok(Output { ptr, len, what })
    }

    /// As [`Output::check`], with `None` for NULL (optional outputs and size queries).
    pub(crate) fn check_optional(
        ptr: *mut T,
        len: usize,
        expected: usize,
        what: &'w str,
    ) -> FfiResult<Option<Self>> {
        if ptr.is_null() {
            return Ok(None);
        }
        Self::check(ptr, len, expected, what).map(Some)
    }

    pub(crate) fn span(&self) -> Span<'w> {
        Span::of(self.ptr, self.len, self.what)
    }

    /// # Safety
    /// `ptr` must point to `len` writable elements, valid for `'a` and reached by no other live
    /// reference during `'a` ([`disjoint`] checks the call's other buffers).
    pub(crate) unsafe fn slice<'a>(self) -> &'a mut [T] {
        // SAFETY: as for `Input::slice`, with exclusive access promised by the caller.
        unsafe { std::slice::from_raw_parts_mut(self.ptr, self.len) }
    }
}

/// The span of an optional output, for [`disjoint`].
pub(crate) fn span_of<'w, T>(output: &Option<Output<'w, T>>) -> Option<Span<'w>> {
    output.as_ref().map(Output::span)
}

/// Fails with `BELTRAMI_INVALID_OPTION`, naming both, when an output shares memory with another
/// output or with an input (inputs may share memory with each other). Called on the checked raw
/// buffers, before any becomes a slice.
pub(crate) fn disjoint(outputs: &[Option<Span>], inputs: &[Span]) -> FfiResult {
    let outputs: Vec<&Span> = outputs.iter().flatten().collect();
    for (i, out) in outputs.iter().enumerate() {
        let earlier = inputs.iter().chain(outputs[..i].iter().copied());
        if let Some(other) = earlier.into_iter().find(|other| out.overlaps(other)) {
            return Err(Failure::new(
                BELTRAMI_INVALID_OPTION,
                format!("{} and {} overlap", other.what, out.what),
            ));
        }
    }
    Ok(())
}

/// A caller's input buffer as a slice, of `expected` elements when given (calls with one buffer,
/// or inputs only).
///
/// # Safety
/// When non-NULL, `ptr` must point to `len` readable elements that stay valid and unchanged for `'a`.
pub(crate) unsafe fn input<'a, T>(
    ptr: *const T,
    len: usize,
    expected: Option<usize>,
    what: &str,
) -> FfiResult<&'a [T]> {
    // SAFETY: forwarded contract.
    Ok(unsafe { Input::check(ptr, len, expected, what)?.slice() })
}

/// A caller's output buffer as a slice of `expected` elements, or `None` for NULL (calls with one
/// buffer; calls with more check them with [`Output::check_optional`] and [`disjoint`] first).
///
/// # Safety
/// When non-NULL, `ptr` must point to `len` writable elements, not aliased by any other argument.
pub(crate) unsafe fn optional_output<'a, T>(
    ptr: *mut T,
    len: usize,
    expected: usize,
    what: &str,
) -> FfiResult<Option<&'a mut [T]>> {
    let checked = Output::check_optional(ptr, len, expected, what)?;
    // SAFETY: forwarded contract.
    Ok(checked.map(|o| unsafe { o.slice() }))
}

/// A caller's required output buffer of `expected` elements (calls with one buffer).
///
/// # Safety
/// As for [`optional_output`].
pub(crate) unsafe fn output<'a, T>(
    ptr: *mut T,
    len: usize,
    expected: usize,
    what: &str,
) -> FfiResult<&'a mut [T]> {
    // SAFETY: forwarded contract.
    Ok(unsafe { Output::check(ptr, len, expected, what)?.slice() })
}

/// A borrowed handle.
///
/// # Safety
/// When non-NULL, `ptr` must come from the matching `_new` and not have been freed.
pub(crate) unsafe fn handle<'a, T>(ptr: *const T, what: &str) -> FfiResult<&'a T> {
    non_null(ptr, what)?;
    // SAFETY: checked non-NULL; liveness is the caller's contract.
    Ok(unsafe { &*ptr })
}

/// A handle borrowed for modification.
///
/// # Safety
/// As for [`handle`], and no other reference to it may be live during the call.
pub(crate) unsafe fn handle_mut<'a, T>(ptr: *mut T, what: &str) -> FfiResult<&'a mut T> {
    non_null(ptr, what)?;
    // SAFETY: checked non-NULL; liveness and exclusivity are the caller's contract.
    Ok(unsafe { &mut *ptr })
}

/// The library's version, `"MAJOR.MINOR.PATCH"` (the `BELTRAMI_VERSION_*` macros give the header's).
/// The string is static; do not free it.
#[no_mangle]
pub extern "C" fn beltrami_version_string() -> *const c_char {
    const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
    VERSION.as_ptr().cast()
}

/// The name of a vertex status (`beltrami_operator_vertex_status`): "valid", "reduced-basis",
/// …, "non-manifold" (20); "unknown" for a value that is not one. The string is static; do not
/// free it.
#[no_mangle]
pub extern "C" fn beltrami_vertex_status_name(status: u8) -> *const c_char {
    use beltrami::VertexStatus as S;
    const ALL: [S; 12] = [
        S::Valid,
        S::ReducedBasis,
        S::MinimumNorm,
        S::AutoMeyer,
        S::AutoAveragedGradient,
        S::AutoFitting,
        S::AutoFitting2Ring,
        S::Boundary,
        S::NearBoundary,
        S::Degenerate,
        S::Isolated,
        S::NonManifold,
    ];
    const NAMES: [&str; 12] = [
        "valid\0",
        "reduced-basis\0",
        "minimum-norm\0",
        "auto-meyer\0",
        "auto-averaged-gradient\0",
        "auto-fitting\0",
        "auto-fitting-2ring\0",
        "boundary\0",
        "near-boundary\0",
        "degenerate\0",
        "isolated\0",
        "non-manifold\0",
    ];
    let name = ALL
        .iter()
        .position(|&s| s as u8 == status)
        .map_or("unknown\0", |k| NAMES[k]);
    name.as_ptr().cast()
}

/// The message of the last failed call on this thread, `""` when the last call succeeded.
/// The pointer stays valid until the next `beltrami_` call on the same thread; do not free it.
#[no_mangle]
pub extern "C" fn beltrami_last_error_message() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}
