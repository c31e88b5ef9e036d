//! What the fuzz targets share: small meshes made from arbitrary bytes, and the checks every
//! operator must pass on them.
//!
//! Arbitrary index and coordinate arrays almost never make a manifold mesh, so [`SmallMesh`] starts
//! from one of the crate's shapes (or, sometimes, from raw arrays) and then lets the fuzzer damage
//! it: move, collapse and rescale vertices, delete and flip faces. That reaches the interesting
//! cases (holes, slivers, coincident vertices, valence 3, extreme scales, bow-ties) while most
//! inputs still get past `Topology::new`.

use arbitrary::{Arbitrary, Unstructured};
use beltrami::{shapes, Operator, TriMesh};

/// The largest mesh the structured targets build, so that every input runs in milliseconds.
pub const MAX_VERTICES: usize = 160;

/// A shape of the crate to start from.
#[derive(Debug, Arbitrary)]
pub enum Base {
    /// A `(nx+2) × (ny+2)` planar grid (boundary all round).
    Grid { nx: u8, ny: u8 },
    /// One vertex of valence `3 + valence % 14` with its ring, lifted by `height`.
    Fan { valence: u8, height: i8 },
    /// The icosahedron or its first subdivision.
    Icosphere { level: bool },
    /// A torus with `3 + nu % 8` × `3 + nv % 8` vertices.
    Torus { nu: u8, nv: u8 },
    /// An open cone.
    Cone { segments: u8, rings: u8 },
    /// A closed bipyramid (two vertices of high valence).
    Bipyramid { segments: u8 },
    /// Raw arrays: indices taken modulo one more than the vertex count, so some are out of range.
    Raw {
        positions: Vec<[f64; 3]>,
        faces: Vec<[u16; 3]>,
    },
}

/// Damage done to the base shape.
#[derive(Debug, Arbitrary)]
pub enum Edit {
    /// Moves a vertex by `offset / 64` of the unit length.
    Jitter { vertex: u16, offset: [i8; 3] },
    /// Puts a vertex exactly on another (zero-length edges, zero-area faces).
    Collapse { vertex: u16, onto: u16 },
    /// Moves a vertex nearly onto another (slivers).
    Approach {
        vertex: u16,
        onto: u16,
        exponent: u8,
    },
    /// Scales one axis of the whole mesh by `2^exponent` (anisotropy, flattening, huge and tiny meshes).
    ScaleAxis { axis: u8, exponent: i16 },
    /// Deletes a face (holes, isolated vertices, bow-ties).
    DeleteFace { face: u16 },
    /// Reverses a face (inconsistent orientation).
    FlipFace { face: u16 },
    /// Sets one coordinate to an arbitrary value (NaN, infinities, subnormals).
    SetCoordinate { vertex: u16, axis: u8, value: f64 },
}

/// A small mesh for the structured targets: a base shape and a few edits.
#[derive(Debug, Arbitrary)]
pub struct SmallMesh {
    /// Where it starts.
    pub base: Base,
    /// What is done to it, in order (at most 16 are applied).
    pub edits: Vec<Edit>,
}

impl SmallMesh {
    /// The position and face arrays, before any validation.
    pub fn arrays(&self) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let (mut positions, mut faces) = match &self.base {
            Base::Grid { nx, ny } => {
                shapes::grid(2 + (*nx as usize % 9), 2 + (*ny as usize % 9)).into_parts()
            }
            Base::Fan { valence, height } => {
                shapes::fan(3 + *valence as usize % 14, f64::from(*height) / 32.0).into_parts()
            }
            Base::Icosphere { level } => shapes::icosphere(1.0, usize::from(*level)).into_parts(),
            Base::Torus { nu, nv } => {
                shapes::torus(2.0, 0.7, 3 + *nu as usize % 8, 3 + *nv as usize % 8).into_parts()
            }
            Base::Cone { segments, rings } => {
                shapes::cone(3 + *segments as usize % 12, 1 + *rings as usize % 3, 1.0).into_parts()
            }
            Base::Bipyramid { segments } => {
                shapes::bipyramid(3 + *segments as usize % 20).into_parts()
            }
            Base::Raw { positions, faces } => {
                let positions: Vec<[f64; 3]> =
                    positions.iter().take(MAX_VERTICES).copied().collect();
                let modulus = positions.len() as u32 + 1;
                let faces = faces
                    .iter()
                    .take(2 * MAX_VERTICES)
                    .map(|f| f.map(|v| u32::from(v) % modulus))
                    .collect();
                (positions, faces)
            }
        };
        for edit in self.edits.iter().take(16) {
            apply_edit(&mut positions, &mut faces, edit);
        }
        (positions, faces)
    }

    /// The mesh, if the arrays make one.
    pub fn mesh(&self) -> Option<TriMesh> {
        let (positions, faces) = self.arrays();
        TriMesh::new(positions, faces).ok()
    }
}

