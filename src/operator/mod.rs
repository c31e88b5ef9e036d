//! Discrete Laplace–Beltrami operators, each assembled once into a sparse matrix.
//!
//! Every operator of Xu's paper is linear in `f` with weights that depend only on the mesh, so a
//! scheme is assembled into an `N × N` matrix `L` with `(Δf)_i = Σ_k L_ik f_k` (gradients into a
//! `3N × N` matrix, rows `3i, 3i+1, 3i+2` holding the x, y, z components at vertex `i`).
//!
//! # Sign and curvature convention (crate-wide)
//! `L` approximates Δ = div ∇, the analyst's Laplace–Beltrami operator: it is negative semi-definite
//! for the cotangent schemes, and on a surface `Δx = −(κ₁ + κ₂) n` for the outward unit normal `n`
//! (the paper's (2.6): Δx = 2**H**, with **H** the mean curvature normal). The paper's tables measure
//! `‖Δx‖ = κ₁ + κ₂`; [`crate::curvature`] names that `curvature_sum` and reports `H = (κ₁+κ₂)/2`.
//!
//! # Validity
//! The paper's formulas are interior ones. Each assembled [`Operator`] carries one [`VertexStatus`]
//! per vertex; a vertex whose formula is undefined there (boundary, a support that leaves the mesh,
//! degenerate geometry, isolated) has an all-zero row and a status for which
//! [`VertexStatus::is_valid`] is false. Rows are never silently garbage.
//!
//! | scheme | file | paper |
//! |---|---|---|
//! | `umbrella-uniform`, `umbrella-area`, `umbrella-edge`, `umbrella-cot`, `polthier` | [`umbrella`] | Δ¹ (2.7) |
//! | `mayer` | [`mayer`] | Δ² (2.8) |
//! | `desbrun` | [`desbrun`] | Δ³ (2.10) |
//! | `meyer` | [`meyer`] | Δ⁴ (Section 2.4) |
//! | ∇ᴬ, ∇ᴸ | [`gradient`] | (4.1)–(4.2), Section 4.2 |
//! | `averaged-gradient`, `loop-gradient` | [`indirect`] | Δᴬ, Δᴸ by (3.3) |
//! | `direct` | [`direct`] | Δᴰ (3.5)–(3.9) |
//! | `fitting`, `fitting-2ring` | [`fitting`] | Δᶠ (3.11) |
//! | `auto` | [`auto`] | per-vertex choice by the convergence theorems |
//! | `jet` | [`jet`] | weighted osculating jet (Cazals–Pouget), not in the paper |

pub mod auto;
pub mod cotan_pair;
pub mod desbrun;
pub mod direct;
pub mod face_gradient;
pub mod fitting;
pub mod gradient;
pub mod indirect;
pub mod intrinsic_delaunay;
pub mod jet;
pub mod mass;
pub mod mayer;
pub mod meyer;
pub mod robust;
pub mod umbrella;

pub(crate) mod support;

pub use crate::sparse::SparseMatrix;
pub use indirect::TwoRingPattern;
pub use mass::{MassKind, MassMatrix};
pub use support::MAX_TWO_RING_SUPPORT;

pub(crate) use crate::sparse::{assemble_rows, RowBuilder};

use crate::error::{Error, Result};
use crate::mesh::{Topology, TriMesh};

