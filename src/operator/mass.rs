//! Mass matrices of the piecewise-linear finite elements on a triangle mesh, chosen by [`MassKind`]:
//!
//! - `barycentric`: a third of each face's area to each corner (lumped; libigl's `BARYCENTRIC`);
//! - `voronoi`: the circumcentric (Voronoi) share `(l_ij² cot γ_k + l_ik² cot γ_j)/8` of corner `i`
//!   (lumped; negative at the obtuse corners' neighbours);
//! - `mixed`: Meyer et al.'s mixed area, the Voronoi share in a non-obtuse face and `A/2` at an obtuse
//!   corner, `A/4` at the two others (lumped; libigl's `VORONOI`, the area of Δ⁴);
//! - `galerkin`: the consistent mass `∫ φ_i φ_j`, `A/6` on the diagonal and `A/12` off it (sparse).
//!
//! Every kind is computed from each face's squared edge lengths and area only, so the same code
//! serves the mesh in space and intrinsic triangulations. Each sums to the total area.

use crate::error::{Error, Result};
use crate::sparse::SparseMatrix;

/// Which mass matrix. Names are the CLI's `--mass-kind` names.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MassKind {
    /// A third of each face's area to each corner: `barycentric`.
    Barycentric,
    /// The circumcentric Voronoi share of each corner: `voronoi`.
    Voronoi,
    /// Meyer et al.'s mixed Voronoi area: `mixed`.
    Mixed,
    /// The consistent (Galerkin) P1 mass matrix: `galerkin`.
    Galerkin,
}

impl MassKind {
    /// Every kind.
    pub const ALL: [MassKind; 4] = [
        MassKind::Barycentric,
        MassKind::Voronoi,
        MassKind::Mixed,
        MassKind::Galerkin,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            MassKind::Barycentric => "barycentric",
            MassKind::Voronoi => "voronoi",
            MassKind::Mixed => "mixed",
            MassKind::Galerkin => "galerkin",
        }
    }

    /// Parses a CLI name.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] naming the unknown kind and listing the known ones.
    pub fn from_name(name: &str) -> Result<Self> {
        crate::error::find_by_name(Self::ALL.iter().copied(), Self::name, "mass-kind", name)
    }
}

impl std::fmt::Display for MassKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A mass matrix: a diagonal (lumped) or a sparse symmetric one (Galerkin).
#[derive(Debug, Clone, PartialEq)]
pub enum MassMatrix {
    /// One entry per vertex.
    Lumped(Vec<f64>),
    /// The full matrix.
    Full(SparseMatrix),
}