fn apply_edit(positions: &mut [[f64; 3]], faces: &mut Vec<[u32; 3]>, edit: &Edit) {
    let n = positions.len();
    let vertex = |v: u16| (n > 0).then(|| v as usize % n);
    match *edit {
        Edit::Jitter { vertex: v, offset } => {
            if let Some(v) = vertex(v) {
                for k in 0..3 {
                    positions[v][k] += f64::from(offset[k]) / 64.0;
                }
            }
        }
        Edit::Collapse { vertex: v, onto } => {
            if let (Some(v), Some(onto)) = (vertex(v), vertex(onto)) {
                positions[v] = positions[onto];
            }
        }
        Edit::Approach {
            vertex: v,
            onto,
            exponent,
        } => {
            if let (Some(v), Some(onto)) = (vertex(v), vertex(onto)) {
                let t = 2f64.powi(-i32::from(exponent % 60));
                let (p, q) = (positions[v], positions[onto]);
                positions[v] = [0, 1, 2].map(|k| q[k] + t * (p[k] - q[k]));
            }
        }
        Edit::ScaleAxis { axis, exponent } => {
            let s = 2f64.powi(i32::from(exponent % 1100));
            for p in positions.iter_mut() {
                p[axis as usize % 3] *= s;
            }
        }
        Edit::DeleteFace { face } => {
            if !faces.is_empty() {
                faces.remove(face as usize % faces.len());
            }
        }
        Edit::FlipFace { face } => {
            if !faces.is_empty() {
                let len = faces.len();
                faces[face as usize % len].swap(1, 2);
            }
        }
        Edit::SetCoordinate {
            vertex: v,
            axis,
            value,
        } => {
            if let Some(v) = vertex(v) {
                positions[v][axis as usize % 3] = value;
            }
        }
    }
}

/// Reads a value of `T` from the bytes, or `None` when they run out.
pub fn take<'a, T: Arbitrary<'a>>(u: &mut Unstructured<'a>) -> Option<T> {
    T::arbitrary(u).ok()
}

/// The contract of every assembled Δ operator (see the crate's "Validity" conventions): `n × n`,
/// one status per vertex, every stored value finite, unusable rows all zero, and on usable rows
/// `L·1 = 0` up to rounding relative to the row's absolute sum (or to `1/R²` if larger).
pub fn check_operator(mesh: &TriMesh, op: &Operator) {
    let n = mesh.vertex_count();
    let m = op.matrix();
    let name = op.scheme().name();
    assert_eq!(m.nrows(), n, "{name}: rows");
    assert_eq!(m.ncols(), n, "{name}: columns");
    assert_eq!(op.status().len(), n, "{name}: statuses");
    assert!(
        m.values().iter().all(|v| v.is_finite()),
        "{name}: a stored value is not finite"
    );
    let ones = vec![1.0; n];
    let l1 = op.apply(&ones).expect("lengths agree");
    for i in 0..n {
        let (cols, vals) = m.row(i);
        assert_eq!(cols.len(), vals.len());
        assert!(cols.iter().all(|&c| (c as usize) < n), "{name}: column");
        assert!(
            cols.windows(2).all(|w| w[0] < w[1]),
            "{name}: row {i} unsorted"
        );
        let abs: f64 = vals.iter().map(|v| v.abs()).sum();
        if op.is_valid(i) {
            // A Δ row's entries are of order 1/R², R the radius of its support; a row far smaller
            // than that (a rank-deficient fit) is judged against 1/R², not against its own noise.
            let p = mesh.positions()[i];
            let r2 = cols
                .iter()
                .map(|&j| {
                    let q = mesh.positions()[j as usize];
                    (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>()
                })
                .fold(0.0, f64::max);
            let scale = if r2 > 0.0 && (1.0 / r2).is_finite() {
                abs + 1.0 / r2
            } else {
                abs
            };
            assert!(
                l1[i].abs() <= ROW_SUM_TOLERANCE * scale,
                "{name}: row {i} ({:?}) L·1 = {:e}, row |sum| {abs:e}",
                op.status()[i],
                l1[i]
            );
        } else {
            assert!(
                vals.iter().all(|&v| v == 0.0),
                "{name}: unusable row {i} ({:?}) holds values",
                op.status()[i]
            );
        }
    }
}

/// `|L·1|ᵢ ≤ this · Σⱼ|Lᵢⱼ|` on usable rows: a few hundred ulps, room for the least-squares
/// solves of the fitting schemes on ill-conditioned fans.
pub const ROW_SUM_TOLERANCE: f64 = 1e-9;
