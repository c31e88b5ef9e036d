//! The initial patch of a hole: Liepa's minimum-weight triangulation of the boundary loop.
//!
//! A triangulation of the polygon `v_0 … v_{n−1}` is chosen by dynamic programming (Liepa 2003,
//! Section 3; the same search as CGAL's and pmp's) minimising, lexicographically, first the largest
//! dihedral angle between a new triangle and its neighbours (the other new triangles, and the
//! mesh's faces across the loop's edges), then the total area. The search is O(n³), so it runs
//! only on loops of at most [`DYNAMIC_PROGRAMMING_MAX`] vertices; a longer polygon is first split
//! by its shortest chord between two vertices half the polygon apart (never an edge the mesh
//! already has), recursively, so the work is O(n log n + n·D²) and the patch has n − 2 triangles.
//! No vertex is added here; density is the refinement's job.

use std::collections::HashSet;

use crate::geometry::{dot, norm, sub, triangle_area, unit_normal};

/// Polygons up to this many vertices are triangulated by the O(n³) search; longer ones are split.
pub const DYNAMIC_PROGRAMMING_MAX: usize = 64;

/// One polygon to triangulate: its vertices (mesh indices, in the patch's orientation) and, for
/// each side `(v_k, v_{k+1})` (the last one closing to `v_0`), the third vertex of the face across
/// it when one is known.
pub struct Polygon {
    /// Vertices, in order.
    pub vertices: Vec<u32>,
    /// Third vertex of the face across side `k`, if any.
    pub across: Vec<Option<u32>>,
}

/// Triangulates `polygon`, appending triangles (mesh indices, consistently oriented with the
/// polygon's order) to `faces`. `has_edge(a, b)` tells whether the mesh already has the edge; such
/// chords are never used. Returns false when no triangulation avoids them.
pub fn triangulate(
    positions: &[[f64; 3]],
    polygon: Polygon,
    has_edge: &dyn Fn(u32, u32) -> bool,
    faces: &mut Vec<[u32; 3]>,
) -> bool {
    let mut used = HashSet::new();
    let mut stack = vec![polygon];
    while let Some(p) = stack.pop() {
        let n = p.vertices.len();
        if n < 3 {
            continue;
        }
        if n <= DYNAMIC_PROGRAMMING_MAX {
            if !minimum_weight(positions, &p, has_edge, &mut used, faces) {
                return false;
            }
            continue;
        }
        let Some((i, j)) = split_chord(positions, &p, has_edge, &used) else {
            return false;
        };
        used.insert(key(p.vertices[i], p.vertices[j]));
        // The two halves share the chord (v_i, v_j); neither knows the other's triangle across it.
        let first = Polygon {
            vertices: p.vertices[i..=j].to_vec(),
            across: p.across[i..j].iter().copied().chain([None]).collect(),
        };
        let second = Polygon {
            vertices: p.vertices[j..]
                .iter()
                .chain(&p.vertices[..=i])
                .copied()
                .collect(),
            across: p.across[j..]
                .iter()
                .chain(&p.across[..i])
                .copied()
                .chain([None])
                .collect(),
        };
        stack.push(first);
        stack.push(second);
    }
    true
}

fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// The shortest admissible chord `(i, i + n/2)`, `i < j`.
fn split_chord(
    positions: &[[f64; 3]],
    p: &Polygon,
    has_edge: &dyn Fn(u32, u32) -> bool,
    used: &HashSet<(u32, u32)>,
) -> Option<(usize, usize)> {
    let n = p.vertices.len();
    let half = n / 2;
    let mut best: Option<(f64, usize, usize)> = None;
    for i in 0..n {
        let j = (i + half) % n;
        let (a, b) = (p.vertices[i], p.vertices[j]);
        if a == b || has_edge(a, b) || used.contains(&key(a, b)) {
            continue;
        }
        let d = norm(sub(positions[a as usize], positions[b as usize]));
        if best.map_or(true, |(bd, _, _)| d < bd) {
            best = Some((d, i.min(j), i.max(j)));
        }
    }
    best.map(|(_, i, j)| (i, j))
}

/// The weight of Liepa's search: largest dihedral angle, then area.
#[derive(Clone, Copy, PartialEq)]
struct Weight {
    angle: f64,
    area: f64,
}

impl Weight {
    const INFINITE: Weight = Weight {
        angle: f64::INFINITY,
        area: f64::INFINITY,
    };
    fn less(self, other: Weight) -> bool {
        self.angle < other.angle || (self.angle == other.angle && self.area < other.area)
    }
    fn join(self, other: Weight) -> Weight {
        Weight {
            angle: self.angle.max(other.angle),
            area: self.area + other.area,
        }
    }
}

