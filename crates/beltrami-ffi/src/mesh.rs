//! Mesh handles: construction (which validates connectivity), read-back and one-rings.

use super::beltrami_status::{self, *};
use super::{
    boundary, disjoint, handle, input, non_null, optional_output, output, release, span_of,
    Failure, Input, Output,
};
use beltrami::mesh::{Topology, TriMesh};

/// A triangle mesh with its connectivity (opaque). Made by `beltrami_mesh_new`, released by
/// `beltrami_mesh_free`.
pub struct beltrami_mesh {
    pub(crate) mesh: TriMesh,
    pub(crate) topology: Topology,
    /// Which mesh, and which positions of it, this is: unique in the process, renewed whenever the
    /// positions change. Operators record it, so that one is never used with another mesh of the
    /// same size, or after the mesh moved.
    pub(crate) id: u64,
}

/// A fresh [`beltrami_mesh::id`].
fn next_mesh_id() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

impl beltrami_mesh {
    pub(crate) fn new(mesh: TriMesh) -> beltrami::Result<Self> {
        let topology = Topology::new(&mesh)?;
        Ok(Self {
            mesh,
            topology,
            id: next_mesh_id(),
        })
    }

    /// Replaces the mesh by `moved` (the same connectivity, new positions): operators assembled
    /// before no longer belong to it.
    pub(crate) fn set_moved(&mut self, moved: TriMesh) {
        self.mesh = moved;
        self.id = next_mesh_id();
    }
}

/// Builds a mesh from `coords` (x0 y0 z0 x1 …, `3·N` values) and `indices` (counter-clockwise
/// triangles, `3·F` values), checking indices and finiteness. Connectivity defects (non-manifold
/// vertices and edges, faces that disagree in orientation, duplicate faces) are not refused: they
/// are confined to the vertices they touch (status 20, non-manifold, in the fan-based operators)
/// and listed by `beltrami_mesh_defects`. On success `*out_mesh` receives a new handle.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH` (a length not a multiple of 3),
/// `BELTRAMI_INVALID_MESH` (the message names the face or vertex at fault).
///
/// # Safety
/// `coords` and `indices` must point to `coords_len` and `indices_len` readable elements.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_new(
    coords: *const f64,
    coords_len: usize,
    indices: *const u32,
    indices_len: usize,
    out_mesh: *mut *mut beltrami_mesh,
) -> beltrami_status {
    boundary(|| {
        non_null(out_mesh, "out_mesh")?;
        let coords = unsafe { input(coords, coords_len, None, "coords") }?;
        let indices = unsafe { input(indices, indices_len, None, "indices") }?;
        let mesh = beltrami_mesh::new(TriMesh::from_flat(coords, indices)?)?;
        unsafe { *out_mesh = Box::into_raw(Box::new(mesh)) };
        Ok(())
    })
}

/// Releases a mesh. NULL is accepted and ignored.
///
/// # Safety
/// `mesh` must be NULL or a handle from `beltrami_mesh_new` (or `beltrami_fill_holes`) not yet freed.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_free(mesh: *mut beltrami_mesh) {
    release(|| {
        if !mesh.is_null() {
            drop(unsafe { Box::from_raw(mesh) });
        }
    });
}

/// Number of vertices `N`.
///
/// # Safety
/// `mesh` must be a live handle; `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_vertex_count(
    mesh: *const beltrami_mesh,
    out: *mut usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        non_null(out, "out")?;
        unsafe { *out = mesh.mesh.vertex_count() };
        Ok(())
    })
}

/// Number of triangles `F`.
///
/// # Safety
/// `mesh` must be a live handle; `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_face_count(
    mesh: *const beltrami_mesh,
    out: *mut usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        non_null(out, "out")?;
        unsafe { *out = mesh.mesh.face_count() };
        Ok(())
    })
}

/// Copies the positions (`3·N` values, interleaved) into `out`.
///
/// # Safety
/// `mesh` must be a live handle; `out` must point to `out_len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_positions(
    mesh: *const beltrami_mesh,
    out: *mut f64,
    out_len: usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        let out = unsafe { output(out, out_len, 3 * mesh.mesh.vertex_count(), "out") }?;
        out.copy_from_slice(mesh.mesh.positions().as_flattened());
        Ok(())
    })
}

/// Copies the triangles (`3·F` indices) into `out`.
///
/// # Safety
/// `mesh` must be a live handle; `out` must point to `out_len` writable integers.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_faces(
    mesh: *const beltrami_mesh,
    out: *mut u32,
    out_len: usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        let out = unsafe { output(out, out_len, 3 * mesh.mesh.face_count(), "out") }?;
        out.copy_from_slice(mesh.mesh.faces().as_flattened());
        Ok(())
    })
}

/// Writes 1 for boundary vertices (open fan, or isolated) and 0 for interior ones (`N` values).
///
/// # Safety
/// `mesh` must be a live handle; `out` must point to `out_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_boundary_flags(
    mesh: *const beltrami_mesh,
    out: *mut u8,
    out_len: usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        let out = unsafe { output(out, out_len, mesh.mesh.vertex_count(), "out") }?;
        for (i, o) in out.iter_mut().enumerate() {
            *o = mesh.topology.is_boundary(i) as u8;
        }
        Ok(())
    })
}

