//! The domain triangulations of the paper's Fig. 5.1 and the local patches the errors are measured on.
//!
//! * (a) three-directional: around `q` the neighbours are at `h·(±1, 0)`, `h·(0, ±1)`, `±h·(1, 1)`
//!   (valence 6; Theorem 2.1's and 3.2's conditions hold).
//! * (b) four-directional: the square grid of step `h` with every square cut by both diagonals (a
//!   vertex at its centre); `q` is a grid vertex with neighbours at `h·(±1, 0)`, `h·(0, ±1)` and
//!   `h·(±½, ±½)` (valence 8; the symmetry (4.4) holds, Theorem 2.1's condition does not).
//! * (c) unstructured: a jittered grid with locally Delaunay diagonals, refined by 1-to-4 midpoint
//!   subdivision; `h = h₀, h₀/2, …` with `h₀` its longest edge. The errors are measured at the coarse
//!   vertices at least three rings inside the boundary, so every scheme's support (two rings and the
//!   vertices across) is interior at every level.
//!
//! A [`Patch`] is a planar triangulation around one evaluation point given as offsets from it; the
//! surface vertices are `p = G(q + s·offset)` with `G(x, y) = (x, y, F(x, y))` — the theorems'
//! `p_j(h) = G(q + h(q_j − q))`. Its [`Topology`] is built once and shared by every function, scheme
//! and (for (a), (b)) every point and `h`, because only the positions change.

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use beltrami::error::{Error, Result};
use beltrami::geometry::{norm, sub};
use beltrami::mesh::{Topology, TriMesh};

use super::functions::TestFunction;

/// Rings of the structured patches: the widest operators read two rings and need the fans of the
/// one-ring complete; one more ring keeps every vertex they touch interior.
pub const STRUCTURED_RINGS: usize = 3;

/// Rings kept around an evaluation vertex of (c) between subdivisions (one more than
/// [`STRUCTURED_RINGS`], so that all faces at three rings survive the clip).
pub const UNSTRUCTURED_RINGS: usize = 4;

/// One of the paper's domain triangulations (Fig. 5.1).
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Domain {
    /// (a) the three-directional partition.
    ThreeDirectional,
    /// (b) the four-directional partition.
    FourDirectional,
    /// (c) an unstructured partition under midpoint subdivision.
    Unstructured,
}

impl Domain {
    /// (a), (b), (c).
    pub const ALL: [Domain; 3] = [
        Domain::ThreeDirectional,
        Domain::FourDirectional,
        Domain::Unstructured,
    ];

    /// The paper's letter: `"a"`, `"b"`, `"c"`.
    pub fn name(self) -> &'static str {
        match self {
            Domain::ThreeDirectional => "a",
            Domain::FourDirectional => "b",
            Domain::Unstructured => "c",
        }
    }

    /// A short description for table captions.
    pub fn description(self) -> &'static str {
        match self {
            Domain::ThreeDirectional => "three-directional partition",
            Domain::FourDirectional => "four-directional partition",
            Domain::Unstructured => "unstructured partition, midpoint subdivision",
        }
    }

    /// Parses `a`, `b`, `c`.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] naming the unknown domain.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|d| d.name().eq_ignore_ascii_case(name.trim()))
            .ok_or_else(|| Error::InvalidOption {
                name: "domain",
                message: format!("unknown domain '{name}'; known: a, b, c"),
            })
    }

    /// The paper's evaluation points `q_ij = (i/20, j/20)`, `i, j = 1..19` (used by (a) and (b)).
    pub fn paper_points() -> Vec<[f64; 2]> {
        (1..20)
            .flat_map(|j| (1..20).map(move |i| [i as f64 / 20.0, j as f64 / 20.0]))
            .collect()
    }

    /// The default mesh sizes: `2⁻³ … 2⁻⁹` for (a) and (b), `h₀ … h₀/2⁷` for (c) (finer, Δᶠ meets its
    /// round-off floor near 6·10⁻⁸ on F1).
    pub fn default_steps(self) -> Vec<f64> {
        match self {
            Domain::Unstructured => {
                let h0 = unstructured_h0();
                (0..8).map(|l| h0 / f64::powi(2.0, l)).collect()
            }
            _ => (3..=9).map(|k| f64::powi(2.0, -k)).collect(),
        }
    }
}

