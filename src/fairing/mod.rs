//! Hole filling and fairing: close boundary loops with a patch that joins the surrounding surface
//! with G⁰, G¹ or G² continuity.
//!
//! Each hole goes through four stages, one file each:
//! 1. [`triangulate`]: Liepa's minimum-weight triangulation of the loop (largest dihedral angle,
//!    then area), split recursively for long loops so the work stays near-linear;
//! 2. [`refine`]: Liepa's density rule (split triangles whose centroid is farther than the
//!    interpolated edge length from its corners) with Delaunay flips, at most
//!    [`FairOptions::density_budget`] new vertices per rim vertex;
//! 3. [`relax`]: tangential relaxation of the new vertices;
//! 4. fairing, by default [`steady`]: `Δᵏx = 0` solved directly with the cotangent Laplacian and
//!    the mixed-area mass (k = 1, 2, 3 for G⁰, G¹, G², the rim's k rings held), or one of the
//!    paper's flows ([`FairOptions::flow`]), run on the hole's own neighbourhood with a time step
//!    from that hole's size and tangential relaxation between steps.
//!
//! Every patch is then checked: no non-finite position, no degenerate triangle, no edge inside the
//! patch bent past 90°. A patch that fails at the requested continuity is faired
//! again at the next lower one (the outcome says which was reached), and a hole none fits is left
//! open, as it was.
//!
//! # Invariants
//! Every original vertex keeps its index and its position bit for bit, and every original face its
//! index; new vertices and faces are appended, hole after hole.

pub mod refine;
pub mod relax;
pub mod steady;
pub mod triangulate;

use std::collections::{HashMap, HashSet};

use crate::error::{Error, Result};
use crate::flow::{self, Flow, FlowOptions, Stepping};
use crate::geometry::{dot, norm, sub, unit_normal};
use crate::mesh::{Topology, TriMesh};
use crate::operator::Scheme;

/// Geometric continuity of a filled patch with the surrounding surface.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Continuity {
    /// Position only (membrane, `Δx = 0`).
    G0,
    /// Position and tangent plane (thin plate, `Δ²x = 0`).
    G1,
    /// Position, tangent plane and curvature (`Δ³x = 0`).
    G2,
}

impl Continuity {
    /// Parses `g0` / `g1` / `g2` (also `0`, `1`, `2`).
    ///
    /// # Errors
    /// [`Error::InvalidOption`].
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "g0" | "G0" | "0" => Ok(Continuity::G0),
            "g1" | "G1" | "1" => Ok(Continuity::G1),
            "g2" | "G2" | "2" => Ok(Continuity::G2),
            _ => Err(Error::InvalidOption {
                name: "continuity",
                message: format!("unknown continuity '{name}'; known: g0, g1, g2"),
            }),
        }
    }

    /// The order k of the steady state `Δᵏx = 0`.
    pub fn order(self) -> usize {
        match self {
            Continuity::G0 => 1,
            Continuity::G1 => 2,
            Continuity::G2 => 3,
        }
    }

    fn lower(self) -> Option<Continuity> {
        match self {
            Continuity::G0 => None,
            Continuity::G1 => Some(Continuity::G0),
            Continuity::G2 => Some(Continuity::G1),
        }
    }
}

/// Options of [`fill_holes`], [`fill_holes_report`] and [`fair_region`].
#[non_exhaustive]
#[derive(Debug, Clone)]
pub struct FairOptions {
    /// `None` (the default) solves the steady state directly; `Some(flow)` runs one of the
    /// paper's flows instead.
    pub flow: Option<Flow>,
    /// Continuity at the boundary. Default: [`Continuity::G1`].
    pub continuity: Continuity,
    /// The discrete Δ of the flows. Default: [`Scheme::Meyer`] (the steady state always uses the
    /// cotangent Laplacian with the mixed-area mass, which is Meyer's).
    pub scheme: Scheme,
    /// Semi-implicit steps of a flow. Default: 20.
    pub steps: usize,
    /// Time step of a flow; 0 chooses `D²/10` (second order) or `D⁴/100` (fourth order), `D` the
    /// diagonal of the hole's own bounding box. Default: 0.
    pub dt: f64,
    /// Loops with more vertices than this are skipped (reported as such); 0: no limit.
    /// Default: 0.
    pub max_hole_vertices: usize,
    /// At most this many new vertices per rim vertex (at least 256 per hole): a very large hole
    /// gets coarser triangles inside rather than the n²/12 vertices of the rim's density.
    /// Default: 8.
    pub density_budget: usize,
    /// Refine the initial triangulation to the rim's density. Default: true.
    pub refine: bool,
}