/// A discretization of the Laplace–Beltrami operator. Names are the CLI's `--scheme` names.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scheme {
    /// Δ¹ with uniform weights `1/n` (Taubin): `umbrella-uniform`.
    UmbrellaUniform,
    /// Δ¹ with weights ∝ the area of the two faces at edge `ij`: `umbrella-area`.
    UmbrellaArea,
    /// Δ¹ with weights ∝ `‖p_i − p_j‖^α` (Fujiwara: α = −1): `umbrella-edge`.
    UmbrellaEdge {
        /// The exponent α.
        alpha: f64,
    },
    /// Δ¹ with normalised cotangent weights (Desbrun et al. 1999): `umbrella-cot`.
    UmbrellaCot,
    /// Polthier's unnormalised `½(cot α + cot β)`: `polthier`.
    Polthier,
    /// Δ² (2.8), Mayer: `mayer`.
    Mayer,
    /// Δ³ (2.10), Desbrun et al.: `desbrun`.
    Desbrun,
    /// Δ⁴, Meyer et al., mixed Voronoi area: `meyer`.
    Meyer,
    /// Δᴬ: (3.3) with the averaged gradient ∇ᴬ (4.2): `averaged-gradient`.
    AveragedGradient,
    /// Δᴸ: (3.3) with the Loop limit gradient ∇ᴸ: `loop-gradient`.
    LoopGradient,
    /// Δᴰ (3.5), the direct Gauss-formula discretization: `direct`.
    Direct,
    /// Δᶠ (3.11), biquadratic fitting on the one-ring: `fitting`.
    Fitting,
    /// Δᶠ fitted on the two-ring (converges at valence 3 and 4 too): `fitting-2ring`.
    Fitting2Ring,
    /// Per vertex, an operator whose convergence theorem's conditions hold there: `auto`.
    Auto,
    /// Sharp and Crane's Laplacian of the intrinsic Delaunay tufted cover, for any triangle soup:
    /// `robust` ([`robust`]).
    Robust,
    /// Bobenko and Springborn's intrinsic Delaunay cotangent Laplacian of a manifold mesh:
    /// `intrinsic-delaunay` ([`intrinsic_delaunay`]).
    IntrinsicDelaunay,
    /// The Laplace–Beltrami operator of a weighted quartic osculating jet on the two-ring
    /// (Cazals–Pouget): `jet`.
    Jet,
}

impl Scheme {
    /// Every scheme, with Fujiwara's α = −1 for the edge-length umbrella.
    pub const ALL: [Scheme; 15] = [
        Scheme::UmbrellaUniform,
        Scheme::UmbrellaArea,
        Scheme::UmbrellaEdge { alpha: -1.0 },
        Scheme::UmbrellaCot,
        Scheme::Polthier,
        Scheme::Mayer,
        Scheme::Desbrun,
        Scheme::Meyer,
        Scheme::AveragedGradient,
        Scheme::LoopGradient,
        Scheme::Direct,
        Scheme::Fitting,
        Scheme::Fitting2Ring,
        Scheme::Auto,
        Scheme::Jet,
    ];

    /// The intrinsic schemes, which assemble a stiffness/mass pair on an intrinsic triangulation.
    /// (Kept apart from [`Scheme::ALL`], whose order is the C ABI's scheme numbering.)
    pub const INTRINSIC: [Scheme; 2] = [Scheme::Robust, Scheme::IntrinsicDelaunay];

    /// The CLI name (`--scheme`).
    pub fn name(&self) -> &'static str {
        match self {
            Scheme::UmbrellaUniform => "umbrella-uniform",
            Scheme::UmbrellaArea => "umbrella-area",
            Scheme::UmbrellaEdge { .. } => "umbrella-edge",
            Scheme::UmbrellaCot => "umbrella-cot",
            Scheme::Polthier => "polthier",
            Scheme::Mayer => "mayer",
            Scheme::Desbrun => "desbrun",
            Scheme::Meyer => "meyer",
            Scheme::AveragedGradient => "averaged-gradient",
            Scheme::LoopGradient => "loop-gradient",
            Scheme::Direct => "direct",
            Scheme::Fitting => "fitting",
            Scheme::Fitting2Ring => "fitting-2ring",
            Scheme::Auto => "auto",
            Scheme::Robust => "robust",
            Scheme::IntrinsicDelaunay => "intrinsic-delaunay",
            Scheme::Jet => "jet",
        }
    }

    /// Parses a CLI name; `alpha` is used by `umbrella-edge` only.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] naming the unknown scheme and listing the known ones.
    pub fn from_name(name: &str, alpha: f64) -> Result<Self> {
        let known = Self::ALL.iter().chain(&Self::INTRINSIC).copied();
        let scheme = crate::error::find_by_name(known, |s: Scheme| s.name(), "scheme", name)?;
        Ok(match scheme {
            Scheme::UmbrellaEdge { .. } => {
                if !alpha.is_finite() {
                    return Err(Error::InvalidOption {
                        name: "alpha",
                        message: "must be finite".into(),
                    });
                }
                Scheme::UmbrellaEdge { alpha }
            }
            s => s,
        })
    }

    /// Whether the scheme's assembly uses a [`TwoRingPattern`] ([`assemble_with_pattern`]): Δᴬ and
    /// Δᴸ.
    pub fn has_two_ring_pattern(&self) -> bool {
        matches!(self, Scheme::AveragedGradient | Scheme::LoopGradient)
    }

    /// Whether the scheme is one of the paper's Δ¹ family, which does not approximate Δ (its rows sum
    /// to a unit-free average, see (2.7)).
    pub fn is_umbrella(&self) -> bool {
        matches!(
            self,
            Scheme::UmbrellaUniform
                | Scheme::UmbrellaArea
                | Scheme::UmbrellaEdge { .. }
                | Scheme::UmbrellaCot
                | Scheme::Polthier
        )
    }
}

