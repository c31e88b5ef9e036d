//! Mesh handles: construction (which validates connectivity), read-back and one-rings.

use super::beltrami_status::{self, *};
use super::{boundary, handle, input, non_null, optional_output, output, release, Failure};
use crate::mesh::{Topology, TriMesh};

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
    pub(crate) fn new(mesh: TriMesh) -> crate::Result<Self> {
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
/// triangles, `3·F` values), checking indices, finiteness, manifoldness and orientation.
/// On success `*out_mesh` receives a new handle.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH` (a length not a multiple of 3),
/// `BELTRAMI_INVALID_MESH` (the message names the face, edge or vertex at fault).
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
        let offsets =
            unsafe { optional_output(offsets, offsets_len, all_offsets.len(), "offsets") }?;
        let ring = unsafe { optional_output(ring, ring_len, all_ring.len(), "ring") }?;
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

pub(crate) fn invalid_option(message: impl Into<String>) -> Failure {
    Failure::new(BELTRAMI_INVALID_OPTION, message)
}
