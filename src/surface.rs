//! [`Surface`]: a mesh and its connectivity, built together and kept together, so that the two can
//! never come from different meshes. Operators, curvature and flows are its methods; the free
//! functions they call take the pair apart and check it ([`Topology::check_belongs_to`]).
//!
//! As in geometry-central's split of a mesh from its geometry, the connectivity ([`Topology`], with
//! its faces inside the [`TriMesh`]) is fixed for the surface's life, while the positions may move:
//! [`Surface::set_positions`] and the flows change them and keep the connectivity.

use crate::curvature;
use crate::error::Result;
use crate::fairing::{self, FairOptions};
use crate::flow::{self, FlowOptions, FlowReport};
use crate::mesh::{Topology, TriMesh};
use crate::operator::jet::{self, PrincipalCurvatureField};
use crate::operator::{self, MassKind, Operator, Scheme, TwoRingPattern};

/// A triangle mesh with its connectivity.
///
/// # Examples
/// ```
/// use beltrami::{Scheme, Surface};
/// let sphere = Surface::new(beltrami::shapes::icosphere(2.0, 4))?;
/// let op = sphere.assemble(Scheme::Meyer)?;
/// let h = sphere.mean_curvature(&op)?;
/// assert!(h.iter().all(|&h| (h - 0.5).abs() < 1e-3)); // 1/r on the sphere of radius 2
/// # Ok::<(), beltrami::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Surface {
    mesh: TriMesh,
    topology: Topology,
}

impl Surface {
    /// Builds the connectivity of `mesh` ([`Topology::new`]: defects are findings, not errors).
    ///
    /// # Errors
    /// Those of [`Topology::new`].
    pub fn new(mesh: TriMesh) -> Result<Self> {
        let topology = Topology::new(&mesh)?;
        Ok(Self { mesh, topology })
    }

    /// Pairs a mesh with a topology built earlier, refusing one built from another mesh.
    ///
    /// # Errors
    /// Those of [`Topology::check_belongs_to`].
    pub fn from_parts(mesh: TriMesh, topology: Topology) -> Result<Self> {
        topology.check_belongs_to(&mesh)?;
        Ok(Self { mesh, topology })
    }

    /// The mesh: positions and faces.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// The connectivity.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// The vertex positions.
    pub fn positions(&self) -> &[[f64; 3]] {
        self.mesh.positions()
    }

    /// Moves the vertices, keeping the connectivity.
    ///
    /// # Errors
    /// Those of [`TriMesh::set_positions`]; the surface is unchanged on error.
    pub fn set_positions(&mut self, positions: Vec<[f64; 3]>) -> Result<()> {
        self.mesh.set_positions(positions)
    }

    /// The mesh and the topology, apart.
    pub fn into_parts(self) -> (TriMesh, Topology) {
        (self.mesh, self.topology)
    }

    /// [`operator::assemble`] on this surface.
    ///
    /// # Errors
    /// Those of [`operator::assemble`].
    pub fn assemble(&self, scheme: Scheme) -> Result<Operator> {
        operator::assemble(&self.mesh, &self.topology, scheme)
    }

    /// The two-ring pattern of this surface's connectivity, for repeated Δᴬ/Δᴸ assemblies
    /// ([`Surface::assemble_with_pattern`]).
    pub fn two_ring_pattern(&self) -> TwoRingPattern {
        TwoRingPattern::new(&self.topology)
    }

    /// [`operator::assemble_with_pattern`] on this surface.
    ///
    /// # Errors
    /// Those of [`operator::assemble_with_pattern`], which include a pattern of another topology.
    pub fn assemble_with_pattern(
        &self,
        scheme: Scheme,
        pattern: &TwoRingPattern,
    ) -> Result<Operator> {
        operator::assemble_with_pattern(&self.mesh, &self.topology, scheme, pattern)
    }

    /// [`operator::assemble_with_pair`] on this surface: the operator with its stiffness and mass
    /// matrices `(C, M)`.
    ///
    /// # Errors
    /// Those of [`operator::assemble_with_pair`].
    pub fn assemble_with_pair(&self, scheme: Scheme, mass: Option<MassKind>) -> Result<Operator> {
        operator::assemble_with_pair(&self.mesh, &self.topology, scheme, mass)
    }

    /// The signed mean curvature `H = (κ₁ + κ₂)/2` from an operator assembled on this surface
    /// ([`curvature::mean_curvature`]).
    ///
    /// # Errors
    /// Those of [`curvature::mean_curvature`] (an operator of another size).
    pub fn mean_curvature(&self, op: &Operator) -> Result<Vec<f64>> {
        curvature::mean_curvature(&self.mesh, &self.topology, op)
    }

    /// The Gaussian curvature by the angle defect, and where it is valid
    /// ([`curvature::gaussian_curvature`]).
    pub fn gaussian_curvature(&self) -> (Vec<f64>, Vec<bool>) {
        curvature::gaussian_curvature(&self.mesh, &self.topology)
            .expect("a surface's topology is its mesh's")
    }

    /// Principal curvatures, directions and normals of the osculating jet
    /// ([`jet::principal_curvatures`]).
    ///
    /// # Errors
    /// Those of [`jet::principal_curvatures`].
    pub fn principal_curvatures(&self) -> Result<PrincipalCurvatureField> {
        jet::principal_curvatures(&self.mesh, &self.topology)
    }

    /// Runs a flow on this surface ([`flow::evolve`]): the positions move, the connectivity stays.
    ///
    /// # Errors
    /// Those of [`flow::evolve`]; the surface keeps its last good positions.
    pub fn evolve(
        &mut self,
        options: &FlowOptions,
        fixed: Option<&[bool]>,
        progress: &mut dyn FnMut(usize, usize) -> bool,
    ) -> Result<FlowReport> {
        flow::evolve(&mut self.mesh, &self.topology, options, fixed, progress)
    }

    /// Fairs the flagged vertices ([`fairing::fair_region`]).
    ///
    /// # Errors
    /// Those of [`fairing::fair_region`].
    pub fn fair_region(
        &mut self,
        region: &[bool],
        options: &FairOptions,
        progress: &mut dyn FnMut(usize, usize) -> bool,
    ) -> Result<()> {
        fairing::fair_region(&mut self.mesh, &self.topology, region, options, progress)
    }
}