impl std::fmt::Display for Scheme {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Scheme {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Scheme::from_name(s, -1.0)
    }
}

/// What an operator's row at a vertex is worth. Values below 16 are usable rows; 16 and above mark
/// rows left at zero. The numeric values are part of the C ABI.
#[non_exhaustive]
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VertexStatus {
    /// The scheme's formula, as written.
    Valid = 0,
    /// Δᶠ at valence 3 or 4: the reduced basis {1, ξ₁, ξ₂, ½(ξ₁²+ξ₂²)} of the paper.
    ReducedBasis = 1,
    /// Δᶠ whose normal equations were (nearly) singular: the minimum-norm least-squares solution.
    MinimumNorm = 2,
    /// `auto` chose Δ⁴ here (valence 6 with Theorem 2.1's condition).
    AutoMeyer = 3,
    /// `auto` chose Δᴬ here (even valence with the symmetry (4.4)).
    AutoAveragedGradient = 4,
    /// `auto` chose Δᶠ on the one-ring.
    AutoFitting = 5,
    /// `auto` chose Δᶠ on the two-ring (valence 3 or 4).
    AutoFitting2Ring = 6,
    /// Boundary vertex: the paper's interior formula does not apply; row is zero.
    Boundary = 16,
    /// The scheme's support (two-ring, or the vertices across one-ring edges) leaves the mesh.
    NearBoundary = 17,
    /// A face around the vertex (or in its support) is degenerate; row is zero.
    Degenerate = 18,
    /// No face uses this vertex; row is zero.
    Isolated = 19,
    /// The vertex is non-manifold (several fans, an edge with three or more faces, or two faces
    /// that disagree in orientation; see [`Topology::is_non_manifold`]), or, for the schemes
    /// built on fans, the row's support reaches such a vertex; row is zero. The per-face schemes
    /// never give it: they have a natural row there.
    NonManifold = 20,
    /// A two-ring scheme's support (the two-ring ball) has more than
    /// [`MAX_TWO_RING_SUPPORT`] vertices (next to a vertex of very high valence); row is zero.
    SupportTooLarge = 21,
}

impl crate::sparse::RowStatus for VertexStatus {
    const VALID: Self = VertexStatus::Valid;
    const DEGENERATE: Self = VertexStatus::Degenerate;
    fn is_valid(self) -> bool {
        VertexStatus::is_valid(self)
    }
}

impl VertexStatus {
    /// Whether the row is usable.
    pub fn is_valid(self) -> bool {
        (self as u8) < 16
    }

    /// A short lowercase name (CSV, CLI and docs).
    pub fn name(self) -> &'static str {
        match self {
            VertexStatus::Valid => "valid",
            VertexStatus::ReducedBasis => "reduced-basis",
            VertexStatus::MinimumNorm => "minimum-norm",
            VertexStatus::AutoMeyer => "auto-meyer",
            VertexStatus::AutoAveragedGradient => "auto-averaged-gradient",
            VertexStatus::AutoFitting => "auto-fitting",
            VertexStatus::AutoFitting2Ring => "auto-fitting-2ring",
            VertexStatus::Boundary => "boundary",
            VertexStatus::NearBoundary => "near-boundary",
            VertexStatus::Degenerate => "degenerate",
            VertexStatus::Isolated => "isolated",
            VertexStatus::NonManifold => "non-manifold",
            VertexStatus::SupportTooLarge => "support-too-large",
        }
    }
}

/// An assembled operator: its matrix and one status per vertex, and for the schemes that have one
/// the stiffness/mass pair `(C, M)` with `Δ = M⁻¹C` at the valid rows.
#[derive(Debug, Clone)]
pub struct Operator {
    scheme: Scheme,
    matrix: SparseMatrix,
    status: Vec<VertexStatus>,
    stiffness: Option<SparseMatrix>,
    mass: Option<MassMatrix>,
}

impl Operator {
    /// Wraps an assembled matrix (rows per vertex: 1 for Δ, 3 for gradients).
    pub fn new(scheme: Scheme, matrix: SparseMatrix, status: Vec<VertexStatus>) -> Self {
        Self {
            scheme,
            matrix,
            status,
            stiffness: None,
            mass: None,
        }
    }

