//! Small geometric building blocks shared by the operators: vector arithmetic on `[f64; 3]`,
//! triangle areas, corner cotangents, and the mixed Voronoi split of a triangle (Meyer et al. 2002).
//!
//! Kept as plain functions on arrays so the hot loops stay allocation-free and inline.

/// `a − b`.
#[inline]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a + b`.
#[inline]
pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `s · a`.
#[inline]
pub fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Dot product.
#[inline]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
#[inline]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean norm.
#[inline]
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Area of the triangle `(a, b, c)`; `+∞` when it exceeds `f64::MAX` (edges beyond about 1e154), `0` below about 1e-162.
#[inline]
pub fn triangle_area(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    if let Some(([a, b, c], unit)) = rescaled(a, b, c) {
        return 0.5 * norm(cross(sub(b, a), sub(c, a))) * unit * unit;
    }
    0.5 * norm(cross(sub(b, a), sub(c, a)))
}

/// Edge components whose fourth powers (the squared cross product in a doubled area) stay normal
/// doubles: beyond these `dot`/`cross` over- or underflow and ratios of them (cotangents, the
/// degeneracy test) are lost.
const SAFE_EDGE_MIN: f64 = 1e-70;
const SAFE_EDGE_MAX: f64 = 1e70;

/// The triangle `(a, b, c)` moved to `a = 0` and scaled by a power of two so its largest edge
/// component is in `[1, 2)`, with the length unit to scale results back (`edge = scaled · unit`);
/// `None` when its edges are safe as they are, so ordinary meshes keep bit-identical results.
///
/// Powers of two scale exactly, so the scaled triangle is the same triangle up to one rounding of
/// the translated corners; the first halving keeps `b − a` finite for corners near `±f64::MAX`.
#[inline]
fn rescaled(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Option<([[f64; 3]; 3], f64)> {
    let largest = |v: [f64; 3]| v[0].abs().max(v[1].abs()).max(v[2].abs());
    let (ab, ac) = (sub(b, a), sub(c, a));
    let m = largest(ab).max(largest(ac)).max(largest(sub(c, b)));
    if m < SAFE_EDGE_MAX && (m > SAFE_EDGE_MIN || m == 0.0) {
        return None;
    }
    if !m.is_finite() && !(a.iter().chain(&b).chain(&c).all(|x| x.is_finite())) {
        return None; // non-finite input: leave it to the plain formulas (NaN counts as degenerate)
    }
    let (ab, ac) = if m.is_finite() {
        (ab, ac)
    } else {
        let h = |v: [f64; 3]| scale(v, 0.5);
        (sub(h(b), h(a)), sub(h(c), h(a)))
    };
    let halved = if m.is_finite() { 1.0 } else { 2.0 };
    let largest_edge =
        |ab: [f64; 3], ac: [f64; 3]| largest(ab).max(largest(ac)).max(largest(sub(ac, ab)));
    // Subnormal edges are first lifted, so the exponent below is read from a normal double.
    let lift = 2f64.powi(600);
    let (ab, ac, unlift) = if largest_edge(ab, ac) < f64::MIN_POSITIVE {
        (scale(ab, lift), scale(ac, lift), 1.0 / lift)
    } else {
        (ab, ac, 1.0)
    };
    // e with 2^e ≤ m < 2^(e+1); the factor 2^-e applied in two halves so each stays a normal double.
    let e = ((largest_edge(ab, ac).to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let (e1, e2) = (e / 2, e - e / 2);
    let down = |v: [f64; 3]| scale(scale(v, 2f64.powi(-e1)), 2f64.powi(-e2));
    let unit = 2f64.powi(e1) * 2f64.powi(e2) * halved * unlift;
    Some(([[0.0; 3], down(ab), down(ac)], unit))
}

/// Whether the triangle's doubled area is below `1e-14` times its longest edge squared: below that no
/// cotangent, normal or gradient of it is trustworthy.
#[inline]
pub fn is_degenerate(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> bool {
    // The test is a ratio, so it can be taken on the rescaled triangle when the squares would
    // overflow (coordinates beyond about 1e154) or underflow.
    let (a, b, c) = match rescaled(a, b, c) {
        Some(([a, b, c], _)) => (a, b, c),
        None => (a, b, c),
    };
    let (ab, bc, ca) = (sub(b, a), sub(c, b), sub(a, c));
    // Plain comparisons, not `f64::max`: a squared length is never NaN (finite coordinates differ
    // by at most infinity), so `max`'s NaN handling would only cost instructions.
    let larger = |x: f64, y: f64| if x > y { x } else { y };
    let longest = larger(larger(dot(ab, ab), dot(bc, bc)), dot(ca, ca));
    let doubled = norm(cross(ab, sub(c, a)));
    !(doubled > 1e-14 * longest) // also true for NaN
}

/// Cotangent of the angle at `apex` in the triangle `(apex, b, c)`.
#[inline]
pub fn cot_at(apex: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    if let Some(([apex, b, c], _)) = rescaled(apex, b, c) {
        let (u, v) = (sub(b, apex), sub(c, apex));
        return dot(u, v) / norm(cross(u, v));
    }
    let (u, v) = (sub(b, apex), sub(c, apex));
    dot(u, v) / norm(cross(u, v))
}

/// Angle at `apex` in the triangle `(apex, b, c)`, in radians; robust for tiny and obtuse angles.
#[inline]
pub fn angle_at(apex: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    if let Some(([apex, b, c], _)) = rescaled(apex, b, c) {
        let (u, v) = (sub(b, apex), sub(c, apex));
        return norm(cross(u, v)).atan2(dot(u, v));
    }
    let (u, v) = (sub(b, apex), sub(c, apex));
    norm(cross(u, v)).atan2(dot(u, v))
}

/// The share of triangle `(p, q, r)` that belongs to corner `p` in Meyer et al.'s mixed area:
/// the Voronoi region when the triangle is not obtuse; half the area when the angle at `p` is obtuse,
/// a quarter when another angle is.
#[inline]
pub fn mixed_area_at(p: [f64; 3], q: [f64; 3], r: [f64; 3]) -> f64 {
    let (pq, pr, qr) = (sub(q, p), sub(r, p), sub(r, q));
    let area = 0.5 * norm(cross(pq, pr));
    if dot(pq, pr) < 0.0 {
        return 0.5 * area;
    }
    if dot(scale(pq, -1.0), qr) < 0.0 || dot(pr, qr) < 0.0 {
        return 0.25 * area;
    }
    // Voronoi: (|pr|² cot q + |pq|² cot r) / 8.
    let cot_q = cot_at(q, p, r);
    let cot_r = cot_at(r, p, q);
    (dot(pr, pr) * cot_q + dot(pq, pq) * cot_r) / 8.0
}

/// Unit normal of the triangle `(a, b, c)` by the right-hand rule (zero for a degenerate one).
#[inline]
pub fn unit_normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let (a, b, c) = match rescaled(a, b, c) {
        Some(([a, b, c], _)) => (a, b, c),
        None => (a, b, c),
    };
    let n = cross(sub(b, a), sub(c, a));
    let l = norm(n);
    if l > 0.0 {
        scale(n, 1.0 / l)
    } else {
        [0.0; 3]
    }
}

/// Principal curvatures `k1 ≥ k2` and the unit direction of `k1` of a parametric surface patch
/// with tangents `t1`, `t2`, inverse metric `ginv = [g¹¹, g¹², g²²]` and second fundamental form
/// `b = [b₁₁, b₁₂, b₂₂]`: the eigen-decomposition of the shape operator `S = G⁻¹B` (real
/// eigenvalues, since G and B are symmetric and G > 0). At an umbilic every direction is
/// principal, and `t1`'s is returned.
pub fn principal_from_forms(
    ginv: [f64; 3],
    b: [f64; 3],
    t1: [f64; 3],
    t2: [f64; 3],
) -> (f64, f64, [f64; 3]) {
    let [gi11, gi12, gi22] = ginv;
    let [b11, b12, b22] = b;
    let (s11, s12, s21, s22) = (
        gi11 * b11 + gi12 * b12,
        gi11 * b12 + gi12 * b22,
        gi12 * b11 + gi22 * b12,
        gi12 * b12 + gi22 * b22,
    );
    let half = 0.5 * (s11 + s22);
    let disc = (0.25 * (s11 - s22) * (s11 - s22) + s12 * s21)
        .max(0.0)
        .sqrt();
    let (k1, k2) = (half + disc, half - disc);
    let va = [s12, k1 - s11];
    let vb = [k1 - s22, s21];
    let v = if va[0].hypot(va[1]) >= vb[0].hypot(vb[1]) {
        va
    } else {
        vb
    };
    let d = add(scale(t1, v[0]), scale(t2, v[1]));
    let dl = norm(d);
    let d1 = if dl > 1e-300 && v[0].hypot(v[1]) > 1e-12 * (s11.abs() + s22.abs() + 1e-300) {
        scale(d, 1.0 / dl)
    } else {
        scale(t1, 1.0 / norm(t1))
    };
    (k1, k2, d1)
}
