//! Raw bindings to OpenSubdiv's Loop scheme over a [`cxx`] bridge: limit positions, tangents and
//! second derivatives at the base vertices (Far's `PrimvarRefinerReal::Limit`, Bfr's surfaces),
//! and uniform Loop subdivision (`Far::TopologyRefiner::RefineUniform`).
//!
//! Meshes go in as flat arrays, 3 coordinates per vertex and 3 vertex indices per triangle;
//! results come back in Rust-owned [`Vec`]s of the shared structs below. Every failure (bad arrays,
//! a topology Far rejects, with Far's own message) is a C++ exception, which arrives as
//! `Err(cxx::Exception)`.
//!
//! OpenSubdiv reports errors through a process-wide callback, which each call installs, so the
//! calls are `unsafe`: no two may run at once.
//!
//! The build script finds OpenSubdiv through pkg-config (`opensubdiv`), else under the prefix in
//! `OPENSUBDIV_DIR` (`include/` and `lib/` below it), else in the toolchain's default paths, and
//! passes the include directory to dependents as `DEP_OSDCPU_INCLUDE`.

// Each unsafe function's docs have a Safety section; clippy does not see docs through the macro.
#[allow(clippy::missing_safety_doc)]
#[cxx::bridge(namespace = "opensubdiv_sys")]
pub mod ffi {
    /// How the limit surface treats boundary vertices (`Sdc::Options::VtxBoundaryInterpolation`).
    #[derive(Debug)]
    #[repr(u8)]
    enum Boundary {
        /// `VTX_BOUNDARY_NONE`: boundary faces have no limit surface.
        None,
        /// `VTX_BOUNDARY_EDGE_ONLY`: boundary edges are sharp creases.
        EdgeOnly,
        /// `VTX_BOUNDARY_EDGE_AND_CORNER`: as `EdgeOnly`, and valence-2 boundary vertices are
        /// corners.
        EdgeAndCorner,
    }

    /// The limit surface at the base vertices, of the positions and of scalar fields.
    #[derive(Debug, Clone, PartialEq)]
    struct Limit {
        /// Limit positions, 3 per vertex.
        positions: Vec<f64>,
        /// First limit tangent (`tan1`), 3 per vertex.
        tangent1: Vec<f64>,
        /// Second limit tangent (`tan2`), 3 per vertex.
        tangent2: Vec<f64>,
        /// Limit values of the fields, interleaved as they came: `n_fields` per vertex.
        fields: Vec<f64>,
        /// Derivatives of the fields along the first tangent's parameter, interleaved.
        fields_d1: Vec<f64>,
        /// Derivatives of the fields along the second tangent's parameter, interleaved.
        fields_d2: Vec<f64>,
    }

    /// The limit surface to second order at every base vertex, in the parameterisation of one
    /// incident face (corner 0 at `(0, 0)`, 1 at `(1, 0)`, 2 at `(0, 1)`).
    #[derive(Debug, Clone, PartialEq)]
    struct Jets {
        /// 18 per vertex: P, Du, Dv, Duu, Duv, Dvv (zero where `kind` is 0).
        derivatives: Vec<f64>,
        /// Per vertex: 0 no incident face with a limit surface, 1 a regular face was used (its
        /// box-spline patch is exact), 2 an irregular one.
        kind: Vec<u8>,
    }

    /// One level of a Loop hierarchy.
    #[derive(Debug, Clone, PartialEq)]
    struct Level {
        /// Control points, 3 coordinates per vertex.
        positions: Vec<f64>,
        /// Triangles, 3 vertex indices each.
        faces: Vec<u32>,
    }

    unsafe extern "C++" {
        include!("opensubdiv-sys/include/opensubdiv_bridge.h");

        /// Limit positions and tangents at the base vertices, and limit values and derivatives of
        /// `n_fields` scalar fields given interleaved (`fields[v * n_fields + k]`, at most 1024).
        ///
        /// # Safety
        /// Not concurrently with another call of this crate (Far's error callback is global).
        unsafe fn limit(
            positions: &[f64],
            faces: &[u32],
            boundary: Boundary,
            fields: &[f64],
            n_fields: usize,
        ) -> Result<Limit>;

        /// Position, first and second derivatives of the limit surface at every base vertex,
        /// from Bfr on one incident face (a regular one where there is one).
        ///
        /// # Safety
        /// As [`limit`].
        unsafe fn limit_jets(positions: &[f64], faces: &[u32], boundary: Boundary) -> Result<Jets>;

        /// Uniform Loop subdivision, `levels` times (at most 8): every level, element 0 being the
        /// input. The vertices of level `l` come first at level `l + 1`.
        ///
        /// # Safety
        /// As [`limit`].
        unsafe fn subdivide(
            positions: &[f64],
            faces: &[u32],
            boundary: Boundary,
            levels: u32,
        ) -> Result<Vec<Level>>;
    }
}