impl Default for FairOptions {
    fn default() -> Self {
        Self {
            flow: None,
            continuity: Continuity::G1,
            scheme: Scheme::Meyer,
            steps: 20,
            dt: 0.0,
            max_hole_vertices: 0,
            density_budget: 8,
            refine: true,
        }
    }
}

/// What became of one hole.
#[derive(Debug, Clone, PartialEq)]
pub enum HoleOutcome {
    /// Closed by a patch of this many new vertices and faces, faired at `continuity` (lower than
    /// asked when the asked one folded the patch).
    Filled {
        /// Vertices added.
        new_vertices: usize,
        /// Faces added.
        new_faces: usize,
        /// The continuity reached.
        continuity: Continuity,
        /// What the loop forced on the patch, when anything: empty for an ordinary patch.
        note: String,
    },
    /// Not attempted, for the reason given.
    Skipped(String),
    /// Attempted and left open, for the reason given.
    Failed(String),
}

/// One hole's report.
#[derive(Debug, Clone, PartialEq)]
pub struct HoleReport {
    /// Index of the loop in [`Topology::boundary_loops`].
    pub hole: usize,
    /// Its number of vertices (with its islands').
    pub vertices: usize,
    /// What became of it.
    pub outcome: HoleOutcome,
}

/// A hole to fill: a boundary loop and, optionally, loops lying inside it (islands) that the patch
/// must connect to it instead of closing separately.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Hole {
    /// Index of the outer loop in [`Topology::boundary_loops`].
    pub outer: usize,
    /// Indices of the island loops.
    pub islands: Vec<usize>,
}

impl Hole {
    /// A hole without islands.
    pub fn new(outer: usize) -> Self {
        Self {
            outer,
            islands: Vec::new(),
        }
    }
}

/// Fills every hole of `mesh`; a closed mesh comes back unchanged.
///
/// # Errors
/// The topology's errors for a non-manifold or inconsistently oriented mesh; [`Error::Unsupported`]
/// naming the first hole that could not be filled (the others' outcomes are in
/// [`fill_holes_report`], which does not fail for one hole).
///
/// # Examples
/// ```
/// use beltrami::fairing::{fill_holes, FairOptions};
/// // An open cone: its base circle is the one boundary loop.
/// let cone = beltrami::shapes::cone(16, 4, 1.0);
/// let filled = fill_holes(&cone, &FairOptions::default())?;
/// assert!(filled.vertex_count() > cone.vertex_count());
/// assert!(beltrami::Topology::new(&filled)?.is_closed());
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn fill_holes(mesh: &TriMesh, options: &FairOptions) -> Result<TriMesh> {
    let (filled, reports) = fill_holes_report(mesh, None, options)?;
    if let Some(r) = reports
        .iter()
        .find(|r| matches!(r.outcome, HoleOutcome::Failed(_)))
    {
        let HoleOutcome::Failed(reason) = &r.outcome else {
            unreachable!()
        };
        return Err(Error::Unsupported(format!(
            "hole {} ({} vertices) could not be filled: {reason}",
            r.hole, r.vertices
        )));
    }
    Ok(filled)
}

/// Fills the holes in `holes` (all of them, without islands, when `None`), one after the other,
/// and reports each one's outcome. A hole that fails or is skipped leaves the mesh as it was there.
///
/// # Errors
/// The topology's errors; [`Error::IndexOutOfBounds`]-like [`Error::InvalidOption`] for a hole
/// index that is not a loop of the mesh, or a loop named twice.
pub fn fill_holes_report(
    mesh: &TriMesh,
    holes: Option<&[Hole]>,
    options: &FairOptions,
) -> Result<(TriMesh, Vec<HoleReport>)> {
    let topology = Topology::new(mesh)?;
    fill(mesh, &topology, holes, options, true)
}

