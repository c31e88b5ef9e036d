//! # beltrami
//!
//! Discrete Laplace–Beltrami operators on triangle meshes: the classic ones (umbrella Δ¹, Mayer Δ²,
//! Desbrun Δ³, Meyer Δ⁴) and Guoliang Xu's convergent ones (indirect Δᴬ, Δᴸ on the gradients ∇ᴬ, ∇ᴸ;
//! direct Δᴰ; quadratic fitting Δᶠ), from *Convergent Discrete Laplace–Beltrami Operators over
//! Triangular Surfaces*. Each is assembled once into a sparse matrix; curvature, flows, fairing and the
//! C ABI are built on "assemble `L`, apply it".
//!
//! Layers go one way: [`sparse`] (sparse algebra) and [`geometry`] → [`mesh`] (connectivity) →
//! [`operator`] → [`curvature`] → [`flow`], [`fairing`]; [`io`] beside them (`scripts/check-layers`
//! checks it). The C ABI (`beltrami-ffi`), the command-line program
//! (`beltrami-cli`) and the paper's experiment (`beltrami-paper`) are crates of their own on top.
//!
//! ```
//! use beltrami::{assemble, curvature, Scheme, Topology};
//! let mesh = beltrami::shapes::icosphere(2.0, 3);
//! let topology = Topology::new(&mesh)?;
//! let op = assemble(&mesh, &topology, Scheme::Meyer)?;
//! let h = curvature::mean_curvature(&mesh, &topology, &op)?;
//! // H = (κ₁+κ₂)/2 = 1/r on a sphere of radius 2.
//! assert!((h[0] - 0.5).abs() < 0.01);
//! # Ok::<(), beltrami::Error>(())
//! ```
#![deny(missing_docs)]

#[cfg(any(feature = "opensubdiv", feature = "openmesh"))]
pub mod bridges;
pub mod curvature;
pub mod error;
pub mod fairing;
pub mod flow;
pub mod geometry;
#[cfg(feature = "io")]
pub mod io;
mod memory;
pub mod mesh;
pub mod operator;
pub mod shapes;
pub mod sparse;
pub mod surface;

pub use error::{Error, Result};
pub use mesh::{Topology, TriMesh};
pub use operator::{assemble, Operator, Scheme, SparseMatrix, VertexStatus};
pub use surface::Surface;

/// The README's Rust examples, compiled and run as doc tests so they cannot drift.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The Rust examples of `docs/conventions.md`, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../docs/conventions.md")]
pub struct ConventionsDoctests;