    /// Attaches the stiffness matrix `C` and mass matrix `M` the matrix came from.
    pub fn with_pair(mut self, stiffness: SparseMatrix, mass: MassMatrix) -> Self {
        self.stiffness = Some(stiffness);
        self.mass = Some(mass);
        self
    }

    /// The symmetric negative semi-definite stiffness matrix `C` of the whole mesh, when kept.
    pub fn stiffness(&self) -> Option<&SparseMatrix> {
        self.stiffness.as_ref()
    }

    /// The mass matrix `M` of the whole mesh, when kept.
    pub fn mass(&self) -> Option<&MassMatrix> {
        self.mass.as_ref()
    }

    /// The scheme it was assembled from.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// The sparse matrix.
    pub fn matrix(&self) -> &SparseMatrix {
        &self.matrix
    }

    /// Consumes the operator, giving back its matrix and statuses.
    pub fn into_parts(self) -> (SparseMatrix, Vec<VertexStatus>) {
        (self.matrix, self.status)
    }

    /// One status per vertex.
    pub fn status(&self) -> &[VertexStatus] {
        &self.status
    }

    /// The same operator with every row whose support reaches a non-manifold vertex named
    /// [`VertexStatus::NonManifold`] (see [`mark_non_manifold`]).
    pub(crate) fn with_non_manifold(mut self, topology: &Topology, neighbours: bool) -> Self {
        mark_non_manifold(topology, &mut self.status, neighbours);
        self
    }

    /// Whether vertex `i`'s row is usable.
    pub fn is_valid(&self, i: usize) -> bool {
        self.status[i].is_valid()
    }

    /// `Δf` for a scalar field (one value per vertex).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`].
    pub fn apply(&self, f: &[f64]) -> Result<Vec<f64>> {
        self.matrix.apply(f)
    }

    /// `Δf` into a caller buffer.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`].
    pub fn apply_into(&self, f: &[f64], out: &mut [f64]) -> Result<()> {
        self.matrix.apply_into(f, out)
    }

    /// `Δx` for positions (or any field of 3-vectors).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`].
    pub fn apply_vec3(&self, x: &[[f64; 3]]) -> Result<Vec<[f64; 3]>> {
        self.matrix.apply_vec3(x)
    }

    /// `Δx` into a caller buffer.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`].
    pub fn apply_vec3_into(&self, x: &[[f64; 3]], out: &mut [[f64; 3]]) -> Result<()> {
        self.matrix.apply_vec3_into(x, out)
    }
}

/// Assembles the Laplace–Beltrami operator of `scheme` on `mesh`.
///
/// # Errors
/// [`Error::LengthMismatch`] when `topology` was built for another mesh. Degenerate geometry is not an
/// error here: affected vertices get [`VertexStatus::Degenerate`].
///
/// # Examples
/// ```
/// use beltrami::{assemble, Scheme, Topology, TriMesh};
/// let mesh = beltrami::shapes::icosphere(1.0, 2);
/// let topology = Topology::new(&mesh)?;
/// let op = assemble(&mesh, &topology, Scheme::Meyer)?;
/// let hn = op.apply_vec3(mesh.positions())?;
/// // Δx = −(κ₁+κ₂) n: on the unit sphere |Δx| ≈ 2.
/// let len = beltrami::geometry::norm(hn[0]);
/// assert!((len - 2.0).abs() < 0.05);
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn assemble(mesh: &TriMesh, topology: &Topology, scheme: Scheme) -> Result<Operator> {
    check_topology(mesh, topology)?;
    match scheme {
        Scheme::UmbrellaUniform
        | Scheme::UmbrellaArea
        | Scheme::UmbrellaEdge { .. }
        | Scheme::UmbrellaCot
        | Scheme::Polthier => umbrella::umbrella(mesh, topology, scheme),
        Scheme::Mayer => mayer::mayer(mesh, topology),
        Scheme::Desbrun => desbrun::desbrun(mesh, topology),
        Scheme::Meyer => meyer::meyer(mesh, topology),
        Scheme::AveragedGradient => indirect::averaged_gradient_laplacian(mesh, topology),
        Scheme::LoopGradient => indirect::loop_gradient_laplacian(mesh, topology),
        Scheme::Direct => direct::direct(mesh, topology),
        Scheme::Fitting => fitting::fitting(mesh, topology),
        Scheme::Fitting2Ring => fitting::fitting_two_ring(mesh, topology),
        Scheme::Auto => auto::auto(mesh, topology),
        Scheme::Robust | Scheme::IntrinsicDelaunay => {
            assemble_pair(mesh, scheme, MassKind::Barycentric)
        }
        Scheme::Jet => jet::jet(mesh, topology),
    }
}