impl std::fmt::Display for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A planar triangulation around an evaluation point, as offsets from it, with its connectivity.
#[derive(Debug, Clone)]
pub struct Patch {
    offsets: Vec<[f64; 2]>,
    faces: Vec<[u32; 3]>,
    centre: usize,
    topology: Topology,
}

impl Patch {
    /// Builds a patch and checks it: a valid manifold, consistently counter-clockwise, no degenerate
    /// triangle, and an interior centre.
    ///
    /// # Errors
    /// Those of [`TriMesh::new`] and [`Topology::new`]; [`Error::DegenerateTriangle`] for a face of
    /// zero or negative (clockwise) area; [`Error::InvalidOption`] when the centre is on the boundary
    /// or out of range.
    pub fn new(offsets: Vec<[f64; 2]>, faces: Vec<[u32; 3]>, centre: usize) -> Result<Self> {
        let planar: Vec<[f64; 3]> = offsets.iter().map(|o| [o[0], o[1], 0.0]).collect();
        let mesh = TriMesh::new(planar, faces.clone())?;
        mesh.check_geometry()?;
        for (f, &[a, b, c]) in faces.iter().enumerate() {
            if orient(
                offsets[a as usize],
                offsets[b as usize],
                offsets[c as usize],
            ) <= 0.0
            {
                return Err(Error::DegenerateTriangle { face: f });
            }
        }
        let topology = Topology::new(&mesh)?;
        if centre >= offsets.len() || topology.is_boundary(centre) {
            return Err(Error::InvalidOption {
                name: "patch centre",
                message: format!("vertex {centre} is not an interior vertex of the patch"),
            });
        }
        Ok(Self {
            offsets,
            faces,
            centre,
            topology,
        })
    }

    /// The three-directional patch (a) of `rings` rings, in units of `h`: lattice vertices `(i, j)`
    /// with `max(|i|, |j|, |i − j|) ≤ rings`, triangles `(i,j)(i+1,j)(i+1,j+1)` and `(i,j)(i+1,j+1)(i,j+1)`.
    pub fn three_directional(rings: usize) -> Self {
        let r = rings.max(1) as i64;
        let inside = |i: i64, j: i64| i.abs().max(j.abs()).max((i - j).abs()) <= r;
        let mut index = std::collections::HashMap::new();
        let mut offsets = Vec::new();
        for j in -r..=r {
            for i in -r..=r {
                if inside(i, j) {
                    index.insert((i, j), offsets.len() as u32);
                    offsets.push([i as f64, j as f64]);
                }
            }
        }
        let mut faces = Vec::new();
        for j in -r..r {
            for i in -r..r {
                let (a, b, c, d) = ((i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1));
                for tri in [[a, b, c], [a, c, d]] {
                    if let [Some(&x), Some(&y), Some(&z)] = tri.map(|v| index.get(&v)) {
                        faces.push([x, y, z]);
                    }
                }
            }
        }
        let centre = index[&(0, 0)] as usize;
        Self::new(offsets, faces, centre).expect("the three-directional lattice is valid")
    }

    /// The four-directional patch (b) of `rings` grid squares each way, in units of `h`: grid vertices
    /// `(i, j)`, `|i|, |j| ≤ rings`, and a vertex at each square's centre joined to its four corners.
    pub fn four_directional(rings: usize) -> Self {
        let r = rings.max(1) as i64;
        let side = (2 * r + 1) as usize;
        let grid = |i: i64, j: i64| ((j + r) as usize * side + (i + r) as usize) as u32;
        let mut offsets = Vec::with_capacity(side * side + (side - 1) * (side - 1));
        for j in -r..=r {
            for i in -r..=r {
                offsets.push([i as f64, j as f64]);
            }
        }
        let mut faces = Vec::new();
        for j in -r..r {
            for i in -r..r {
                let c = offsets.len() as u32;
                offsets.push([i as f64 + 0.5, j as f64 + 0.5]);
                let (a, b, cc, d) = (
                    grid(i, j),
                    grid(i + 1, j),
                    grid(i + 1, j + 1),
                    grid(i, j + 1),
                );
                faces.extend_from_slice(&[[a, b, c], [b, cc, c], [cc, d, c], [d, a, c]]);
            }
        }
        Self::new(offsets, faces, grid(0, 0) as usize)
            .expect("the four-directional lattice is valid")
    }

