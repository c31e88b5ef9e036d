//! Bridges to external C++ geometry libraries, compiled by the build script from `cpp/bridges/`
//! only when their feature is on: [`opensubdiv`] (feature `opensubdiv`, links `osdCPU`) evaluates
//! Loop limit surfaces and subdivides; [`openmesh`] (feature `openmesh`, links `OpenMeshCore`)
//! reads and writes every mesh format OpenMesh knows, with vertex properties in `.om` files.
//!
//! Each bridge is a thin `extern "C"` layer (private) under a safe wrapper that checks its input,
//! converts failures into [`crate::Error`] and never panics. Calls into each library are serialised
//! by a lock: both keep process-wide state (OpenSubdiv's error callback, OpenMesh's reader and
//! writer singletons) that is not safe to use from several threads at once.

#[cfg(feature = "openmesh")]
pub mod openmesh;
#[cfg(feature = "opensubdiv")]
pub mod opensubdiv;

use std::ffi::{c_char, CStr};

/// Size of the buffers that receive a library's error message.
#[allow(dead_code)]
const MESSAGE_LEN: usize = 512;

/// The NUL-terminated message a bridge wrote into `buffer`.
#[allow(dead_code)]
fn message(buffer: &[c_char]) -> String {
    if !buffer.contains(&0) {
        return String::from("(no message)");
    }
    // SAFETY: the buffer holds a NUL (checked above), so the C string ends inside it.
    unsafe { CStr::from_ptr(buffer.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}