/// [`assemble`] on a two-ring pattern built beforehand from `topology` (or a clone of it): for
/// the schemes that have one ([`Scheme::has_two_ring_pattern`]) the rows' columns come from the
/// pattern and only their values are computed, which saves repeated assemblies on one
/// connectivity (a flow's steps) the merge and sort of every row. Other schemes ignore it. The
/// result equals [`assemble`]'s.
///
/// # Errors
/// Those of [`assemble`]; [`Error::InvalidOption`] when `pattern` was built from another topology.
///
/// # Examples
/// ```
/// use beltrami::operator::{assemble_with_pattern, TwoRingPattern};
/// use beltrami::{assemble, Scheme, Topology};
/// let mesh = beltrami::shapes::icosphere(1.0, 2);
/// let topology = Topology::new(&mesh)?;
/// let pattern = TwoRingPattern::new(&topology);
/// let op = assemble_with_pattern(&mesh, &topology, Scheme::AveragedGradient, &pattern)?;
/// assert_eq!(op.matrix(), assemble(&mesh, &topology, Scheme::AveragedGradient)?.matrix());
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn assemble_with_pattern(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
    pattern: &TwoRingPattern,
) -> Result<Operator> {
    check_topology(mesh, topology)?;
    let rows = pattern.rows_for(topology)?;
    if scheme.has_two_ring_pattern() {
        indirect::fused_laplacian(mesh, topology, scheme, rows)
    } else {
        assemble(mesh, topology, scheme)
    }
}

/// Assembles `(C, M)` of `scheme` with a mass matrix of `kind`, and `Δ = M⁻¹C` (for a lumped `M`;
/// for the Galerkin one the operator's matrix is `C`'s pattern with empty rows and only the pair is
/// of use) — for the intrinsic schemes, which need no [`Topology`] and so take any triangle soup
/// (`intrinsic-delaunay` needs a manifold, consistently oriented mesh). For the cotangent family use
/// [`assemble_with_pair`].
///
/// # Errors
/// [`Error::Unsupported`] for a scheme other than `robust` and `intrinsic-delaunay`; those of
/// [`intrinsic_delaunay::intrinsic_delaunay`].
pub fn assemble_pair(mesh: &TriMesh, scheme: Scheme, kind: MassKind) -> Result<Operator> {
    let (c, m, mut status) = match scheme {
        Scheme::Robust => robust::robust_laplacian(mesh, kind, robust::DEFAULT_MOLLIFY_FACTOR)?,
        Scheme::IntrinsicDelaunay => intrinsic_delaunay::intrinsic_delaunay(mesh, kind, 0.0)?,
        other => {
            return Err(Error::Unsupported(format!(
                "{other} is assembled on the mesh; use assemble_with_pair"
            )))
        }
    };
    let matrix = match &m {
        MassMatrix::Lumped(_) => cotan_pair::lumped_inverse_times(&c, &m)?,
        MassMatrix::Full(_) => SparseMatrix::from_parts_unchecked(
            c.nrows(),
            c.ncols(),
            vec![0u32; c.nrows() + 1],
            Vec::new(),
            Vec::new(),
        ),
    };
    for (r, s) in status.iter_mut().enumerate() {
        if s.is_valid() && matrix.row(r).0.is_empty() && matches!(m, MassMatrix::Lumped(_)) {
            *s = VertexStatus::Degenerate;
        }
    }
    Ok(Operator::new(scheme, matrix, status).with_pair(c, m))
}