    /// Offsets of the vertices from the evaluation point.
    pub fn offsets(&self) -> &[[f64; 2]] {
        &self.offsets
    }

    /// Counter-clockwise triangles.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// The vertex at the evaluation point (offset zero for the structured patches).
    pub fn centre(&self) -> usize {
        self.centre
    }

    /// The patch's connectivity, shared by every lift of it.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Valence of the centre vertex.
    pub fn centre_valence(&self) -> usize {
        self.topology.valence(self.centre)
    }

    /// The surface vertices `(x, y, F(x, y))` at `(x, y) = q + scale·offset`.
    pub fn lift(&self, q: [f64; 2], scale: f64, function: TestFunction) -> Vec<[f64; 3]> {
        self.offsets
            .iter()
            .map(|o| {
                let (x, y) = (q[0] + scale * o[0], q[1] + scale * o[1]);
                [x, y, function.value(x, y)]
            })
            .collect()
    }
}

/// One evaluation point: its domain position and the patch (offsets scaled by `scale`) around it.
#[derive(Debug, Clone)]
pub struct Sample {
    /// The domain point `q` (the centre vertex's `(x, y)`).
    pub q: [f64; 2],
    /// The triangulation around it.
    pub patch: Arc<Patch>,
    /// Factor applied to the patch offsets (`h` for (a), (b); 1 for (c), whose patches are absolute).
    pub scale: f64,
}

/// All evaluation points at one mesh size.
#[derive(Debug, Clone)]
pub struct Level {
    /// The mesh size `h`.
    pub h: f64,
    /// The points and their patches.
    pub samples: Vec<Sample>,
}

/// A domain prepared for measurement: one [`Level`] per mesh size.
#[derive(Debug, Clone)]
pub struct DomainSetup {
    domain: Domain,
    levels: Vec<Level>,
}

impl DomainSetup {
    /// Prepares `domain` at its [`Domain::default_steps`].
    ///
    /// # Errors
    /// See [`DomainSetup::with_steps`].
    pub fn new(domain: Domain) -> Result<Self> {
        Self::with_steps(domain, &domain.default_steps())
    }

    /// Prepares `domain` at the mesh sizes `steps`. For (c) each step must be `h₀/2^l` for an integer
    /// `l ≥ 0` (the subdivision level), where `h₀` is [`unstructured_h0`].
    ///
    /// # Errors
    /// [`Error::InvalidOption`] for an empty list, a non-positive or non-finite step, or for (c) a step
    /// that is not a subdivision level (or deeper than 12 levels).
    pub fn with_steps(domain: Domain, steps: &[f64]) -> Result<Self> {
        if steps.is_empty() {
            return Err(Error::InvalidOption {
                name: "steps",
                message: "no mesh size given".into(),
            });
        }
        if let Some(h) = steps.iter().find(|h| !(h.is_finite() && **h > 0.0)) {
            return Err(Error::InvalidOption {
                name: "steps",
                message: format!("mesh size {h} is not a positive number"),
            });
        }
        let levels = match domain {
            Domain::ThreeDirectional | Domain::FourDirectional => {
                let patch = Arc::new(if domain == Domain::ThreeDirectional {
                    Patch::three_directional(STRUCTURED_RINGS)
                } else {
                    Patch::four_directional(STRUCTURED_RINGS)
                });
                let points = Domain::paper_points();
                steps
                    .iter()
                    .map(|&h| Level {
                        h,
                        samples: points
                            .iter()
                            .map(|&q| Sample {
                                q,
                                patch: patch.clone(),
                                scale: h,
                            })
                            .collect(),
                    })
                    .collect()
            }
            Domain::Unstructured => unstructured_levels(steps)?,
        };
        Ok(Self { domain, levels })
    }