/// [`fill_holes_report`] with the mesh's topology already built (a caller that keeps one saves
/// building it again for every call: the rest of the work is in the holes' neighbourhoods).
///
/// # Errors
/// Those of [`fill_holes_report`]; [`Error::LengthMismatch`] or [`Error::InvalidOption`] for a
/// topology built from another mesh.
pub fn fill_holes_report_with(
    mesh: &TriMesh,
    topology: &Topology,
    holes: Option<&[Hole]>,
    options: &FairOptions,
) -> Result<(TriMesh, Vec<HoleReport>)> {
    topology.check_belongs_to(mesh)?;
    fill(mesh, topology, holes, options, true)
}

/// The mesh with every hole closed by its triangulated, refined and relaxed patch, not faired,
/// and the number of original vertices (new ones follow them). A hole that cannot be
/// triangulated stays open.
///
/// # Errors
/// The topology's errors.
pub fn initial_patch(mesh: &TriMesh) -> Result<(TriMesh, usize)> {
    let topology = Topology::new(mesh)?;
    let (patched, _) = fill(mesh, &topology, None, &FairOptions::default(), false)?;
    Ok((patched, mesh.vertex_count()))
}

fn fill(
    mesh: &TriMesh,
    topology: &Topology,
    holes: Option<&[Hole]>,
    options: &FairOptions,
    fair: bool,
) -> Result<(TriMesh, Vec<HoleReport>)> {
    let loops = topology.boundary_loops();
    let all: Vec<Hole>;
    let holes = match holes {
        Some(h) => h,
        None => {
            all = (0..loops.len()).map(Hole::new).collect();
            &all
        }
    };
    let mut seen = HashSet::new();
    for h in holes {
        for &l in std::iter::once(&h.outer).chain(&h.islands) {
            if l >= loops.len() {
                return Err(Error::InvalidOption {
                    name: "hole",
                    message: format!(
                        "hole {l} does not exist: the mesh has {} boundary loops",
                        loops.len()
                    ),
                });
            }
            if !seen.insert(l) {
                return Err(Error::InvalidOption {
                    name: "hole",
                    message: format!("boundary loop {l} is named twice"),
                });
            }
        }
    }
    let (mut positions, mut faces) = mesh.clone().into_parts();
    let context = Context::new(mesh, topology);
    let mut reports = Vec::with_capacity(holes.len());
    for h in holes {
        let vertices =
            loops[h.outer].len() + h.islands.iter().map(|&i| loops[i].len()).sum::<usize>();
        let outcome = if options.max_hole_vertices > 0 && vertices > options.max_hole_vertices {
            HoleOutcome::Skipped(format!(
                "{vertices} vertices, more than the limit of {}",
                options.max_hole_vertices
            ))
        } else {
            let (p0, f0) = (positions.len(), faces.len());
            let outcome = context.fill(h, &mut positions, &mut faces, options, fair);
            if !matches!(outcome, HoleOutcome::Filled { .. }) {
                positions.truncate(p0);
                faces.truncate(f0);
            }
            outcome
        };
        reports.push(HoleReport {
            hole: h.outer,
            vertices,
            outcome,
        });
    }
    Ok((TriMesh::new(positions, faces)?, reports))
}

/// The original mesh's adjacency, shared by every hole.
struct Context<'a> {
    mesh: &'a TriMesh,
    topology: &'a Topology,
    /// Directed edge (a, b) of a face → the face's third vertex.
    across: HashMap<(u32, u32), u32>,
}

impl<'a> Context<'a> {
    fn new(mesh: &'a TriMesh, topology: &'a Topology) -> Self {
        let flags = topology.boundary_flags();
        let mut across = HashMap::new();
        for t in mesh.faces() {
            for e in 0..3 {
                let (a, b, c) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
                if flags[a as usize] && flags[b as usize] {
                    across.insert((a, b), c);
                }
            }
        }
        Self {
            mesh,
            topology,
            across,
        }
    }

    fn has_edge(&self, a: u32, b: u32) -> bool {
        let n = self.mesh.vertex_count();
        (a as usize) < n && (b as usize) < n && self.topology.one_ring(a as usize).contains(&b)
    }

    /// Mean length of the mesh edges at `v`.
    fn scale(&self, v: u32) -> f64 {
        let ring = self.topology.one_ring(v as usize);
        let p = self.mesh.positions()[v as usize];
        ring.iter()
            .map(|&j| norm(sub(self.mesh.positions()[j as usize], p)))
            .sum::<f64>()
            / ring.len().max(1) as f64
    }