/// [`assemble`], with the stiffness/mass pair kept: for the cotangent family (`umbrella-cot`,
/// `polthier`, `desbrun`, `meyer`) the scheme's own mass matrix, or the one of `kind` when given
/// ([`cotan_pair::cotan_pair_on`]; Δ⁴ and Δ³ with their own mass come out of the pair's one
/// assembly); for the other umbrellas their unnormalised weights and weight sums
/// ([`umbrella::umbrella_pair`], no `kind`); for the intrinsic schemes [`assemble_pair`]
/// (barycentric unless `kind` says otherwise).
///
/// # Errors
/// Those of [`assemble`]; [`Error::Unsupported`] for a scheme without a pair.
pub fn assemble_with_pair(
    mesh: &TriMesh,
    topology: &Topology,
    scheme: Scheme,
    kind: Option<MassKind>,
) -> Result<Operator> {
    if Scheme::INTRINSIC.contains(&scheme) {
        return assemble_pair(mesh, scheme, kind.unwrap_or(MassKind::Barycentric));
    }
    check_topology(mesh, topology)?;
    let (c, m) = match scheme {
        // One one-ring pass gives C, M and Δ = M⁻¹C.
        Scheme::Meyer | Scheme::Desbrun
            if kind.is_none() && topology.dropped_faces().is_empty() =>
        {
            return cotan_pair::own_pair_operator(mesh, topology, scheme)
        }
        Scheme::UmbrellaUniform | Scheme::UmbrellaArea | Scheme::UmbrellaEdge { .. } => {
            if kind.is_some() {
                return Err(Error::InvalidOption {
                    name: "mass-kind",
                    message: format!("{scheme}'s mass is its weight sums"),
                });
            }
            umbrella::umbrella_pair(mesh, topology, scheme)?
        }
        _ => cotan_pair::cotan_pair_on(mesh, topology, scheme, kind)?,
    };
    Ok(assemble(mesh, topology, scheme)?.with_pair(c, m))
}

/// Refuses a topology built from another mesh ([`Topology::check_belongs_to`]).
pub(crate) fn check_topology(mesh: &TriMesh, topology: &Topology) -> Result<()> {
    topology.check_belongs_to(mesh)
}

/// Assembles an `N × N` operator whose row `i` has the one-ring pattern: vertex `i` and its
/// neighbours. `row(i, w)` fills `w[k]` with the weight of neighbour `one_ring(i)[k]` and `w[n]` with
/// the diagonal (`n` the valence); `w` arrives zeroed. Rows whose status is invalid, or that hold a
/// non-finite value (then [`VertexStatus::Degenerate`]), are left empty.
pub(crate) fn assemble_one_ring<F>(
    topology: &Topology,
    row: F,
) -> Result<(SparseMatrix, Vec<VertexStatus>)>
where
    F: Fn(usize, &mut [f64]) -> VertexStatus + Sync,
{
    let (offsets, ring) = topology.ring_arrays();
    crate::sparse::assemble_adjacency(offsets, ring, row)
}

/// Marks non-manifold every row whose support reaches a non-manifold vertex: the vertex itself,
/// and with `neighbours` the rows of its neighbours too (two-ring schemes, Δᴰ). Those rows were
/// left zero by the fan-based schemes (a non-manifold vertex counts as a boundary vertex, and has
/// no fan faces), under the status `boundary` or `near-boundary`; this names the cause.
pub(crate) fn mark_non_manifold(
    topology: &Topology,
    status: &mut [VertexStatus],
    neighbours: bool,
) {
    for v in topology.non_manifold_vertices() {
        status[v] = VertexStatus::NonManifold;
        if neighbours {
            for &j in topology.one_ring(v) {
                let s = &mut status[j as usize];
                if !s.is_valid() && *s != VertexStatus::Isolated {
                    *s = VertexStatus::NonManifold;
                }
            }
        }
    }
}

/// The status every scheme gives a vertex before its formula is tried: isolated, non-manifold,
/// boundary, or a degenerate face in its fan; `None` when the one-ring formula can be evaluated.
pub(crate) fn one_ring_status(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
) -> Option<VertexStatus> {
    gradient::ring_status_with(topology, i, |f| mesh.is_degenerate(f))
}

/// Around vertex `i`: the sum of the fan's `(p_k − p_i) × (p_{k+1} − p_i)` (twice the
/// area-weighted normal, not normalised) and the mean length of the edges at `i`.
#[inline]
pub(crate) fn fan_normal_and_mean_edge(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
) -> ([f64; 3], f64) {
    use crate::geometry::{add, cross, norm, sub};
    let pos = mesh.positions();
    let ring = topology.one_ring(i);
    let m = ring.len();
    let p = pos[i];
    let at = |k: usize| pos[ring[k % m] as usize];
    let mut nn = [0.0; 3];
    let mut len = 0.0;
    for k in 0..m {
        nn = add(nn, cross(sub(at(k), p), sub(at(k + 1), p)));
        len += norm(sub(at(k), p));
    }
    (nn, len / m as f64)
}
