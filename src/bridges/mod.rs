//! Bridges to external C++ geometry libraries, each through its `-sys` crate (a `cxx` bridge)
//! only when its feature is on: [`opensubdiv`] (feature `opensubdiv`, crate `opensubdiv-sys`)
//! evaluates Loop limit surfaces and subdivides; [`openmesh`] (feature `openmesh`, crate
//! `openmesh-sys`) reads and writes every mesh format OpenMesh knows, with vertex properties in
//! `.om` files.
//!
//! Each module is a safe wrapper that checks its input, converts the C++ side's exceptions into
//! [`crate::Error`] naming what failed, and never panics. Calls into each library are serialised by
//! a lock: both keep process-wide state (OpenSubdiv's error callback, OpenMesh's reader and writer
//! singletons) that is not safe to use from several threads at once.

#[cfg(feature = "openmesh")]
pub mod openmesh;
#[cfg(feature = "opensubdiv")]
pub mod opensubdiv;