    /// The patch's polygon: the outer loop reversed (the patch traverses each rim edge against
    /// the mesh), each island bridged in from its vertex nearest to the outer loop.
    fn polygon(&self, hole: &Hole) -> triangulate::Polygon {
        let loops = self.topology.boundary_loops();
        let pos = self.mesh.positions();
        let mut vertices: Vec<u32> = loops[hole.outer].iter().rev().copied().collect();
        for &i in &hole.islands {
            let island: Vec<u32> = loops[i].iter().rev().copied().collect();
            let mut best = (f64::INFINITY, 0, 0);
            for (a, &va) in vertices.iter().enumerate() {
                for (b, &vb) in island.iter().enumerate() {
                    let d = norm(sub(pos[va as usize], pos[vb as usize]));
                    if d < best.0 {
                        best = (d, a, b);
                    }
                }
            }
            let (_, a, b) = best;
            // … v_a, i_b, i_{b+1}, …, i_b, v_a, v_{a+1} …
            let mut merged = vertices[..=a].to_vec();
            merged.extend(island[b..].iter().chain(&island[..=b]));
            merged.extend(&vertices[a..]);
            vertices = merged;
        }
        let m = vertices.len();
        let across = (0..m)
            .map(|k| {
                let (a, b) = (vertices[k], vertices[(k + 1) % m]);
                self.across.get(&(b, a)).copied()
            })
            .collect();
        triangulate::Polygon { vertices, across }
    }

    fn fill(
        &self,
        hole: &Hole,
        positions: &mut Vec<[f64; 3]>,
        faces: &mut Vec<[u32; 3]>,
        options: &FairOptions,
        fair: bool,
    ) -> HoleOutcome {
        let polygon = self.polygon(hole);
        let rim: Vec<u32> = polygon.vertices.clone();
        if let Some(f) = self.face_on_triangle(&rim) {
            return HoleOutcome::Skipped(format!(
                "its 3 vertices are those of face {f}: closing it would put a second face on them"
            ));
        }
        let first_new = positions.len();
        let mut patch_faces = Vec::new();
        let has_edge = |a: u32, b: u32| self.has_edge(a, b);
        let (lobes, slivers) = split_pinches(positions, polygon);
        for lobe in lobes {
            if !triangulate::triangulate(positions, lobe, &has_edge, &mut patch_faces) {
                return HoleOutcome::Failed(
                    "every triangulation of the loop repeats an edge the mesh already has".into(),
                );
            }
        }
        // Liepa's triangulation minimises the largest bend, so the loop itself forces whatever it
        // keeps: a faired patch may bend as far, and no further.
        let forced = largest_bend(positions, &patch_faces);
        let mut patch = refine::Patch {
            faces: patch_faces,
            sigma: rim.iter().map(|&v| (v, self.scale(v))).collect(),
        };
        if options.refine {
            let budget = (options.density_budget * rim.len()).max(256);
            let (bare_faces, bare_sigma) = (patch.faces.clone(), patch.sigma.clone());
            refine::refine(positions, &mut patch, &has_edge, budget, false);
            if largest_bend(positions, &patch.faces) > forced.max(std::f64::consts::FRAC_PI_2) {
                // The Delaunay flips folded the patch: refine again, refusing such flips.
                positions.truncate(first_new);
                patch.faces = bare_faces;
                patch.sigma = bare_sigma;
                refine::refine(positions, &mut patch, &has_edge, budget, true);
            }
        }
        let new: Vec<u32> = (first_new as u32..positions.len() as u32).collect();
        relax::relax(positions, &patch.faces, &new, 10);
        let continuity = if fair {
            match self.fair_patch(positions, &patch, first_new, options, forced) {
                Ok(c) => c,
                Err(reason) => return HoleOutcome::Failed(reason),
            }
        } else {
            Continuity::G0
        };
        let new_faces = patch.faces.len() + slivers.len();
        faces.extend(&patch.faces);
        faces.extend(&slivers);
        let folds = bends(positions, &patch.faces)
            .filter(|&b| b > std::f64::consts::FRAC_PI_2)
            .count();
        let mut notes = Vec::new();
        if folds > 0 {
            notes.push(format!(
                "{folds} edge(s) bent past 90° as the loop forces (its minimum-weight \
                 triangulation bends {:.0}°)",
                forced.to_degrees()
            ));
        }
        if !slivers.is_empty() {
            notes.push(format!(
                "the loop passes {} time(s) through a point held by two of its vertices; each \
                 side of such a pinch is closed on its own and {} zero-area face(s) join them there",
                slivers.len() / 2,
                slivers.len()
            ));
        }
        let note = notes.join("; ");
        HoleOutcome::Filled {
            new_vertices: new.len(),
            new_faces,
            continuity,
            note,
        }
    }

