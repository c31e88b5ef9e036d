//! `jet`: curvature and the Laplace–Beltrami operator of a weighted least-squares osculating jet —
//! Cazals and Pouget, *Estimating differential quantities using polynomial fitting of osculating
//! jets*, CAGD 22 (2005), the height-function fit of their Section 3 (equation (3): `z = J_{B,d}(x, y)`,
//! the degree-`d` polynomial in a frame whose `z` is the estimated normal), by default of degree 4
//! on the two-ring with a Gaussian distance kernel on the samples.
//!
//! # The fit at vertex `i`
//! 1. Samples: `p_i` and its `rings`-ring (grown by up to two rings while it has fewer than two
//!    points more than the jet has coefficients, e.g. at a valence-3 or valence-4 vertex).
//! 2. Frame: origin `p_i`, `z` along the area-weighted fan normal, coordinates divided by the mean
//!    one-ring edge length `h` (so conditioning tests are scale-invariant).
//! 3. Weighted least squares for `z = Σ c_m x^a y^b` (`a + b ≤ d`), weights
//!    `ω = exp(−r²/(2σ²))`, `r` the distance to `p_i`, `σ = KERNEL_WIDTH · max r`.
//! 4. Optionally ([`JetOptions::refit_normal`]), the frame is turned to the jet's normal at the
//!    origin and step 3 repeated (their Section 4.2 "Monge basis"); it measured no better, since
//!    step 5 is exact for any tilt, so it is off by default.
//! 5. Curvature: the shape operator `S = G⁻¹B` of the graph `(x, y, z(x, y))` at the origin, with
//!    `G` and `B` from the jet's first and second derivatives (exact for the graph, not assuming
//!    `∇z = 0`). `k1 ≥ k2`, positive where the surface bends away from the normal (a sphere with
//!    outward normals), `H = (k1 + k2)/2`, `K = k1·k2`.
//!
//! A degree-`d` jet of a smooth surface sampled at spacing `h` gives curvatures with error
//! `O(h^{d−1})` (Cazals–Pouget, Theorem 2), whatever the mesh's connectivity: the fit sees only
//! positions, so valence and diagonals do not enter it.
//!
//! # Noise (principal curvatures only)
//! A quartic on the two-ring nearly interpolates its samples, so height noise of standard
//! deviation `σ` reaches its curvature amplified by `(Σ_k (ω_k (M⁻¹e_m)·b_k)²)^½` (the coefficient
//! `c_m`'s noise gain). With [`JetOptions::noise_adaptive`] (off by default) each vertex also fits a
//! cubic on one more ring (kernel width 0.5), in the same frame, and takes it when its second
//! derivatives `c₃, c₄, c₅` differ from the quartic's by at most 3 noise standard deviations,
//! `σ` estimated as the median over the mesh of the quartics' root-mean-square height residuals —
//! a two-candidate Lepski choice: the wide fit is kept only where its bias cannot be told from
//! the narrow fit's noise. On a clean mesh the residuals are the quartic's truncation error, far
//! below the cubic's bias, and every vertex keeps the quartic. Through that one median, a vertex's
//! result depends on the whole mesh, not only on its three-ring.
//!
//! # The Laplace–Beltrami row
//! The same fit applied to a function `f` gives its jet `f̃`; the row is `Δf̃` at the origin on the
//! fitted graph, `Δf = g^{ij}(∂ᵢⱼf − Γᵏᵢⱼ∂ₖf)` with `Γᵏᵢⱼ = g^{kl}⟨t_l, t_ij⟩` (the paper's (2.4),
//! as Δᶠ's (3.11) uses it for its quadric). It is linear in `f`: `w_k = ω_k λᵀ M⁻¹ B(q_k)`, with
//! `M = Σ ω B Bᵀ` and `λ` the functional taking the coefficients to `Δf̃(0)`. Rows sum to zero
//! (`λ` ignores the constant) and `Δx = −2H n` for the jet's own `H` and normal.
//!
//! # Statuses
//! - Boundary, isolated vertices and degenerate fans: the crate's usual statuses, zero rows.
//! - A fit whose weighted normal equations are singular (reciprocal 1-norm condition below
//!   [`crate::operator::fitting::MIN_RCOND`]) drops a degree: [`VertexStatus::ReducedBasis`].
//!   When even the quadric is singular: [`VertexStatus::Degenerate`].
//!
//! # Cost
//! Per vertex: the 45 weighted moments `Σ ω x^p y^q` of the samples (the normal matrix's entries),
//! one Cholesky factorisation of at most 15 × 15, a few triangular solves for the solution and
//! the condition estimate (no inverse), and with the noise choice a 10 × 10 fit on one more ring.
//! O(N) in all, parallel over vertices, no per-vertex allocation.
#![allow(clippy::needless_range_loop)]

