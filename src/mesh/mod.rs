//! Triangle meshes: positions and faces ([`TriMesh`]), their connectivity ([`Topology`]) and
//! the checks that find what is wrong with them ([`validate`]).
//!
//! Storage follows the crate-wide rule: indices are `u32` (memory bandwidth is the limit), positions
//! `f64`, and `usize` at the API's edges.

pub mod measure;
pub mod repair;
mod topology;
mod validate;

pub use topology::{Defect, Fan, Topology, NO_VERTEX};
pub use validate::{validate, Finding, Severity};

use crate::error::{Error, Result};

/// A triangle mesh: vertex positions and counter-clockwise triangles (outward normals by the right-hand rule).
///
/// Construction checks what every computation relies on: the mesh is not empty, every index is in range,
/// no face repeats a vertex and every coordinate is finite. Connectivity (manifoldness, orientation) is
/// checked when a [`Topology`] is built, geometry (zero-area faces) by [`TriMesh::check_geometry`].
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    /// [`connectivity_fingerprint`] of the faces, which never change after construction.
    connectivity: u64,
}

impl TriMesh {
    /// Builds a mesh from positions and triangles.
    ///
    /// # Errors
    /// [`Error::EmptyMesh`], [`Error::IndexOutOfBounds`], [`Error::RepeatedVertex`],
    /// [`Error::NonFiniteCoordinate`].
    ///
    /// # Examples
    /// ```
    /// let mesh = beltrami::TriMesh::new(
    ///     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    ///     vec![[0, 1, 2]],
    /// )?;
    /// assert_eq!(mesh.face_count(), 1);
    /// # Ok::<(), beltrami::Error>(())
    /// ```
    pub fn new(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Result<Self> {
        if positions.is_empty() || faces.is_empty() {
            return Err(Error::EmptyMesh {
                vertices: positions.len(),
                faces: faces.len(),
            });
        }
        if positions.len() > (u32::MAX - 1) as usize {
            return Err(Error::InvalidOption {
                name: "mesh size",
                message: format!("{} vertices exceed the u32 index range", positions.len()),
            });
        }
        let n = positions.len();
        for (f, tri) in faces.iter().enumerate() {
            for &v in tri {
                if v as usize >= n {
                    return Err(Error::IndexOutOfBounds {
                        face: f,
                        vertex: v as usize,
                        vertex_count: n,
                    });
                }
            }
            if tri[0] == tri[1] || tri[0] == tri[2] {
                return Err(Error::RepeatedVertex {
                    face: f,
                    vertex: tri[0] as usize,
                });
            }
            if tri[1] == tri[2] {
                return Err(Error::RepeatedVertex {
                    face: f,
                    vertex: tri[1] as usize,
                });
            }
        }
        check_finite(&positions)?;
        let connectivity = connectivity_fingerprint(positions.len(), &faces);
        Ok(Self {
            positions,
            faces,
            connectivity,
        })
    }

    /// Builds a mesh from flat arrays: `3·N` coordinates and `3·F` indices (the C ABI's layout).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when a length is not a multiple of three, and those of [`TriMesh::new`].
    pub fn from_flat(coordinates: &[f64], indices: &[u32]) -> Result<Self> {
        if coordinates.len() % 3 != 0 {
            return Err(Error::LengthMismatch {
                what: "coordinates",
                expected: coordinates.len() / 3 * 3,
                found: coordinates.len(),
            });
        }
        if indices.len() % 3 != 0 {
            return Err(Error::LengthMismatch {
                what: "indices",
                expected: indices.len() / 3 * 3,
                found: indices.len(),
            });
        }
        let positions = coordinates
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let faces = indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        Self::new(positions, faces)
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Triangles as vertex indices, counter-clockwise.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// Replaces the positions, keeping the connectivity (what a flow does every step).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when the count differs, [`Error::NonFiniteCoordinate`].
    pub fn set_positions(&mut self, positions: Vec<[f64; 3]>) -> Result<()> {
        if positions.len() != self.positions.len() {
            return Err(Error::LengthMismatch {
                what: "positions",
                expected: self.positions.len(),
                found: positions.len(),
            });
        }
        check_finite(&positions)?;
        self.positions = positions;
        Ok(())
    }

    /// A fingerprint of the vertex count and the faces (equal meshes have equal ones). A
    /// [`Topology`] records its mesh's, so that it is refused with another mesh's positions.
    pub fn connectivity_fingerprint(&self) -> u64 {
        self.connectivity
    }

    /// Consumes the mesh, giving back its arrays.
    pub fn into_parts(self) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        (self.positions, self.faces)
    }

    /// Area of face `f`.
    pub fn face_area(&self, f: usize) -> f64 {
        let [a, b, c] = self.faces[f];
        crate::geometry::triangle_area(
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        )
    }

    /// Fails on the first face of zero area.
    ///
    /// "Zero" is relative: a face whose doubled area is below `1e-14` times its longest edge squared
    /// cannot give a finite cotangent or normal.
    ///
    /// # Errors
    /// [`Error::DegenerateTriangle`].
    pub fn check_geometry(&self) -> Result<()> {
        for f in 0..self.faces.len() {
            if self.is_degenerate(f) {
                return Err(Error::DegenerateTriangle { face: f });
            }
        }
        Ok(())
    }

    /// Whether face `f` is degenerate in the sense of [`TriMesh::check_geometry`].
    pub fn is_degenerate(&self, f: usize) -> bool {
        let [a, b, c] = self.faces[f].map(|v| self.positions[v as usize]);
        crate::geometry::is_degenerate(a, b, c)
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn bounding_box(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }
}

/// A 64-bit hash of the vertex count and every face in order. It tells a topology's mesh from
/// another by mistake (not from an adversary). Chunks hash in parallel, then fold in order, so it
/// costs a small fraction of building the topology.
fn connectivity_fingerprint(vertex_count: usize, faces: &[[u32; 3]]) -> u64 {
    use rayon::prelude::*;
    const MIX: u64 = 0x9E37_79B9_7F4A_7C15;
    const CHUNK: usize = 1 << 16;
    let mix = |h: u64, x: u64| (h ^ x).wrapping_mul(MIX).rotate_left(29);
    let hash_chunk = |chunk: &[[u32; 3]]| {
        chunk.iter().fold(0, |h, t| {
            let h = mix(h, u64::from(t[0]) | (u64::from(t[1]) << 32));
            mix(h, u64::from(t[2]))
        })
    };
    let seed = mix(vertex_count as u64, faces.len() as u64);
    // One chunk is hashed where it is: a small mesh does not start the thread pool.
    if faces.len() <= CHUNK {
        return mix(seed, hash_chunk(faces));
    }
    let chunks: Vec<u64> = faces.par_chunks(CHUNK).map(hash_chunk).collect();
    chunks.into_iter().fold(seed, mix)
}

fn check_finite(positions: &[[f64; 3]]) -> Result<()> {
    match positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        Some(v) => Err(Error::NonFiniteCoordinate { vertex: v }),
        None => Ok(()),
    }
}

/// The key of the unordered vertex pair `{a, b}`: both directions of an edge give the same key, so
/// sorting half-edges by it groups each edge's half-edges.
#[inline]
pub(crate) fn edge_key(a: u32, b: u32) -> u64 {
    (u64::from(a.min(b)) << 32) | u64::from(a.max(b))
}

/// The runs of consecutive items of `sorted` with the same `key`, as index ranges, in order.
pub(crate) fn equal_runs<'a, T, K: PartialEq>(
    sorted: &'a [T],
    key: impl Fn(&T) -> K + 'a,
) -> impl Iterator<Item = std::ops::Range<usize>> + 'a {
    let mut start = 0;
    std::iter::from_fn(move || {
        if start >= sorted.len() {
            return None;
        }
        let run_key = key(&sorted[start]);
        let end = sorted[start + 1..]
            .iter()
            .position(|item| key(item) != run_key)
            .map_or(sorted.len(), |len| start + 1 + len);
        let run = start..end;
        start = end;
        Some(run)
    })
}