    /// The face of the mesh on the three vertices of `rim`, if it has three.
    fn face_on_triangle(&self, rim: &[u32]) -> Option<u32> {
        let &[a, b, c] = rim else {
            return None;
        };
        let mut t = [a, b, c];
        t.sort_unstable();
        let same = |f: &[u32; 3]| {
            let mut f = *f;
            f.sort_unstable();
            f == t
        };
        let faces = self.mesh.faces();
        self.topology
            .fan_faces(a as usize)
            .iter()
            .copied()
            .find(|&f| (f as usize) < faces.len() && same(&faces[f as usize]))
    }

    /// Fairs the patch's new vertices (from `first_new`) at the asked continuity, or a lower one
    /// when that fails [`check`]; returns the continuity reached, or why the last one failed
    /// (the new vertices then back at their relaxed positions).
    fn fair_patch(
        &self,
        positions: &mut [[f64; 3]],
        patch: &refine::Patch,
        first_new: usize,
        options: &FairOptions,
        forced: f64,
    ) -> std::result::Result<Continuity, String> {
        let new: Vec<u32> = (first_new as u32..positions.len() as u32).collect();
        let relaxed = positions[first_new..].to_vec();
        let mut continuity = Some(options.continuity);
        let mut last_reason = String::new();
        // A patch that bends only as far as the loop forces is kept aside: a lower continuity
        // may still give one that does not fold at all.
        let mut forced_fit: Option<(Continuity, Vec<[f64; 3]>)> = None;
        while let Some(c) = continuity {
            let faired = match options.flow {
                None => self.fair_steady(positions, &patch.faces, c),
                Some(flow) => self.fair_flow(positions, &patch.faces, &new, c, flow, options),
            };
            let solved = faired.is_ok();
            match faired.and_then(|()| check(positions, &patch.faces, &patch.sigma, 0.0)) {
                Ok(()) => return Ok(c),
                Err(e) => {
                    if solved
                        && forced_fit.is_none()
                        && forced > std::f64::consts::FRAC_PI_2
                        && check(positions, &patch.faces, &patch.sigma, forced).is_ok()
                    {
                        forced_fit = Some((c, positions[first_new..].to_vec()));
                    }
                    last_reason = format!("at {c:?}: {e}");
                    positions[first_new..].copy_from_slice(&relaxed);
                    continuity = c.lower();
                }
            }
        }
        if let Some((c, fitted)) = forced_fit {
            positions[first_new..].copy_from_slice(&fitted);
            return Ok(c);
        }
        Err(last_reason)
    }