    /// The domain.
    pub fn domain(&self) -> Domain {
        self.domain
    }

    /// The levels, in the order of the steps given.
    pub fn levels(&self) -> &[Level] {
        &self.levels
    }
}

/// Signed doubled area of the planar triangle `abc` (positive when counter-clockwise).
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Grid points per side of the coarse unstructured triangulation, its step and its lower-left corner.
const UNSTRUCTURED_SIDE: usize = 10;
const UNSTRUCTURED_STEP: f64 = 0.2;
const UNSTRUCTURED_ORIGIN: f64 = -0.4;
/// Interior points move by up to this much in x and y; the seed fixes the triangulation.
const UNSTRUCTURED_JITTER: f64 = 0.05;
const UNSTRUCTURED_SEED: u64 = 2;

/// The coarse unstructured triangulation (c), planar (z = 0): a 10 × 10 grid of step 0.2 over
/// `[−0.4, 1.4]²` whose interior points are jittered (fixed seed), each cell split by the diagonal
/// that makes the pair of triangles Delaunay. The evaluation vertices lie in `[0.1, 0.9]²`; the
/// margin keeps their supports interior.
pub fn unstructured_mesh() -> TriMesh {
    let n = UNSTRUCTURED_SIDE;
    let mut rng = ChaCha8Rng::seed_from_u64(UNSTRUCTURED_SEED);
    let mut pts = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let interior = i > 0 && j > 0 && i + 1 < n && j + 1 < n;
            let mut p = [
                UNSTRUCTURED_ORIGIN + UNSTRUCTURED_STEP * i as f64,
                UNSTRUCTURED_ORIGIN + UNSTRUCTURED_STEP * j as f64,
            ];
            if interior {
                p[0] += rng.gen_range(-UNSTRUCTURED_JITTER..UNSTRUCTURED_JITTER);
                p[1] += rng.gen_range(-UNSTRUCTURED_JITTER..UNSTRUCTURED_JITTER);
            }
            pts.push(p);
        }
    }
    let idx = |i: usize, j: usize| (j * n + i) as u32;
    let mut faces = Vec::with_capacity(2 * (n - 1) * (n - 1));
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            let p = |v: u32| pts[v as usize];
            let split_ac = [[a, b, c], [a, c, d]];
            let split_bd = [[a, b, d], [b, c, d]];
            let valid =
                |s: &[[u32; 3]; 2]| s.iter().all(|t| orient(p(t[0]), p(t[1]), p(t[2])) > 0.0);
            // The Delaunay diagonal: a–c unless d lies inside the circle through a, b, c.
            let prefer_ac = in_circle(p(a), p(b), p(c), p(d)) <= 0.0;
            let split = match (prefer_ac, valid(&split_ac), valid(&split_bd)) {
                (true, true, _) | (false, true, false) => split_ac,
                _ => split_bd,
            };
            faces.extend_from_slice(&split);
        }
    }
    let positions = pts.iter().map(|p| [p[0], p[1], 0.0]).collect();
    TriMesh::new(positions, faces).expect("the jittered grid is a valid mesh")
}

/// Positive when `d` lies inside the circle through the counter-clockwise `a, b, c`.
fn in_circle(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    let row = |p: [f64; 2]| {
        let (x, y) = (p[0] - d[0], p[1] - d[1]);
        [x, y, x * x + y * y]
    };
    let (r0, r1, r2) = (row(a), row(b), row(c));
    r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0])
        + r0[2] * (r1[0] * r2[1] - r1[1] * r2[0])
}

/// `h₀` of (c): the longest edge of [`unstructured_mesh`].
pub fn unstructured_h0() -> f64 {
    longest_edge(&unstructured_mesh())
}

/// The longest edge of a mesh.
pub fn longest_edge(mesh: &TriMesh) -> f64 {
    let p = mesh.positions();
    mesh.faces()
        .iter()
        .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .map(|(a, b)| norm(sub(p[a as usize], p[b as usize])))
        .fold(0.0, f64::max)
}

