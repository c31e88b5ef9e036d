//! Hole filling and fairing (the paper's Section 6, "Surface Hole Filling"): close every boundary
//! loop with an initial patch, then evolve only the patch by a geometric flow with the surrounding
//! surface held, so the patch joins it with G⁰ or G¹ continuity.
//!
//! # The initial patch
//! Each loop `l_0 … l_{m−1}` is closed by concentric rings: with `c` the centroid of the loop, `ℓ`
//! its mean edge length and `R` the mean distance of its vertices from `c`, `k = round(R/ℓ)` rings
//! are placed at `s = j/k` (`j = 1 … k−1`), ring `j` having `round(m(1 − s))` (at least 3)
//! vertices at `(1 − s)·γ(u) + s·c`, `γ` the loop parametrised by arc length and `u` uniform
//! (staggered by half a step on odd rings). Consecutive rings are zipped into a strip by advancing
//! along whichever ring's next parameter is smaller; the innermost ring is fanned to `c`. A loop of
//! three vertices becomes one triangle. The construction needs no search, never splits an original
//! edge, and gives triangles close to the loop's own edge length for roughly convex, star-shaped
//! holes (very non-convex loops can get folded initial triangles that the flow must untangle).
//!
//! # Invariants
//! Every original vertex keeps its index and its position exactly (it is held fixed during the
//! flow); new vertices are appended after the original ones and new faces after the original faces.
//!
//! # Continuity
//! - **G¹**: all vertices outside the region are held, and their operator rows (valid ones, next to
//!   the patch) give `H` on the surrounding ring: a fourth-order flow then matches position and
//!   tangent plane at the boundary.
//! - **G⁰**: `H` is prescribed as 0 on the held vertices next to the region (a Navier-type
//!   condition), so the patch sees only the boundary curve.
//!
//! For the second-order flows (`mcf`, `amcf`) both mean "boundary held".

use crate::error::{Error, Result};
use crate::flow::{self, Flow, FlowOptions, Stepping};
use crate::geometry::{add, norm, scale, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::Scheme;

/// Geometric continuity of a filled patch with the surrounding surface.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Continuity {
    /// Position only.
    G0,
    /// Position and tangent plane.
    G1,
}

impl Continuity {
    /// Parses `g0` / `g1`.
    ///
    /// # Errors
    /// [`Error::InvalidOption`].
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "g0" | "G0" => Ok(Continuity::G0),
            "g1" | "G1" => Ok(Continuity::G1),
            _ => Err(Error::InvalidOption {
                name: "continuity",
                message: format!("unknown continuity '{name}'; known: g0, g1"),
            }),
        }
    }
}

/// Options of [`fill_holes`] and [`fair_region`].
#[non_exhaustive]
#[derive(Debug, Clone)]
pub struct FairOptions {
    /// The flow that fairs the patch. Default: [`Flow::SurfaceDiffusion`].
    pub flow: Flow,
    /// Continuity at the boundary. Default: [`Continuity::G1`].
    pub continuity: Continuity,
    /// The discrete Δ. Default: [`Scheme::Meyer`].
    pub scheme: Scheme,
    /// Semi-implicit steps. Default: 20.
    pub steps: usize,
    /// Time step; 0 chooses `D²/10` (second order) or `D⁴/100` (fourth order), `D` the diagonal of
    /// the region's bounding box with its neighbours — large steps, as the semi-implicit scheme
    /// allows. Default: 0.
    pub dt: f64,
}

impl Default for FairOptions {
    fn default() -> Self {
        Self {
            flow: Flow::SurfaceDiffusion,
            continuity: Continuity::G1,
            scheme: Scheme::Meyer,
            steps: 20,
            dt: 0.0,
        }
    }
}

/// Fills every hole of `mesh` with a faired patch; a closed mesh comes back unchanged.
///
/// # Errors
/// The topology's errors for a non-manifold or inconsistently oriented mesh, and those of
/// [`fair_region`].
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
    let (mut filled, original) = initial_patch(mesh)?;
    if original == filled.vertex_count() {
        return Ok(filled);
    }
    let topology = Topology::new(&filled)?;
    let region: Vec<bool> = (0..filled.vertex_count()).map(|i| i >= original).collect();
    fair_region(&mut filled, &topology, &region, options, &mut |_, _| true)?;
    Ok(filled)
}

/// The mesh with every hole closed by the initial patch of the module docs (not yet faired), and
/// the number of original vertices (new ones follow them).
///
/// # Errors
/// The topology's errors.
pub fn initial_patch(mesh: &TriMesh) -> Result<(TriMesh, usize)> {
    let topology = Topology::new(mesh)?;
    let (mut positions, mut faces) = mesh.clone().into_parts();
    let original = positions.len();
    for lp in topology.boundary_loops() {
        close_loop(&mut positions, &mut faces, lp);
    }
    Ok((TriMesh::new(positions, faces)?, original))
}