    /// The patch faces and the original faces within `rings − 1` rings of the rim, re-indexed
    /// locally: the neighbourhood a k-th order operator at the patch reaches.
    fn neighbourhood(
        &self,
        positions: &[[f64; 3]],
        patch: &[[u32; 3]],
        rings: usize,
    ) -> (Vec<u32>, Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let original = self.mesh.vertex_count() as u32;
        let mut ring: Vec<u32> = patch
            .iter()
            .flatten()
            .copied()
            .filter(|&v| v < original)
            .collect::<HashSet<_>>()
            .into_iter()
            .collect();
        ring.sort_unstable();
        let mut seen: HashSet<u32> = ring.iter().copied().collect();
        let mut face_set: HashSet<u32> = HashSet::new();
        for _ in 0..rings.max(1) {
            let mut next = Vec::new();
            for &v in &ring {
                for &f in self.topology.fan_faces(v as usize) {
                    // A boundary vertex's fan ends with a placeholder, not a face.
                    if (f as usize) < self.mesh.face_count() && face_set.insert(f) {
                        for &w in &self.mesh.faces()[f as usize] {
                            if seen.insert(w) {
                                next.push(w);
                            }
                        }
                    }
                }
            }
            next.sort_unstable();
            ring = next;
        }
        let mut face_ids: Vec<u32> = face_set.into_iter().collect();
        face_ids.sort_unstable();
        let mut global: Vec<u32> = Vec::new();
        let mut local: HashMap<u32, u32> = HashMap::new();
        let mut index = |v: u32, global: &mut Vec<u32>| -> u32 {
            *local.entry(v).or_insert_with(|| {
                global.push(v);
                (global.len() - 1) as u32
            })
        };
        let mut local_faces = Vec::with_capacity(face_ids.len() + patch.len());
        for t in face_ids
            .iter()
            .map(|&f| self.mesh.faces()[f as usize])
            .chain(patch.iter().copied())
        {
            local_faces.push(t.map(|v| index(v, &mut global)));
        }
        let local_positions = global.iter().map(|&v| positions[v as usize]).collect();
        (global, local_positions, local_faces)
    }

    fn fair_steady(
        &self,
        positions: &mut [[f64; 3]],
        patch: &[[u32; 3]],
        continuity: Continuity,
    ) -> Result<()> {
        let k = continuity.order();
        let (global, mut local_positions, local_faces) = self.neighbourhood(positions, patch, k);
        let original = self.mesh.vertex_count() as u32;
        let free: Vec<u32> = (0..global.len() as u32)
            .filter(|&i| global[i as usize] >= original)
            .collect();
        let incidence = steady::Incidence::new(global.len(), &local_faces);
        for _ in 0..steady::PASSES {
            steady::solve(&mut local_positions, &local_faces, &incidence, &free, k)?;
        }
        for &i in &free {
            positions[global[i as usize] as usize] = local_positions[i as usize];
        }
        Ok(())
    }

    fn fair_flow(
        &self,
        positions: &mut [[f64; 3]],
        patch: &[[u32; 3]],
        new: &[u32],
        continuity: Continuity,
        flow: Flow,
        options: &FairOptions,
    ) -> Result<()> {
        if new.is_empty() {
            return Ok(());
        }
        let (global, local_positions, local_faces) = self.neighbourhood(positions, patch, 3);
        let original = self.mesh.vertex_count() as u32;
        let region: Vec<bool> = global.iter().map(|&v| v >= original).collect();
        let mut local = TriMesh::new(local_positions, local_faces)?;
        let topology = Topology::new(&local)?;
        let mut o = options.clone();
        o.continuity = continuity.min(Continuity::G1);
        let steps = options.steps.max(1);
        o.steps = 1;
        o.flow = Some(flow);
        o.dt = if options.dt > 0.0 {
            options.dt
        } else {
            hole_dt(&local, &region, &region_rim(&topology, &region), flow)
        };
        let free: Vec<u32> = (0..region.len() as u32)
            .filter(|&i| region[i as usize])
            .collect();
        for _ in 0..steps {
            flow_region(&o, &mut local, &topology, &region, &mut |_, _| true)?;
            let mut p = local.positions().to_vec();
            relax::relax(&mut p, local.faces(), &free, 1);
            local.set_positions(p)?;
        }
        for &i in &free {
            positions[global[i as usize] as usize] = local.positions()[i as usize];
        }
        Ok(())
    }
}

/// Splits `polygon` at its pinches, pairs of distinct vertices at one point (a loop that touches
/// itself there): a single disc spanning both sides would have to fold through that point, so each
/// side becomes its own polygon, and the two zero-length sides between the pinched vertices are
/// closed by a zero-area face each (returned apart: fairing and checks never see them). Returns
/// the polygons and those faces.
fn split_pinches(
    positions: &[[f64; 3]],
    polygon: triangulate::Polygon,
) -> (Vec<triangulate::Polygon>, Vec<[u32; 3]>) {
    let mut done = Vec::new();
    let mut slivers = Vec::new();
    let mut stack = vec![polygon];
    while let Some(p) = stack.pop() {
        let Some((i, j)) = pinch(positions, &p.vertices) else {
            if p.vertices.len() >= 3 {
                done.push(p);
            }
            continue;
        };
        let (v, n) = (&p.vertices, p.vertices.len());
        // Side v_i … v_{j−1}, closed by (v_{j−1}, v_i); the other, v_j … v_{i−1}, by (v_{i−1}, v_j).
        slivers.push([v[j - 1], v[j], v[i]]);
        slivers.push([v[(i + n - 1) % n], v[i], v[j]]);
        let first = triangulate::Polygon {
            vertices: v[i..j].to_vec(),
            across: p.across[i..j].to_vec(),
        };
        let rest: Vec<usize> = (j..n).chain(0..i).collect();
        let second = triangulate::Polygon {
            vertices: rest.iter().map(|&k| v[k]).collect(),
            across: rest.iter().map(|&k| p.across[k]).collect(),
        };
        stack.push(first);
        stack.push(second);
    }
    (done, slivers)
}

