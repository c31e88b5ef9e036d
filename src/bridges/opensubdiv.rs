//! OpenSubdiv's Loop limit surface, as an independent check of ∇ᴸ (Section 4.2) and as the source
//! of Loop subdivision hierarchies.
//!
//! * [`limit`]: limit positions and both limit tangents at the base vertices, of the positions and of
//!   scalar fields, from `Far::PrimvarRefinerReal<double>::Limit` on the unrefined mesh (level 0
//!   has full topology, which is all the limit masks need).
//! * [`limit_jets`]: position, first and second derivatives of the limit surface at every vertex,
//!   from `Bfr::Surface<double>` (exact box-spline patches on regular faces), hence the limit
//!   surface's curvature.
//! * [`subdivide`]: uniform Loop subdivision (`Far::TopologyRefiner::RefineUniform`), every level.
//!
//! OpenSubdiv's tangents at an interior vertex of valence `n` are `Σ_j cos(2πj/n) p_j` and
//! `Σ_j sin(2πj/n) p_j` (valence 6 uses the same values, written as constants); Xu's `t̃₁, t̃₂`
//! are the same pair times an invertible 2×2 matrix, so the gradient `[T₁ T₂] G⁻¹ [F₁ F₂]ᵀ`
//! ([`gradient`]) agrees with ∇ᴸ to rounding. The boundary rule is explicit
//! ([`BoundaryInterpolation`]); the Far and Bfr parameterisation of a triangle puts corner 0 at
//! `(0, 0)`, corner 1 at `(1, 0)` and corner 2 at `(0, 1)`.
//!
//! Cost: linear in the mesh size for every call; `subdivide` quadruples the faces per level.

use std::fmt::Display;
use std::sync::Mutex;

use opensubdiv_sys::ffi;

use crate::error::{Error, Result};
use crate::geometry::{cross, dot, norm, scale};
use crate::mesh::TriMesh;

/// OpenSubdiv keeps its error callback process-wide; calls are serialised.
static LOCK: Mutex<()> = Mutex::new(());

/// How the Loop limit surface treats boundary vertices (`Sdc::Options::VtxBoundaryInterpolation`).
/// Interior vertices are unaffected: their limit masks use their own one-ring only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BoundaryInterpolation {
    /// `VTX_BOUNDARY_NONE`: boundary faces have no limit surface.
    None,
    /// `VTX_BOUNDARY_EDGE_ONLY`: boundary edges are sharp creases, the limit boundary is the
    /// cubic B-spline of the boundary polygon (the classic Loop boundary rule). The default.
    #[default]
    EdgeOnly,
    /// `VTX_BOUNDARY_EDGE_AND_CORNER`: as `EdgeOnly`, and valence-2 boundary vertices are corners.
    EdgeAndCorner,
}

impl BoundaryInterpolation {
    fn rule(self) -> ffi::Boundary {
        match self {
            BoundaryInterpolation::None => ffi::Boundary::None,
            BoundaryInterpolation::EdgeOnly => ffi::Boundary::EdgeOnly,
            BoundaryInterpolation::EdgeAndCorner => ffi::Boundary::EdgeAndCorner,
        }
    }
}

/// The limit value and its two derivatives (along OpenSubdiv's two limit tangents) of one scalar
/// field, per base vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldLimit {
    /// Limit value at each vertex.
    pub value: Vec<f64>,
    /// Derivative along the first limit tangent's parameter.
    pub d1: Vec<f64>,
    /// Derivative along the second limit tangent's parameter.
    pub d2: Vec<f64>,
}

/// What [`limit`] returns: per base vertex, the limit position, both limit tangents, and for each
/// input field its [`FieldLimit`].
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// Limit positions.
    pub positions: Vec<[f64; 3]>,
    /// First limit tangent (OpenSubdiv's `tan1`).
    pub tangent1: Vec<[f64; 3]>,
    /// Second limit tangent (`tan2`); `tangent1 × tangent2` is the outward normal on an outward
    /// oriented mesh.
    pub tangent2: Vec<[f64; 3]>,
    /// One entry per input field, in order.
    pub fields: Vec<FieldLimit>,
}