impl MassMatrix {
    /// The diagonal, when the matrix is lumped.
    pub fn diagonal(&self) -> Option<&[f64]> {
        match self {
            MassMatrix::Lumped(d) => Some(d),
            MassMatrix::Full(_) => None,
        }
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        match self {
            MassMatrix::Lumped(d) => d.len(),
            MassMatrix::Full(m) => m.nrows(),
        }
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The sum of all entries: the total area for every kind.
    pub fn total(&self) -> f64 {
        match self {
            MassMatrix::Lumped(d) => d.iter().sum(),
            MassMatrix::Full(m) => m.values().iter().sum(),
        }
    }

    /// As a sparse matrix (a lumped one on its diagonal, every row holding its diagonal entry).
    pub fn to_sparse(&self) -> SparseMatrix {
        match self {
            MassMatrix::Lumped(d) => SparseMatrix::from_parts_unchecked(
                d.len(),
                d.len(),
                (0..=d.len() as u32).collect(),
                (0..d.len() as u32).collect(),
                d.clone(),
            ),
            MassMatrix::Full(m) => m.clone(),
        }
    }

    /// `M·f`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`].
    pub fn apply(&self, f: &[f64]) -> Result<Vec<f64>> {
        match self {
            MassMatrix::Lumped(d) => {
                if f.len() != d.len() {
                    return Err(Error::LengthMismatch {
                        what: "field",
                        expected: d.len(),
                        found: f.len(),
                    });
                }
                Ok(d.iter().zip(f).map(|(m, x)| m * x).collect())
            }
            MassMatrix::Full(m) => m.apply(f),
        }
    }

    pub(crate) fn scaled(self, s: f64) -> Self {
        match self {
            MassMatrix::Lumped(mut d) => {
                d.iter_mut().for_each(|x| *x *= s);
                MassMatrix::Lumped(d)
            }
            MassMatrix::Full(mut m) => {
                m.values_mut().iter_mut().for_each(|x| *x *= s);
                MassMatrix::Full(m)
            }
        }
    }
}

/// The three corner shares of a face of `kind` (lumped kinds), from the squared lengths `l2[k]` of
/// the edges opposite corner `k` and the area.
#[inline]
pub(crate) fn corner_shares(l2: [f64; 3], area: f64, kind: MassKind) -> [f64; 3] {
    match kind {
        MassKind::Barycentric | MassKind::Galerkin => [area / 3.0; 3],
        MassKind::Voronoi | MassKind::Mixed => {
            // cot of corner k = (l_i² + l_j² − l_k²) / 4A.
            let cot = [0, 1, 2].map(|k| (l2[(k + 1) % 3] + l2[(k + 2) % 3] - l2[k]) / (4.0 * area));
            if kind == MassKind::Mixed {
                if let Some(obtuse) = (0..3).find(|&k| l2[k] > l2[(k + 1) % 3] + l2[(k + 2) % 3]) {
                    let mut s = [0.25 * area; 3];
                    s[obtuse] = 0.5 * area;
                    return s;
                }
            }
            // Corner i: edges i–j (opposite k, angle at k) and i–k (opposite j, angle at j).
            [0, 1, 2].map(|i| {
                let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                if area > 0.0 {
                    (l2[k] * cot[k] + l2[j] * cot[j]) / 8.0
                } else {
                    0.0
                }
            })
        }
    }
}

/// Assembles the mass matrix of `kind` over `faces`: each item is the face's corners, the squared
/// lengths opposite each corner and its area.
pub(crate) fn mass_from_faces(
    n: usize,
    faces: impl Iterator<Item = ([u32; 3], [f64; 3], f64)>,
    kind: MassKind,
) -> MassMatrix {
    if kind == MassKind::Galerkin {
        let mut triplets: Vec<(u32, u32, f64)> = Vec::new();
        for (c, _, area) in faces {
            for i in 0..3 {
                for j in 0..3 {
                    let v = if i == j { area / 6.0 } else { area / 12.0 };
                    triplets.push((c[i], c[j], v));
                }
            }
        }
        return MassMatrix::Full(csr_from_triplets(n, &mut triplets));
    }
    let mut d = vec![0.0; n];
    for (c, l2, area) in faces {
        let s = corner_shares(l2, area, kind);
        for k in 0..3 {
            d[c[k] as usize] += s[k];
        }
    }
    MassMatrix::Lumped(d)
}

/// [`mass_from_faces`] from edge lengths (not squared), with Heron's area.
pub(crate) fn mass_from_lengths(
    n: usize,
    faces: impl Iterator<Item = ([u32; 3], [f64; 3])>,
    kind: MassKind,
) -> MassMatrix {
    mass_from_faces(
        n,
        faces.map(|(c, l)| {
            let area = crate::operator::intrinsic_delaunay::heron(l[0], l[1], l[2]);
            (c, l.map(|x| x * x), area)
        }),
        kind,
    )
}

/// An `n × n` CSR matrix from `(row, column, value)` triplets, repeats summed, columns sorted.
pub(crate) fn csr_from_triplets(n: usize, triplets: &mut [(u32, u32, f64)]) -> SparseMatrix {
    triplets.sort_unstable_by_key(|t| (t.0, t.1));
    let mut offsets = vec![0u32; n + 1];
    let mut cols: Vec<u32> = Vec::with_capacity(triplets.len());
    let mut vals: Vec<f64> = Vec::with_capacity(triplets.len());
    let mut rows: Vec<u32> = Vec::with_capacity(triplets.len());
    for &(r, c, v) in triplets.iter() {
        if rows.last() == Some(&r) && cols.last() == Some(&c) {
            *vals.last_mut().expect("non-empty") += v;
        } else {
            rows.push(r);
            cols.push(c);
            vals.push(v);
        }
    }
    for &r in &rows {
        offsets[r as usize + 1] += 1;
    }
    for r in 0..n {
        offsets[r + 1] += offsets[r];
    }
    SparseMatrix::from_parts_unchecked(n, n, offsets, cols, vals)
}
