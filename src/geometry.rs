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

/// Area of the triangle `(a, b, c)`.
#[inline]
pub fn triangle_area(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    0.5 * norm(cross(sub(b, a), sub(c, a)))
}

/// Whether the triangle's doubled area is below `1e-14` times its longest edge squared: below that no
/// cotangent, normal or gradient of it is trustworthy.
#[inline]
pub fn is_degenerate(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> bool {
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
    let (u, v) = (sub(b, apex), sub(c, apex));
    dot(u, v) / norm(cross(u, v))
}

/// Angle at `apex` in the triangle `(apex, b, c)`, in radians; robust for tiny and obtuse angles.
#[inline]
pub fn angle_at(apex: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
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
    let n = cross(sub(b, a), sub(c, a));
    let l = norm(n);
    if l > 0.0 {
        scale(n, 1.0 / l)
    } else {
        [0.0; 3]
    }
}