/// The ordered one-rings: vertex `i`'s neighbours are `ring[offsets[i] .. offsets[i+1]]`, in an
/// order such that `(i, ring[k], ring[k+1])` are faces of the mesh with that orientation (cyclic at
/// interior vertices; an open fan at boundary ones, from the outgoing to the incoming boundary edge).
///
/// Two calls: with `offsets` and `ring` NULL, `*out_ring_len` receives the ring's total length;
/// then pass `offsets` of `N + 1` and `ring` of that length. Either buffer may be NULL to skip it.
///
/// # Safety
/// `mesh` must be a live handle; non-NULL buffers must hold their stated lengths;
/// `out_ring_len` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_one_rings(
    mesh: *const beltrami_mesh,
    offsets: *mut u32,
    offsets_len: usize,
    ring: *mut u32,
    ring_len: usize,
    out_ring_len: *mut usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        non_null(out_ring_len, "out_ring_len")?;
        let (all_offsets, all_ring) = mesh.topology.ring_arrays();
        let offsets = Output::check_optional(offsets, offsets_len, all_offsets.len(), "offsets")?;
        let ring = Output::check_optional(ring, ring_len, all_ring.len(), "ring")?;
        disjoint(&[span_of(&offsets), span_of(&ring)], &[])?;
        // SAFETY: checked above; validity is the caller's contract.
        let (offsets, ring) = unsafe { (offsets.map(|o| o.slice()), ring.map(|o| o.slice())) };
        if let Some(o) = offsets {
            o.copy_from_slice(all_offsets);
        }
        if let Some(r) = ring {
            r.copy_from_slice(all_ring);
        }
        unsafe { *out_ring_len = all_ring.len() };
        Ok(())
    })
}

/// One connectivity defect of a mesh (see `beltrami_mesh_defects`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct beltrami_defect {
    /// 1 non-manifold vertex, 2 non-manifold edge (three or more faces), 3 edge whose two faces
    /// traverse it the same way, 4 exact duplicate face (left out of every fan), 5 face repeating
    /// another with the opposite orientation.
    pub kind: u8,
    /// The vertex (1), the edge's lower end (2, 3), or the later face (4, 5).
    pub first: u64,
    /// The number of fans (1), the edge's higher end (2, 3), or the earlier face (4, 5).
    pub second: u64,
    /// The number of fans (1) or faces (2: on the edge; 3, 4, 5: two).
    pub count: u64,
}

/// The mesh's connectivity defects, ordered by the vertex that found them. Two calls: with `out`
/// NULL, `*out_count` receives their number; then pass `out` of that length.
///
/// # Safety
/// `mesh` must be a live handle; a non-NULL `out` must hold `out_len` elements; `out_count`
/// must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_defects(
    mesh: *const beltrami_mesh,
    out: *mut beltrami_defect,
    out_len: usize,
    out_count: *mut usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        non_null(out_count, "out_count")?;
        let defects = mesh.topology.defects();
        if let Some(out) = unsafe { optional_output(out, out_len, defects.len(), "out") }? {
            for (o, d) in out.iter_mut().zip(defects) {
                let (first, second, count) = d.elements();
                *o = beltrami_defect {
                    kind: d.code(),
                    first: first as u64,
                    second: second as u64,
                    count: count as u64,
                };
            }
        }
        unsafe { *out_count = defects.len() };
        Ok(())
    })
}

/// Writes 1 for non-manifold vertices (several fans, or an edge with three or more faces or with
/// faces that disagree in orientation) and 0 for the others (`N` values).
///
/// # Safety
/// `mesh` must be a live handle; `out` must point to `out_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn beltrami_mesh_non_manifold_flags(
    mesh: *const beltrami_mesh,
    out: *mut u8,
    out_len: usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        let out = unsafe { output(out, out_len, mesh.mesh.vertex_count(), "out") }?;
        out.fill(0);
        for v in mesh.topology.non_manifold_vertices() {
            out[v] = 1;
        }
        Ok(())
    })
}

/// Orients every connected component of the triangles `indices` consistently (closed components
/// outward), writing the triangles to `out_indices` (`3·F` values, the same faces, some with two
/// corners swapped) and the number of faces turned to `*out_flipped`, and the number of components
/// that cannot be oriented (left as they were) to `*out_non_orientable`. `out_indices` must not
/// overlap the inputs (`BELTRAMI_INVALID_OPTION`: orienting in place is refused).
///
/// # Safety
/// `coords`, `indices` and `out_indices` must hold their stated lengths; the out-pointers must be
/// writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_orient(
    coords: *const f64,
    coords_len: usize,
    indices: *const u32,
    indices_len: usize,
    out_indices: *mut u32,
    out_indices_len: usize,
    out_flipped: *mut usize,
    out_non_orientable: *mut usize,
) -> beltrami_status {
    boundary(|| {
        non_null(out_flipped, "out_flipped")?;
        non_null(out_non_orientable, "out_non_orientable")?;
        let coords = Input::check(coords, coords_len, None, "coords")?;
        let indices = Input::check(indices, indices_len, None, "indices")?;
        let out = Output::check(out_indices, out_indices_len, indices_len, "out_indices")?;
        disjoint(&[Some(out.span())], &[coords.span(), indices.span()])?;
        // SAFETY: checked above; validity is the caller's contract.
        let (coords, indices, out) = unsafe { (coords.slice(), indices.slice(), out.slice()) };
        let mesh = TriMesh::from_flat(coords, indices)?;
        let (oriented, report) = beltrami::mesh::repair::orient(&mesh);
        out.copy_from_slice(oriented.faces().as_flattened());
        unsafe {
            *out_flipped = report.flipped_faces.len();
            *out_non_orientable = report.non_orientable.len();
        }
        Ok(())
    })
}

pub(crate) fn invalid_option(message: impl Into<String>) -> Failure {
    Failure::new(BELTRAMI_INVALID_OPTION, message)
}