mod normal_equations;

use std::cell::RefCell;

use rayon::prelude::*;

use normal_equations::{Factor, Moments, EXPONENTS, MAX as MAX_COEFFS};

use crate::error::Result;
use crate::geometry::{add, cross, dot, norm, principal_from_forms, scale, sub};
use crate::mesh::{Topology, TriMesh};
use crate::operator::fitting::{invalid_curvatures, PrincipalCurvatures, MIN_RCOND};
use crate::operator::{
    assemble_rows, fan_normal_and_mean_edge, one_ring_status, Operator, RowBuilder, Scheme,
    VertexStatus,
};

/// Width of the Gaussian kernel relative to the largest sample distance.
pub const KERNEL_WIDTH: f64 = 0.25;

/// How the jet is fitted. [`JetOptions::default`] is the measured choice (see `docs/accuracy.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JetOptions {
    /// Polynomial degree, 2 to 4.
    pub degree: usize,
    /// Rings of samples around the vertex (grown where too few).
    pub rings: usize,
    /// Kernel width relative to the largest sample distance; `None` for equal weights.
    pub kernel: Option<f64>,
    /// Whether to refit in the frame of the jet's normal.
    pub refit_normal: bool,
    /// Whether [`principal_curvatures_with`] also fits a cubic on one more ring at each vertex (when
    /// `degree` is 4) and uses it where the two fits' second derivatives agree to within the noise
    /// that the main fits' residuals show (a Lepski-style choice; see the module documentation).
    /// The operator rows always use the main fit. Off by default: on a clean mesh the residuals
    /// are the quartic's truncation error rather than noise, and the choice can take the cubic
    /// where it is less accurate (see the module documentation).
    pub noise_adaptive: bool,
}

impl Default for JetOptions {
    fn default() -> Self {
        Self {
            degree: 4,
            rings: 2,
            kernel: Some(KERNEL_WIDTH),
            refit_normal: false,
            noise_adaptive: false,
        }
    }
}

/// Degree and kernel width of the noise fallback, fitted on one more ring than the main fit
/// (measured best among degrees 2–3, three or four rings, widths 0.3–0.6 on the noisy meshes).
const FALLBACK_DEGREE: usize = 3;
const FALLBACK_KERNEL: f64 = 0.5;

/// How many noise standard deviations the two fits may differ by before the main one is kept.
const AGREEMENT: f64 = 3.0;

/// Per-vertex principal curvatures as a struct of arrays (invalid vertices hold zeros; read
/// `status`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PrincipalCurvatureField {
    /// The larger principal curvature `κ₁`.
    pub k1: Vec<f64>,
    /// The smaller principal curvature `κ₂ ≤ κ₁`.
    pub k2: Vec<f64>,
    /// Mean curvature `H = (κ₁ + κ₂)/2`.
    pub mean: Vec<f64>,
    /// Gaussian curvature `K = κ₁κ₂`.
    pub gaussian: Vec<f64>,
    /// Unit direction of `κ₁`, tangent to the fit.
    pub d1: Vec<[f64; 3]>,
    /// Unit direction of `κ₂`: `normal × d1`.
    pub d2: Vec<[f64; 3]>,
    /// Unit normal of the fit (on the side of the mesh's orientation).
    pub normal: Vec<[f64; 3]>,
    /// How each vertex's fit was obtained.
    pub status: Vec<VertexStatus>,
}

type Coeffs = normal_equations::Vector;

fn coefficient_count(degree: usize) -> usize {
    (degree + 1) * (degree + 2) / 2
}

/// Monomials `x^a y^b` in the order of [`normal_equations::EXPONENTS`]; unused slots zero.
#[inline]
fn monomials(x: f64, y: f64, degree: usize) -> Coeffs {
    let mut b = [0.0; MAX_COEFFS];
    let mut xp = [1.0; 5];
    let mut yp = [1.0; 5];
    for e in 1..=degree {
        xp[e] = xp[e - 1] * x;
        yp[e] = yp[e - 1] * y;
    }
    for (v, &(a, e)) in b.iter_mut().zip(&EXPONENTS).take(coefficient_count(degree)) {
        *v = xp[a] * yp[e];
    }
    b
}