/// Limit positions and tangents of `mesh` and of the scalar `fields` (one value per vertex each)
/// at the base vertices.
///
/// # Errors
/// [`Error::LengthMismatch`] when a field has the wrong length, [`Error::NonFiniteCoordinate`] for a
/// non-finite field value (naming its vertex), [`Error::External`] when OpenSubdiv rejects the
/// topology.
pub fn limit(mesh: &TriMesh, boundary: BoundaryInterpolation, fields: &[&[f64]]) -> Result<Limit> {
    let n = mesh.vertex_count();
    for f in fields {
        check_field(f, n)?;
    }
    let nf = fields.len();
    // Fields go to OpenSubdiv interleaved per vertex, as one primvar of dimension `nf`.
    let mut interleaved = vec![0.0; n * nf];
    for (k, f) in fields.iter().enumerate() {
        for (v, &x) in f.iter().enumerate() {
            interleaved[v * nf + k] = x;
        }
    }
    let (pos, idx) = flat(mesh);
    let limit = {
        let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: OpenSubdiv is only called under LOCK.
        unsafe { ffi::limit(&pos, &idx, boundary.rule(), &interleaved, nf) }.map_err(external)?
    };
    let split = |a: &[f64], k: usize| (0..n).map(|v| a[v * nf + k]).collect::<Vec<f64>>();
    Ok(Limit {
        positions: triples(&limit.positions),
        tangent1: triples(&limit.tangent1),
        tangent2: triples(&limit.tangent2),
        fields: (0..nf)
            .map(|k| FieldLimit {
                value: split(&limit.fields, k),
                d1: split(&limit.fields_d1, k),
                d2: split(&limit.fields_d2, k),
            })
            .collect(),
    })
}

/// The surface gradient `[T₁ T₂] G⁻¹ [F₁ F₂]ᵀ` (G the Gram matrix of the tangents) of a field with
/// derivatives `d1, d2` along the tangents `t1, t2`; `None` when the tangents are (nearly) parallel.
pub fn gradient(t1: [f64; 3], t2: [f64; 3], d1: f64, d2: f64) -> Option<[f64; 3]> {
    let (g11, g12, g22) = (dot(t1, t1), dot(t1, t2), dot(t2, t2));
    let det = g11 * g22 - g12 * g12;
    if !(det > 1e-300 && det > 1e-14 * g11 * g22) {
        return None;
    }
    let a = (g22 * d1 - g12 * d2) / det;
    let b = (g11 * d2 - g12 * d1) / det;
    Some([
        a * t1[0] + b * t2[0],
        a * t1[1] + b * t2[1],
        a * t1[2] + b * t2[2],
    ])
}

/// The limit surface to second order at a vertex: position and derivatives in the parameterisation
/// of one incident face (its corner at the vertex).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceJet {
    /// Limit position.
    pub p: [f64; 3],
    /// ∂/∂u.
    pub du: [f64; 3],
    /// ∂/∂v.
    pub dv: [f64; 3],
    /// ∂²/∂u².
    pub duu: [f64; 3],
    /// ∂²/∂u∂v.
    pub duv: [f64; 3],
    /// ∂²/∂v².
    pub dvv: [f64; 3],
    /// Whether the face used is regular (a box-spline patch, evaluated exactly); otherwise Bfr's
    /// representation of an irregular face, exact away from its extraordinary corner.
    pub regular: bool,
}

impl SurfaceJet {
    /// Unit normal `du × dv / ‖du × dv‖` (outward on an outward oriented mesh).
    pub fn normal(&self) -> [f64; 3] {
        let n = cross(self.du, self.dv);
        scale(n, 1.0 / norm(n))
    }

    /// `κ₁ + κ₂` for the normal [`SurfaceJet::normal`]: `(EN − 2FM + GL)/(EG − F²)` from the two
    /// fundamental forms (negative where the surface bends away from the normal, e.g. on a sphere
    /// with outward normal).
    pub fn curvature_sum(&self) -> f64 {
        let n = self.normal();
        let (e, f, g) = (
            dot(self.du, self.du),
            dot(self.du, self.dv),
            dot(self.dv, self.dv),
        );
        let (l, m, nn) = (dot(n, self.duu), dot(n, self.duv), dot(n, self.dvv));
        (e * nn - 2.0 * f * m + g * l) / (e * g - f * f)
    }