/// Fairs the vertices flagged in `region` by the flow of `options`; every other vertex stays where
/// it is, exactly.
///
/// # Errors
/// [`Error::LengthMismatch`] for a `region` of another length; those of [`flow::evolve`]
/// ([`Error::Diverged`], [`Error::Cancelled`], [`Error::Unsupported`] schemes, …). On error the mesh
/// is left at its last good positions.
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
    let fixed: Vec<bool> = region.iter().map(|&r| !r).collect();
    // Held vertices next to the region: its boundary.
    let mut rim = vec![false; n];
    for i in (0..n).filter(|&i| region[i]) {
        for &j in topology.one_ring(i) {
            if !region[j as usize] {
                rim[j as usize] = true;
            }
        }
    }
    let dt = if options.dt > 0.0 {
        options.dt
    } else {
        let pos = mesh.positions();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for i in (0..n).filter(|&i| region[i] || rim[i]) {
            for c in 0..3 {
                lo[c] = lo[c].min(pos[i][c]);
                hi[c] = hi[c].max(pos[i][c]);
            }
        }
        let d = norm(sub(hi, lo));
        if options.flow.is_fourth_order() {
            d.powi(4) / 100.0
        } else {
            d * d / 10.0
        }
    };
    let flow_options = FlowOptions {
        flow: options.flow,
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

/// Appends the initial patch of one boundary loop (module docs).
fn close_loop(positions: &mut Vec<[f64; 3]>, faces: &mut Vec<[u32; 3]>, lp: &[u32]) {
    // The mesh traverses l_k → l_{k+1}; the patch must traverse each loop edge the other way, so it
    // is built as a disc bounded by the reversed loop.
    let outer: Vec<u32> = lp.iter().rev().copied().collect();
    let m = outer.len();
    if m < 3 {
        return;
    }
    if m == 3 {
        faces.push([outer[0], outer[1], outer[2]]);
        return;
    }
    let pts: Vec<[f64; 3]> = outer.iter().map(|&v| positions[v as usize]).collect();
    let centroid = scale(
        pts.iter().fold([0.0; 3], |acc, &p| add(acc, p)),
        1.0 / m as f64,
    );
    let mut cumulative = Vec::with_capacity(m + 1);
    cumulative.push(0.0);
    for k in 0..m {
        let l = norm(sub(pts[(k + 1) % m], pts[k]));
        cumulative.push(cumulative[k] + l);
    }
    let total = cumulative[m];
    let mean_edge = total / m as f64;
    let radius = pts.iter().map(|&p| norm(sub(p, centroid))).sum::<f64>() / m as f64;
    let rings = ((radius / mean_edge).round() as usize).max(1);
    let outer_t: Vec<f64> = if total > 0.0 {
        cumulative[..m].iter().map(|c| c / total).collect()
    } else {
        (0..m).map(|k| k as f64 / m as f64).collect()
    };
    // γ(u): the point at arc-length fraction u ∈ [0, 1) of the loop.
    let gamma = |u: f64| -> [f64; 3] {
        let u = u.rem_euclid(1.0);
        let k = outer_t
            .partition_point(|&t| t <= u)
            .saturating_sub(1)
            .min(m - 1);
        let t0 = outer_t[k];
        let t1 = if k + 1 < m { outer_t[k + 1] } else { 1.0 };
        let w = if t1 > t0 { (u - t0) / (t1 - t0) } else { 0.0 };
        add(scale(pts[k], 1.0 - w), scale(pts[(k + 1) % m], w))
    };
    let mut ring = outer.clone();
    let mut ring_t = outer_t.clone();
    for j in 1..rings {
        let s = j as f64 / rings as f64;
        let count = ((m as f64 * (1.0 - s)).round() as usize).max(3);
        let offset = if j % 2 == 1 { 0.5 } else { 0.0 };
        let inner_t: Vec<f64> = (0..count)
            .map(|b| (b as f64 + offset) / count as f64)
            .collect();
        let inner: Vec<u32> = inner_t
            .iter()
            .map(|&u| {
                positions.push(add(scale(gamma(u), 1.0 - s), scale(centroid, s)));
                (positions.len() - 1) as u32
            })
            .collect();
        zip_strip(faces, &ring, &ring_t, &inner, &inner_t);
        ring = inner;
        ring_t = inner_t;
    }
    positions.push(centroid);
    let c = (positions.len() - 1) as u32;
    let r = ring.len();
    for b in 0..r {
        faces.push([c, ring[b], ring[(b + 1) % r]]);
    }
}

/// Triangulates the strip between an outer and an inner ring running the same way, with parameters
/// increasing in `[0, 1)`: faces `(O_a, O_{a+1}, I_b)` and `(O_a, I_{b+1}, I_b)`.
fn zip_strip(
    faces: &mut Vec<[u32; 3]>,
    outer: &[u32],
    outer_t: &[f64],
    inner: &[u32],
    inner_t: &[f64],
) {
    let (mo, mi) = (outer.len(), inner.len());
    // Start the inner ring at the vertex nearest (in parameter) to the outer ring's first.
    let circular = |u: f64| {
        let d = (u - outer_t[0]).rem_euclid(1.0);
        d.min(1.0 - d)
    };
    let b0 = (0..mi)
        .min_by(|&x, &y| circular(inner_t[x]).total_cmp(&circular(inner_t[y])))
        .unwrap_or(0);
    let mut q0 = inner_t[b0] - outer_t[0];
    if q0 > 0.5 {
        q0 -= 1.0;
    }
    let q = |b: usize| -> f64 {
        if b == mi {
            q0 + 1.0
        } else {
            q0 + (inner_t[(b0 + b) % mi] - inner_t[b0]).rem_euclid(1.0)
        }
    };
    let o = |a: usize| -> f64 {
        if a == mo {
            1.0
        } else {
            outer_t[a] - outer_t[0]
        }
    };
    let (mut a, mut b) = (0usize, 0usize);
    while a < mo || b < mi {
        let oi = |k: usize| outer[k % mo];
        let ii = |k: usize| inner[(b0 + k) % mi];
        if a < mo && (b == mi || o(a + 1) <= q(b + 1)) {
            faces.push([oi(a), oi(a + 1), ii(b)]);
            a += 1;
        } else {
            faces.push([oi(a), ii(b + 1), ii(b)]);
            b += 1;
        }
    }
}