#[derive(Debug, Clone, Copy)]
struct Sample {
    d: [f64; 3],
    col: u32,
}

#[derive(Default)]
struct Scratch {
    marks: Vec<bool>,
    ring: Vec<u32>,
    samples: Vec<Sample>,
    /// Per sample: the monomials, the weight and the height, in the final frame.
    rows: Vec<(Coeffs, f64, f64)>,
    /// Cholesky factors: `factors[current]` is the last successful fit's, the other a workspace.
    factors: [Factor; 2],
    current: usize,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// The fitted jet at one vertex, in the final frame.
struct VertexFit {
    e1: [f64; 3],
    e2: [f64; 3],
    n: [f64; 3],
    h: f64,
    /// Jet of the height, scaled coordinates.
    c: Coeffs,
    reduced: bool,
}

fn gather(topology: &Topology, i: usize, options: &JetOptions, s: &mut Scratch, pos: &[[f64; 3]]) {
    if s.marks.len() != topology.vertex_count() {
        s.marks = vec![false; topology.vertex_count()];
    }
    // Two points beyond the coefficients: an exactly determined quartic is too sensitive to where
    // the samples fall (its largest errors double), while growing to 1.5× turns the two-ring into
    // a three-ring at most vertices.
    let need = coefficient_count(options.degree) + 2;
    let mut rings = options.rings.max(1);
    loop {
        topology.k_ring(i, rings, &mut s.marks, &mut s.ring);
        if s.ring.len() + 1 >= need || rings >= options.rings.max(1) + 2 {
            break;
        }
        rings += 1;
    }
    fill_samples(i, s, pos);
}

/// `s.samples` from `p_i` and the vertices of `s.ring`.
fn fill_samples(i: usize, s: &mut Scratch, pos: &[[f64; 3]]) {
    s.samples.clear();
    s.samples.push(Sample {
        d: [0.0; 3],
        col: i as u32,
    });
    let p = pos[i];
    for &j in &s.ring {
        s.samples.push(Sample {
            d: sub(pos[j as usize], p),
            col: j,
        });
    }
}

/// Solves the weighted fit of the heights in frame `(e1, e2, n)`; `None` when singular. With
/// `keep_rows`, leaves each sample's monomials and weight in `s.rows` (for the operator's rows).
fn solve_in_frame(
    s: &mut Scratch,
    frame: ([f64; 3], [f64; 3], [f64; 3]),
    inv_h: f64,
    degree: usize,
    kernel: Option<f64>,
    keep_rows: bool,
) -> Option<Coeffs> {
    match degree {
        2 => solve_with::<2>(s, frame, inv_h, kernel, keep_rows),
        3 => solve_with::<3>(s, frame, inv_h, kernel, keep_rows),
        _ => solve_with::<4>(s, frame, inv_h, kernel, keep_rows),
    }
}

fn solve_with<const D: usize>(
    s: &mut Scratch,
    frame: ([f64; 3], [f64; 3], [f64; 3]),
    inv_h: f64,
    kernel: Option<f64>,
    keep_rows: bool,
) -> Option<Coeffs> {
    let (e1, e2, n) = frame;
    let rmax2 = s
        .samples
        .iter()
        .map(|q| dot(q.d, q.d))
        .fold(0.0f64, f64::max)
        * inv_h
        * inv_h;
    let inv_two_sigma2 = kernel.map(|w| 1.0 / (2.0 * w * w * rmax2.max(1e-300)));
    let mut moments = Moments::<D>::new();
    s.rows.clear();
    for q in &s.samples {
        let d = scale(q.d, inv_h);
        let (x, y, z) = (dot(d, e1), dot(d, e2), dot(d, n));
        let w = inv_two_sigma2.map_or(1.0, |k| (-(dot(d, d)) * k).exp());
        moments.add(x, y, z, w);
        if keep_rows {
            s.rows.push((monomials(x, y, D), w, z));
        }
    }
    if s.samples.len() < coefficient_count(D) {
        return None;
    }
    let next = 1 - s.current;
    let c = moments
        .equations()
        .factor_into(MIN_RCOND, &mut s.factors[next])?;
    s.current = next;
    Some(c)
}

fn tangent_frame(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let seed = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else if n[1].abs() < 0.6 {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let t = sub(seed, scale(n, dot(seed, n)));
    let e1 = scale(t, 1.0 / norm(t));
    (e1, cross(n, e1))
}

fn fit_vertex(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    options: &JetOptions,
    s: &mut Scratch,
    keep_rows: bool,
) -> std::result::Result<VertexFit, VertexStatus> {
    if let Some(status) = one_ring_status(mesh, topology, i) {
        return Err(status);
    }
    let pos = mesh.positions();
    let (nn, h) = fan_normal_and_mean_edge(mesh, topology, i);
    let l = norm(nn);
    if !(l > 0.0) || !(h > 0.0) {
        return Err(VertexStatus::Degenerate);
    }
    let mut n = scale(nn, 1.0 / l);
    let inv_h = 1.0 / h;
    gather(topology, i, options, s, pos);
    let top = options.degree.clamp(2, 4);
    for degree in (2..=top).rev() {
        let (mut e1, mut e2) = tangent_frame(n);
        let Some(mut c) = solve_in_frame(s, (e1, e2, n), inv_h, degree, options.kernel, keep_rows)
        else {
            continue;
        };
        if options.refit_normal {
            let w = (1.0 + c[1] * c[1] + c[2] * c[2]).sqrt();
            let n2 = scale(add(n, add(scale(e1, -c[1]), scale(e2, -c[2]))), 1.0 / w);
            let (f1, f2) = tangent_frame(n2);
            match solve_in_frame(s, (f1, f2, n2), inv_h, degree, options.kernel, keep_rows) {
                Some(c2) => {
                    (e1, e2, n, c) = (f1, f2, n2, c2);
                }
                None if keep_rows => {
                    // Keep the first fit, but its rows need the first frame's monomials again.
                    solve_in_frame(s, (e1, e2, n), inv_h, degree, options.kernel, true);
                }
                None => {}
            }
        }
        return Ok(VertexFit {
            e1,
            e2,
            n,
            h,
            c,
            reduced: degree < top,
        });
    }
    Err(VertexStatus::Degenerate)
}

/// First and second derivatives of the height at the origin: `(zx, zy, zxx, zxy, zyy)`.
#[inline]
fn derivatives(c: &Coeffs) -> (f64, f64, f64, f64, f64) {
    (c[1], c[2], 2.0 * c[3], c[4], 2.0 * c[5])
}

/// One vertex's principal curvatures (physical units) from its fit.
fn principal(fit: &VertexFit) -> PrincipalCurvatures {
    let (zx, zy, zxx, zxy, zyy) = derivatives(&fit.c);
    let (g11, g12, g22) = (1.0 + zx * zx, zx * zy, 1.0 + zy * zy);
    let det = g11 * g22 - g12 * g12;
    let (gi11, gi12, gi22) = (g22 / det, -g12 / det, g11 / det);
    let w = det.sqrt();
    let (b11, b12, b22) = (-zxx / w, -zxy / w, -zyy / w);
    let t1 = add(fit.e1, scale(fit.n, zx));
    let t2 = add(fit.e2, scale(fit.n, zy));
    let normal = scale(
        add(fit.n, add(scale(fit.e1, -zx), scale(fit.e2, -zy))),
        1.0 / w,
    );
    let (k1, k2, d1) = principal_from_forms([gi11, gi12, gi22], [b11, b12, b22], t1, t2);
    let inv_h = 1.0 / fit.h;
    PrincipalCurvatures {
        k1: k1 * inv_h,
        k2: k2 * inv_h,
        d1,
        d2: cross(normal, d1),
        normal,
        status: status_of(fit),
    }
}

fn status_of(fit: &VertexFit) -> VertexStatus {
    if fit.reduced {
        VertexStatus::ReducedBasis
    } else {
        VertexStatus::Valid
    }
}

/// `pc`, or a degenerate vertex's zeros when anything in it is not finite.
fn checked(pc: PrincipalCurvatures) -> PrincipalCurvatures {
    let finite = [pc.k1, pc.k2]
        .iter()
        .chain(&pc.d1)
        .chain(&pc.normal)
        .all(|v| v.is_finite());
    if finite {
        pc
    } else {
        invalid_curvatures(VertexStatus::Degenerate)
    }
}

/// One vertex's curvatures, and the noise fallback's where it was fitted.
struct Candidates {
    main: PrincipalCurvatures,
    /// The fallback's curvatures, and how far its second derivatives are from the main
    /// fit's in units of their noise standard deviation per unit of height noise.
    fallback: Option<(PrincipalCurvatures, f64)>,
    /// Root-mean-square residual of the main fit's heights (scaled coordinates).
    residual: f64,
}

fn dot_coeffs(a: &Coeffs, b: &Coeffs) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

fn vertex_candidates(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    options: &JetOptions,
    s: &mut Scratch,
) -> Candidates {
    let adaptive = options.noise_adaptive && options.degree.clamp(2, 4) > FALLBACK_DEGREE;
    let only = |main| Candidates {
        main,
        fallback: None,
        residual: f64::NAN,
    };
    let fit = match fit_vertex(mesh, topology, i, options, s, adaptive) {
        Ok(fit) => fit,
        Err(status) => return only(invalid_curvatures(status)),
    };
    let main = checked(principal(&fit));
    if !adaptive || !main.status.is_valid() {
        return only(main);
    }
    // The standard deviations of the main fit's c₃, c₄, c₅ per unit of independent height noise:
    // c = M⁻¹ Σ ω_k z_k b_k, so sd(c_m) = σ (Σ_k (ω_k (M⁻¹ e_m)·b_k)²)^½.
    let mut unit = [[0.0; MAX_COEFFS]; 3];
    for (m, e) in unit.iter_mut().enumerate() {
        e[3 + m] = 1.0;
    }
    let u = s.factors[s.current].solve_many([&unit[0], &unit[1], &unit[2]]);
    let (mut gain2, mut rss) = ([0.0f64; 3], 0.0);
    for (b, w, z) in &s.rows {
        rss += (z - dot_coeffs(b, &fit.c)).powi(2);
        for m in 0..3 {
            gain2[m] += (w * dot_coeffs(&u[m], b)).powi(2);
        }
    }
    let residual = (rss / s.rows.len().max(1) as f64).sqrt();
    topology.k_ring(i, options.rings.max(1) + 1, &mut s.marks, &mut s.ring);
    fill_samples(i, s, mesh.positions());
    let frame = (fit.e1, fit.e2, fit.n);
    let Some(c) = solve_in_frame(
        s,
        frame,
        1.0 / fit.h,
        FALLBACK_DEGREE,
        Some(FALLBACK_KERNEL),
        false,
    ) else {
        return only(main);
    };
    let wide = checked(principal(&VertexFit { c, ..fit }));
    let distance = (0..3)
        .map(|m| (fit.c[3 + m] - c[3 + m]).abs() / gain2[m].sqrt())
        .fold(0.0f64, f64::max);
    Candidates {
        main,
        fallback: wide.status.is_valid().then_some((wide, distance)),
        residual,
    }
}

/// Per vertex, the fallback where it agrees with the main fit to within [`AGREEMENT`] noise
/// standard deviations, the noise being the median over the mesh of the main fits' residuals.
fn choose(candidates: Vec<Candidates>) -> Vec<PrincipalCurvatures> {
    let mut residuals: Vec<f64> = candidates
        .iter()
        .filter(|c| c.fallback.is_some() && c.residual.is_finite())
        .map(|c| c.residual)
        .collect();
    let noise = if residuals.is_empty() {
        0.0
    } else {
        let mid = residuals.len() / 2;
        *residuals.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    candidates
        .into_iter()
        .map(|c| match c.fallback {
            Some((wide, distance)) if distance <= AGREEMENT * noise => wide,
            _ => c.main,
        })
        .collect()
}

/// Principal curvatures, directions and normals of the jet at every vertex, with
/// [`JetOptions::default`].
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
///
/// # Examples
/// ```
/// use beltrami::{operator::jet, Topology};
/// let mesh = beltrami::shapes::icosphere(2.0, 3);
/// let topology = Topology::new(&mesh)?;
/// let pc = jet::principal_curvatures(&mesh, &topology)?;
/// // κ₁ = κ₂ = 1/r on the sphere of radius 2.
/// assert!(pc.k1.iter().chain(&pc.k2).all(|k| (k - 0.5).abs() < 5e-3));
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn principal_curvatures(
    mesh: &TriMesh,
    topology: &Topology,
) -> Result<PrincipalCurvatureField> {
    principal_curvatures_with(mesh, topology, &JetOptions::default())
}

/// [`principal_curvatures`] with chosen fitting options.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn principal_curvatures_with(
    mesh: &TriMesh,
    topology: &Topology,
    options: &JetOptions,
) -> Result<PrincipalCurvatureField> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    let candidates: Vec<Candidates> = (0..n)
        .into_par_iter()
        .map(|i| {
            SCRATCH
                .with(|cell| vertex_candidates(mesh, topology, i, options, &mut cell.borrow_mut()))
        })
        .collect();
    let per_vertex = choose(candidates);
    let mut out = PrincipalCurvatureField {
        k1: Vec::with_capacity(n),
        k2: Vec::with_capacity(n),
        mean: Vec::with_capacity(n),
        gaussian: Vec::with_capacity(n),
        d1: Vec::with_capacity(n),
        d2: Vec::with_capacity(n),
        normal: Vec::with_capacity(n),
        status: Vec::with_capacity(n),
    };
    for pc in per_vertex {
        out.k1.push(pc.k1);
        out.k2.push(pc.k2);
        out.mean.push(0.5 * (pc.k1 + pc.k2));
        out.gaussian.push(pc.k1 * pc.k2);
        out.d1.push(pc.d1);
        out.d2.push(pc.d2);
        out.normal.push(pc.normal);
        out.status.push(pc.status);
    }
    Ok(out)
}

/// Writes the jet's Laplace–Beltrami row at vertex `i` and returns its status.
pub(crate) fn jet_row(
    mesh: &TriMesh,
    topology: &Topology,
    i: usize,
    options: &JetOptions,
    row: &mut RowBuilder,
) -> VertexStatus {
    SCRATCH.with(|cell| {
        let s = &mut cell.borrow_mut();
        let fit = match fit_vertex(mesh, topology, i, options, s, true) {
            Ok(fit) => fit,
            Err(status) => return status,
        };
        let (zx, zy, zxx, zxy, zyy) = derivatives(&fit.c);
        let (g11, g12, g22) = (1.0 + zx * zx, zx * zy, 1.0 + zy * zy);
        let det = g11 * g22 - g12 * g12;
        let (gi11, gi12, gi22) = (g22 / det, -g12 / det, g11 / det);
        // ⟨t_l, t_ij⟩ = z_l z_ij on a graph, so s_l = g^{ij}⟨t_l, t_ij⟩ = z_l · trace.
        let trace = gi11 * zxx + 2.0 * gi12 * zxy + gi22 * zyy;
        let (s1, s2) = (zx * trace, zy * trace);
        let mut lambda = [0.0; MAX_COEFFS];
        lambda[1] = -(gi11 * s1 + gi12 * s2);
        lambda[2] = -(gi12 * s1 + gi22 * s2);
        lambda[3] = 2.0 * gi11;
        lambda[4] = 2.0 * gi12;
        lambda[5] = 2.0 * gi22;
        let u = s.factors[s.current].solve(&lambda);
        let inv_h2 = 1.0 / (fit.h * fit.h);
        for (q, (b, w, _)) in s.samples.iter().zip(&s.rows) {
            let ub: f64 = u.iter().zip(b).map(|(u, b)| u * b).sum();
            row.push(q.col, w * ub * inv_h2);
        }
        status_of(&fit)
    })
}

/// The jet's Laplace–Beltrami operator (`Scheme::Jet`), with [`JetOptions::default`].
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
///
/// # Examples
/// ```
/// use beltrami::{assemble, Scheme, Topology};
/// let mesh = beltrami::shapes::icosphere(1.0, 3);
/// let topology = Topology::new(&mesh)?;
/// let op = assemble(&mesh, &topology, Scheme::Jet)?;
/// let dx = op.apply_vec3(mesh.positions())?;
/// // κ₁ + κ₂ = 2 on the unit sphere.
/// assert!((beltrami::geometry::norm(dx[100]) - 2.0).abs() < 0.01);
/// # Ok::<(), beltrami::Error>(())
/// ```
pub fn jet(mesh: &TriMesh, topology: &Topology) -> Result<Operator> {
    jet_with(mesh, topology, &JetOptions::default())
}

/// [`jet`] with chosen fitting options.
///
/// # Errors
/// [`Topology::check_belongs_to`]'s errors when `topology` belongs to another mesh.
pub fn jet_with(mesh: &TriMesh, topology: &Topology, options: &JetOptions) -> Result<Operator> {
    crate::operator::check_topology(mesh, topology)?;
    let n = mesh.vertex_count();
    let (matrix, status) =
        assemble_rows(n, n, 1, |i, row| jet_row(mesh, topology, i, options, row))?;
    Ok(Operator::new(Scheme::Jet, matrix, status))
}