/// Angle between the normal of triangle `(a, b, c)` and that of its neighbour `(b, a, d)` across
/// the edge `(a, b)`; π for a degenerate one, so the search avoids it.
fn dihedral(positions: &[[f64; 3]], a: u32, b: u32, c: u32, d: u32) -> f64 {
    let p = |v: u32| positions[v as usize];
    let n1 = unit_normal(p(a), p(b), p(c));
    let n2 = unit_normal(p(b), p(a), p(d));
    if n1 == [0.0; 3] || n2 == [0.0; 3] {
        return std::f64::consts::PI;
    }
    dot(n1, n2).clamp(-1.0, 1.0).acos()
}

/// Liepa's search on `p`, appending its triangles to `faces`; false when every triangulation needs
/// a chord the mesh or `used` already has.
fn minimum_weight(
    positions: &[[f64; 3]],
    p: &Polygon,
    has_edge: &dyn Fn(u32, u32) -> bool,
    used: &mut HashSet<(u32, u32)>,
    faces: &mut Vec<[u32; 3]>,
) -> bool {
    let v = &p.vertices;
    let n = v.len();
    let mut weight = vec![Weight::INFINITE; n * n];
    let mut lambda = vec![usize::MAX; n * n];
    for i in 0..n - 1 {
        weight[i * n + i + 1] = Weight {
            angle: 0.0,
            area: 0.0,
        };
    }
    // A chord is admissible when it joins different vertices the mesh does not already join (the
    // loop's own sides are always admissible).
    let chord_ok = |i: usize, k: usize| -> bool {
        k == i + 1
            || (i == 0 && k == n - 1)
            || (v[i] != v[k] && !has_edge(v[i], v[k]) && !used.contains(&key(v[i], v[k])))
    };
    for span in 2..n {
        for i in 0..n - span {
            let k = i + span;
            if !chord_ok(i, k) {
                continue;
            }
            let mut best = Weight::INFINITE;
            let mut best_m = usize::MAX;
            for m in i + 1..k {
                let (left, right) = (weight[i * n + m], weight[m * n + k]);
                if left.angle.is_infinite() || right.angle.is_infinite() {
                    continue;
                }
                if v[i] == v[m] || v[m] == v[k] || v[i] == v[k] {
                    continue;
                }
                let w = left
                    .join(right)
                    .join(triangle_weight(positions, p, &lambda, i, m, k));
                if w.less(best) {
                    best = w;
                    best_m = m;
                }
            }
            weight[i * n + k] = best;
            lambda[i * n + k] = best_m;
        }
    }
    if lambda[n - 1] == usize::MAX {
        return false;
    }
    emit_triangles(v, &lambda, used, faces);
    true
}

/// The weight of the triangle `(v_i, v_m, v_k)` the search tries on the chord `(i, k)`: its largest
/// dihedral angle with its neighbours across `(v_i, v_m)` and `(v_m, v_k)` (the polygon's known
/// face, or the triangle the search chose there) and, closing the loop, across `(v_k, v_i)`; and its
/// area.
fn triangle_weight(
    positions: &[[f64; 3]],
    p: &Polygon,
    lambda: &[usize],
    i: usize,
    m: usize,
    k: usize,
) -> Weight {
    let v = &p.vertices;
    let n = v.len();
    let (a, b, c) = (v[i], v[m], v[k]);
    let opposite = |x: usize, y: usize| -> Option<u32> {
        if y == x + 1 {
            p.across[x]
        } else {
            Some(v[lambda[x * n + y]])
        }
    };
    let mut angle: f64 = 0.0;
    if let Some(d) = opposite(i, m) {
        angle = angle.max(dihedral(positions, a, b, c, d));
    }
    if let Some(d) = opposite(m, k) {
        angle = angle.max(dihedral(positions, b, c, a, d));
    }
    if i == 0 && k == n - 1 {
        if let Some(d) = p.across[n - 1] {
            angle = angle.max(dihedral(positions, c, a, b, d));
        }
    }
    let area = triangle_area(
        positions[a as usize],
        positions[b as usize],
        positions[c as usize],
    );
    Weight { angle, area }
}

/// Appends the triangles the search chose (`lambda`, per chord, its apex) from the whole polygon
/// down, and records their chords in `used`.
fn emit_triangles(
    v: &[u32],
    lambda: &[usize],
    used: &mut HashSet<(u32, u32)>,
    faces: &mut Vec<[u32; 3]>,
) {
    let n = v.len();
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, k)) = stack.pop() {
        if k < i + 2 {
            continue;
        }
        let m = lambda[i * n + k];
        faces.push([v[i], v[m], v[k]]);
        if m > i + 1 {
            used.insert(key(v[i], v[m]));
        }
        if k > m + 1 {
            used.insert(key(v[m], v[k]));
        }
        stack.push((i, m));
        stack.push((m, k));
    }
}