/// The first pair `i < j` of distinct, non-adjacent vertices of `loop_` at the same point.
fn pinch(positions: &[[f64; 3]], loop_: &[u32]) -> Option<(usize, usize)> {
    let n = loop_.len();
    let mut order: Vec<usize> = (0..n).collect();
    let at = |k: usize| positions[loop_[k] as usize];
    order.sort_by(|&a, &b| {
        at(a)
            .partial_cmp(&at(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut best: Option<(usize, usize)> = None;
    for w in order.windows(2) {
        let (i, j) = (w[0].min(w[1]), w[0].max(w[1]));
        let adjacent = j == i + 1 || (i == 0 && j == n - 1);
        if at(i) == at(j) && loop_[i] != loop_[j] && !adjacent && best.map_or(true, |b| (i, j) < b)
        {
            best = Some((i, j));
        }
    }
    best
}

/// The angles between the normals of the two faces at each edge inside `faces`, each edge once.
fn bends<'a>(positions: &'a [[f64; 3]], faces: &'a [[u32; 3]]) -> impl Iterator<Item = f64> + 'a {
    let p = |v: u32| positions[v as usize];
    let mut normal_of_edge: HashMap<(u32, u32), [f64; 3]> = HashMap::with_capacity(3 * faces.len());
    for t in faces {
        let n = unit_normal(p(t[0]), p(t[1]), p(t[2]));
        for e in 0..3 {
            normal_of_edge.insert((t[e], t[(e + 1) % 3]), n);
        }
    }
    let pairs: Vec<([f64; 3], [f64; 3])> = normal_of_edge
        .iter()
        .filter(|(&(a, b), _)| a < b)
        .filter_map(|(&(a, b), &n)| normal_of_edge.get(&(b, a)).map(|&o| (n, o)))
        .collect();
    pairs
        .into_iter()
        .map(|(n, o)| dot(n, o).clamp(-1.0, 1.0).acos())
}

/// The largest of [`bends`], 0 for a single face.
fn largest_bend(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    bends(positions, faces).fold(0.0, f64::max)
}

/// Checks a patch: finite positions, no degenerate triangle, no edge inside the patch bent past
/// 90° unless the loop forces it (`forced`, the largest bend of its minimum-weight triangulation).
fn check(
    positions: &[[f64; 3]],
    patch: &[[u32; 3]],
    sigma: &HashMap<u32, f64>,
    forced: f64,
) -> Result<()> {
    let p = |v: u32| positions[v as usize];
    for (f, t) in patch.iter().enumerate() {
        if t.iter().any(|&v| p(v).iter().any(|c| !c.is_finite())) {
            return Err(Error::Unsupported(format!(
                "patch face {f} has a non-finite corner"
            )));
        }
        let s = t
            .iter()
            .map(|v| sigma.get(v).copied().unwrap_or(0.0))
            .fold(0.0, f64::max);
        let area = crate::geometry::triangle_area(p(t[0]), p(t[1]), p(t[2]));
        if unit_normal(p(t[0]), p(t[1]), p(t[2])) == [0.0; 3]
            || crate::geometry::is_degenerate(p(t[0]), p(t[1]), p(t[2]))
            || area <= 1e-10 * s * s
        {
            return Err(Error::DegenerateTriangle { face: f });
        }
    }
    // Only edges inside the patch: a real hole's rim is often already bent past 90° (CGAL's
    // patches fold there too), and refusing those would leave such holes open.
    let allowed = forced.max(std::f64::consts::FRAC_PI_2) + 1e-9;
    let worst = largest_bend(positions, patch);
    if worst > allowed {
        return Err(Error::Unsupported(format!(
            "the patch folds: two of its faces meet at {:.0}°, more than 90° and more than the \
             loop forces ({:.0}°)",
            worst.to_degrees(),
            forced.to_degrees()
        )));
    }
    Ok(())
}

/// `D²/10` or `D⁴/100`, D the diagonal of the bounding box of the region and its `rim`.
fn hole_dt(mesh: &TriMesh, region: &[bool], rim: &[bool], flow: Flow) -> f64 {
    let pos = mesh.positions();
    let n = mesh.vertex_count();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for i in (0..n).filter(|&i| region[i] || rim[i]) {
        for c in 0..3 {
            lo[c] = lo[c].min(pos[i][c]);
            hi[c] = hi[c].max(pos[i][c]);
        }
    }
    let d = norm(sub(hi, lo));
    if flow.is_fourth_order() {
        d.powi(4) / 100.0
    } else {
        d * d / 10.0
    }
}

/// The held vertices next to `region`: its boundary.
fn region_rim(topology: &Topology, region: &[bool]) -> Vec<bool> {
    let n = region.len();
    let mut rim = vec![false; n];
    for i in (0..n).filter(|&i| region[i]) {
        for &j in topology.one_ring(i) {
            if !region[j as usize] {
                rim[j as usize] = true;
            }
        }
    }
    rim
}

/// Fairs the vertices flagged in `region`; every other vertex stays where it is, exactly. With
/// `options.flow == None` the steady state `Δᵏx = 0` is solved directly (the continuity's k, the
/// held vertices' rings fixed); with a flow, it runs `options.steps` semi-implicit steps.
///
/// # Errors
/// [`Error::LengthMismatch`] for a `region` of another length; [`Error::FactorizationFailed`] for
/// a region the held vertices do not determine; with a flow, those of [`flow::evolve`]
/// ([`Error::Diverged`], [`Error::Cancelled`], [`Error::Unsupported`] schemes, …). On error the
/// mesh is left as it was (steady state) or at its last good positions (flow).
pub fn fair_region(
    mesh: &mut TriMesh,
    topology: &Topology,
    region: &[bool],
    options: &FairOptions,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<()> {
    let n = mesh.vertex_count();
    if region.len() != n {
        return Err(Error::LengthMismatch {
            what: "region",
            expected: n,
            found: region.len(),
        });
    }
    crate::operator::check_topology(mesh, topology)?;
    if !region.iter().any(|&r| r) {
        return Ok(());
    }
    if options.flow.is_none() {
        let free: Vec<u32> = (0..n as u32).filter(|&i| region[i as usize]).collect();
        let mut positions = mesh.positions().to_vec();
        let incidence = steady::Incidence::new(n, mesh.faces());
        for _ in 0..steady::PASSES {
            steady::solve(
                &mut positions,
                mesh.faces(),
                &incidence,
                &free,
                options.continuity.order(),
            )?;
        }
        mesh.set_positions(positions)?;
        if !progress(1, 1) {
            return Err(Error::Cancelled { step: 1 });
        }
        return Ok(());
    }
    flow_region(options, mesh, topology, region, progress)
}

/// The paper's flow on `region` (`options.flow` must be set).
fn flow_region(
    options: &FairOptions,
    mesh: &mut TriMesh,
    topology: &Topology,
    region: &[bool],
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<()> {
    let flow = options.flow.unwrap_or(Flow::SurfaceDiffusion);
    let fixed: Vec<bool> = region.iter().map(|&r| !r).collect();
    let rim = region_rim(topology, region);
    let dt = if options.dt > 0.0 {
        options.dt
    } else {
        hole_dt(mesh, region, &rim, flow)
    };
    let flow_options = FlowOptions {
        flow,
        scheme: options.scheme,
        steps: options.steps,
        dt,
        stepping: Stepping::SemiImplicit,
        ..FlowOptions::default()
    };
    let h_zero = (options.continuity == Continuity::G0).then_some(rim);
    flow::evolve_with(
        mesh,
        topology,
        &flow_options,
        Some(&fixed),
        h_zero.as_deref(),
        progress,
    )?;
    Ok(())
}