/// The coarse vertices of (c) at which errors are measured: those at least three edges away from
/// the boundary, so that every scheme's support is interior already at `h₀`.
pub fn unstructured_evaluation_vertices(mesh: &TriMesh, topology: &Topology) -> Vec<usize> {
    // Breadth-first distance (in edges) from the boundary.
    let n = mesh.vertex_count();
    let mut dist = vec![usize::MAX; n];
    let mut queue: std::collections::VecDeque<usize> =
        (0..n).filter(|&v| topology.is_boundary(v)).collect();
    for &v in &queue {
        dist[v] = 0;
    }
    while let Some(v) = queue.pop_front() {
        for &w in topology.one_ring(v) {
            let w = w as usize;
            if dist[w] == usize::MAX {
                dist[w] = dist[v] + 1;
                queue.push_back(w);
            }
        }
    }
    (0..n)
        .filter(|&v| dist[v] >= 3 && dist[v] != usize::MAX)
        .collect()
}

/// Keeps the faces of `mesh` whose three vertices lie within `rings` edges of `centre`, re-indexed;
/// returns the clipped mesh and the centre's new index.
fn clip(mesh: &TriMesh, centre: usize, rings: usize) -> Result<(TriMesh, usize)> {
    let topology = Topology::new(mesh)?;
    let mut scratch = vec![false; mesh.vertex_count()];
    let mut near = Vec::new();
    topology.k_ring(centre, rings, &mut scratch, &mut near);
    let mut map = vec![u32::MAX; mesh.vertex_count()];
    map[centre] = 0;
    let mut positions = vec![mesh.positions()[centre]];
    for &v in &near {
        map[v as usize] = positions.len() as u32;
        positions.push(mesh.positions()[v as usize]);
    }
    let faces = mesh
        .faces()
        .iter()
        .filter(|t| t.iter().all(|&v| map[v as usize] != u32::MAX))
        .map(|t| t.map(|v| map[v as usize]))
        .collect();
    Ok((TriMesh::new(positions, faces)?, 0))
}

fn unstructured_levels(steps: &[f64]) -> Result<Vec<Level>> {
    let coarse = unstructured_mesh();
    let h0 = longest_edge(&coarse);
    let mut depth = Vec::with_capacity(steps.len());
    for &h in steps {
        let l = (h0 / h).log2();
        if (l - l.round()).abs() > 1e-9 || l.round() < 0.0 || l.round() > 12.0 {
            return Err(Error::InvalidOption {
                name: "steps",
                message: format!(
                    "mesh size {h} is not h0/2^l (h0 = {h0:.4}, 0 <= l <= 12) for domain c"
                ),
            });
        }
        depth.push(l.round() as usize);
    }
    let max_depth = *depth.iter().max().expect("non-empty");
    let topology = Topology::new(&coarse)?;
    let vertices = unstructured_evaluation_vertices(&coarse, &topology);
    // patches[l][k]: the patch of evaluation vertex k at subdivision level l.
    let mut patches: Vec<Vec<Sample>> = vec![Vec::with_capacity(vertices.len()); max_depth + 1];
    for &v in &vertices {
        let p = coarse.positions()[v];
        let q = [p[0], p[1]];
        let (mut local, mut centre) = clip(&coarse, v, UNSTRUCTURED_RINGS)?;
        for (l, level) in patches.iter_mut().enumerate() {
            if l > 0 {
                let fine = beltrami::shapes::subdivide_midpoint(&local, |x| x);
                (local, centre) = clip(&fine, centre, UNSTRUCTURED_RINGS)?;
            }
            let offsets = local
                .positions()
                .iter()
                .map(|x| [x[0] - q[0], x[1] - q[1]])
                .collect();
            let patch = Patch::new(offsets, local.faces().to_vec(), centre)?;
            level.push(Sample {
                q,
                patch: Arc::new(patch),
                scale: 1.0,
            });
        }
    }
    Ok(steps
        .iter()
        .zip(&depth)
        .map(|(&h, &l)| Level {
            h,
            samples: patches[l].clone(),
        })
        .collect())
}
