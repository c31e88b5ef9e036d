//! Raw bindings to OpenMesh's triangle mesh and file readers and writers, over a [`cxx`] bridge.
//!
//! [`ffi::Mesh`] is OpenMesh's `TriMesh_ArrayKernelT` with double-precision points, owned from Rust
//! through a [`cxx::UniquePtr`]. Meshes go in and out as flat arrays: 3 coordinates per vertex,
//! 3 vertex indices per triangle. Every failure on the C++ side (a rejected face, an unreadable
//! file, a missing property) is a C++ exception, which arrives as `Err(cxx::Exception)` carrying
//! its message.
//!
//! Reading and writing go through OpenMesh's IO manager, a process-wide singleton with state, so
//! [`ffi::read_mesh`] and [`ffi::write_mesh`] are `unsafe`: no two such calls may run at once.
//! Everything else works on one mesh only.
//!
//! The build script finds OpenMesh through pkg-config (`openmesh`), else under the prefix in
//! `OPENMESH_DIR` (`include/` and `lib/` below it), else in the toolchain's default paths, and
//! passes the include directory to dependents as `DEP_OPENMESHCORE_INCLUDE`.

// Each unsafe function's docs have a Safety section; clippy does not see docs through the macro.
#[allow(clippy::missing_safety_doc)]
#[cxx::bridge(namespace = "openmesh_sys")]
pub mod ffi {
    unsafe extern "C++" {
        include!("openmesh-sys/include/openmesh_bridge.h");

        /// OpenMesh's triangle mesh (`TriMesh_ArrayKernelT`) with `Vec3d` points.
        type Mesh;

        /// A mesh with the given vertices (3 coordinates each) and triangles (3 indices each).
        /// Fails naming the first face OpenMesh rejects: an index out of range, or a face that
        /// would make the mesh non-manifold.
        fn new_mesh(positions: &[f64], faces: &[u32]) -> Result<UniquePtr<Mesh>>;

        /// Reads any format OpenMesh knows, chosen by the file's extension (OBJ, OFF, PLY, STL,
        /// OM). Polygons are split into triangle fans; faces that would make the mesh
        /// non-manifold are dropped by OpenMesh.
        ///
        /// # Safety
        /// Not concurrently with another [`read_mesh`] or [`write_mesh`] (OpenMesh's IO manager
        /// is a process-wide singleton).
        unsafe fn read_mesh(path: &str) -> Result<UniquePtr<Mesh>>;

        /// Writes `mesh` in the format of the path's extension; `binary` picks the binary variant
        /// where the format has one (PLY, STL, OM). The OBJ, OFF, PLY and STL writers store
        /// single-precision coordinates, `.om` keeps doubles. Persistent vertex properties are
        /// stored by the `.om` and PLY writers.
        ///
        /// # Safety
        /// As [`read_mesh`].
        unsafe fn write_mesh(mesh: &Mesh, path: &str, binary: bool) -> Result<()>;

        /// Vertex positions, 3 per vertex, in OpenMesh's vertex order.
        fn positions(mesh: &Mesh) -> Vec<f64>;

        /// Triangles, 3 vertex indices each.
        fn faces(mesh: &Mesh) -> Vec<u32>;

        /// Whether the mesh has a double-valued vertex property called `name`.
        fn has_vertex_scalar(mesh: &Mesh, name: &str) -> Result<bool>;

        /// The double-valued vertex property called `name`, one value per vertex; fails when
        /// there is none.
        fn vertex_scalar(mesh: &Mesh, name: &str) -> Result<Vec<f64>>;

        /// Adds a persistent double vertex property (one value per vertex). Fails for a name of
        /// the form `x:…` (OpenMesh's standard properties, which the `.om` writer skips), a name
        /// in use, or the wrong number of values.
        fn add_vertex_scalar(mesh: Pin<&mut Mesh>, name: &str, values: &[f64]) -> Result<()>;
    }
}