    /// The exact Laplace–Beltrami operator of the position, `Δx = (κ₁+κ₂)·n` in this jet's
    /// signed form (equal to the crate's `−(κ₁+κ₂) n_out` for the outward normal).
    pub fn laplacian_of_position(&self) -> [f64; 3] {
        scale(self.normal(), self.curvature_sum())
    }
}

/// Limit position, first and second derivatives of the limit surface at every vertex (`None` for a
/// vertex without a face with a limit surface).
///
/// # Errors
/// [`Error::External`] when OpenSubdiv rejects the topology or cannot build a face's surface.
pub fn limit_jets(
    mesh: &TriMesh,
    boundary: BoundaryInterpolation,
) -> Result<Vec<Option<SurfaceJet>>> {
    let n = mesh.vertex_count();
    let (pos, idx) = flat(mesh);
    let jets = {
        let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: OpenSubdiv is only called under LOCK.
        unsafe { ffi::limit_jets(&pos, &idx, boundary.rule()) }.map_err(external)?
    };
    let at = |v: usize, k: usize| {
        let o = 18 * v + 3 * k;
        let d = &jets.derivatives;
        [d[o], d[o + 1], d[o + 2]]
    };
    Ok((0..n)
        .map(|v| match jets.kind[v] {
            0 => None,
            k => Some(SurfaceJet {
                p: at(v, 0),
                du: at(v, 1),
                dv: at(v, 2),
                duu: at(v, 3),
                duv: at(v, 4),
                dvv: at(v, 5),
                regular: k == 1,
            }),
        })
        .collect())
}

/// Uniform Loop subdivision of `mesh`, `levels` times: element 0 is `mesh` itself, element `l` the
/// control mesh after `l` refinements (vertex positions, not their limit points). Orientation is
/// preserved; the vertices of level `l` come first at level `l + 1`.
///
/// # Errors
/// [`Error::InvalidOption`] for more than 8 levels or a result beyond the index range,
/// [`Error::External`] when OpenSubdiv rejects the topology.
pub fn subdivide(
    mesh: &TriMesh,
    boundary: BoundaryInterpolation,
    levels: usize,
) -> Result<Vec<TriMesh>> {
    if levels > 8 || (mesh.face_count() as u128) << (2 * levels.min(8)) > (i32::MAX / 4) as u128 {
        return Err(Error::InvalidOption {
            name: "levels",
            message: format!(
                "{levels} Loop levels of {} faces exceed the supported size (at most 8 levels)",
                mesh.face_count()
            ),
        });
    }
    let (pos, idx) = flat(mesh);
    let hierarchy = {
        let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: OpenSubdiv is only called under LOCK.
        unsafe { ffi::subdivide(&pos, &idx, boundary.rule(), levels as u32) }.map_err(external)?
    };
    let mut meshes = Vec::with_capacity(levels + 1);
    meshes.push(mesh.clone());
    for level in hierarchy.iter().skip(1) {
        let faces = level
            .faces
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        meshes.push(TriMesh::new(triples(&level.positions), faces)?);
    }
    Ok(meshes)
}

fn check_field(f: &[f64], n: usize) -> Result<()> {
    if f.len() != n {
        return Err(Error::LengthMismatch {
            what: "scalar field",
            expected: n,
            found: f.len(),
        });
    }
    if let Some(vertex) = f.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFiniteCoordinate { vertex });
    }
    Ok(())
}

fn flat(mesh: &TriMesh) -> (Vec<f64>, Vec<u32>) {
    (
        mesh.positions().iter().flatten().copied().collect(),
        mesh.faces().iter().flatten().copied().collect(),
    )
}

fn triples(a: &[f64]) -> Vec<[f64; 3]> {
    a.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

fn external(exception: impl Display) -> Error {
    Error::External {
        library: "OpenSubdiv",
        message: exception.to_string(),
    }
}
