//! Refinement of the initial patch to the density of the surrounding mesh (Liepa 2003,
//! Section 4): every vertex carries a scale σ (on the rim, the mean length of its mesh edges; a new
//! vertex, the mean of its triangle's corners); a triangle whose centroid `c` is farther than
//! `σ/α` from every corner, by both the centroid's and the corner's σ, is split at `c`, and the
//! patch's edges are then relaxed by Delaunay flips (an edge whose two opposite angles sum past π
//! is swapped). Passes repeat until no triangle splits.
//!
//! A hole of n rim vertices at the rim's density needs about n²/12 new vertices; when the patch's
//! area asks for more than `budget`, every σ is enlarged by the same factor so the patch stays
//! linear in n (coarser triangles in the middle of a very large hole).

use std::collections::HashMap;

use crate::geometry::{add, angle_at, dot, norm, scale, sub, triangle_area, unit_normal};

/// Liepa's density factor α = √2.
const ALPHA: f64 = std::f64::consts::SQRT_2;

/// The patch being built: its faces (mesh indices) and each vertex's scale σ.
pub struct Patch {
    /// Faces, oriented like the mesh.
    pub faces: Vec<[u32; 3]>,
    /// σ of every vertex of the patch.
    pub sigma: HashMap<u32, f64>,
}

fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Undirected edge → the (at most two) patch faces using it.
fn edge_faces(faces: &[[u32; 3]]) -> HashMap<(u32, u32), Vec<usize>> {
    let mut map: HashMap<(u32, u32), Vec<usize>> = HashMap::with_capacity(faces.len() * 2);
    for (f, t) in faces.iter().enumerate() {
        for e in 0..3 {
            map.entry(key(t[e], t[(e + 1) % 3])).or_default().push(f);
        }
    }
    map
}

/// Refines `patch` in place, appending new vertices to `positions`. `has_mesh_edge(a, b)` tells
/// whether the surrounding mesh already joins two rim vertices (a flip must not make such an
/// edge). At most `budget` vertices are added. With `keep_unfolded`, a flip that would fold a new
/// face against its other neighbour in the patch is refused.
pub fn refine(
    positions: &mut Vec<[f64; 3]>,
    patch: &mut Patch,
    has_mesh_edge: &dyn Fn(u32, u32) -> bool,
    budget: usize,
    keep_unfolded: bool,
) {
    let flip = Flipper {
        has_mesh_edge,
        keep_unfolded,
    };
    let p = |positions: &[[f64; 3]], v: u32| positions[v as usize];
    // Expected vertex count at the requested density: equilateral triangles of side about 1.2σ.
    let area: f64 = patch
        .faces
        .iter()
        .map(|t| triangle_area(p(positions, t[0]), p(positions, t[1]), p(positions, t[2])))
        .sum();
    let mean_sigma = patch.sigma.values().sum::<f64>() / patch.sigma.len().max(1) as f64;
    if mean_sigma > 0.0 {
        let side = 1.2 * mean_sigma;
        let expected = area / (0.433 * side * side) / 2.0;
        if expected > budget as f64 {
            let factor = (expected / budget as f64).sqrt();
            for s in patch.sigma.values_mut() {
                *s *= factor;
            }
        }
    }
    let first_new = positions.len();
    let mut edges = edge_faces(&patch.faces);
    relax_edges(positions, patch, &mut edges, &flip);
    loop {
        let mut split = false;
        let count = patch.faces.len();
        for f in 0..count {
            if positions.len() - first_new >= budget {
                break;
            }
            let t = patch.faces[f];
            let c = scale(
                add(
                    add(p(positions, t[0]), p(positions, t[1])),
                    p(positions, t[2]),
                ),
                1.0 / 3.0,
            );
            let sc = t.iter().map(|v| patch.sigma[v]).sum::<f64>() / 3.0;
            let splits = t.iter().all(|&v| {
                let d = ALPHA * norm(sub(c, p(positions, v)));
                d > sc && d > patch.sigma[&v]
            });
            if !splits {
                continue;
            }
            let n = positions.len() as u32;
            positions.push(c);
            patch.sigma.insert(n, sc);
            let [a, b, d] = t;
            let (f1, f2) = (patch.faces.len(), patch.faces.len() + 1);
            patch.faces[f] = [a, b, n];
            patch.faces.push([b, d, n]);
            patch.faces.push([d, a, n]);
            replace(&mut edges, key(b, d), f, f1);
            replace(&mut edges, key(d, a), f, f2);
            edges.insert(key(a, n), vec![f, f2]);
            edges.insert(key(b, n), vec![f, f1]);
            edges.insert(key(d, n), vec![f1, f2]);
            for e in [key(a, b), key(b, d), key(d, a)] {
                try_flip(positions, patch, &mut edges, e, &flip);
            }
            split = true;
        }
        if !split {
            break;
        }
        relax_edges(positions, patch, &mut edges, &flip);
    }
}

/// What a Delaunay flip must respect.
struct Flipper<'a> {
    has_mesh_edge: &'a dyn Fn(u32, u32) -> bool,
    keep_unfolded: bool,
}

fn replace(edges: &mut HashMap<(u32, u32), Vec<usize>>, e: (u32, u32), from: usize, to: usize) {
    if let Some(list) = edges.get_mut(&e) {
        for f in list.iter_mut() {
            if *f == from {
                *f = to;
            }
        }
    }
}

/// Delaunay flips until none applies (bounded by a number of sweeps).
fn relax_edges(
    positions: &[[f64; 3]],
    patch: &mut Patch,
    edges: &mut HashMap<(u32, u32), Vec<usize>>,
    flip: &Flipper,
) {
    for _ in 0..20 {
        let mut keys: Vec<(u32, u32)> = edges
            .iter()
            .filter(|(_, f)| f.len() == 2)
            .map(|(&e, _)| e)
            .collect();
        keys.sort_unstable();
        let mut flipped = false;
        for e in keys {
            flipped |= try_flip(positions, patch, edges, e, flip);
        }
        if !flipped {
            break;
        }
    }
}

/// The vertex of `t` after `a` and the one after that.
fn rotate_to(t: [u32; 3], a: u32) -> [u32; 3] {
    let k = t.iter().position(|&v| v == a).unwrap_or(0);
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
}

/// Swaps the interior edge `e` of the patch when the Delaunay criterion asks for it and the swap
/// neither folds the pair nor duplicates an edge.
fn try_flip(
    positions: &[[f64; 3]],
    patch: &mut Patch,
    edges: &mut HashMap<(u32, u32), Vec<usize>>,
    e: (u32, u32),
    flip: &Flipper,
) -> bool {
    let Some(list) = edges.get(&e) else {
        return false;
    };
    if list.len() != 2 {
        return false;
    }
    let (f1, f2) = (list[0], list[1]);
    // f1 = (a, b, c) traverses a → b; f2 = (b, a, d).
    let t1 = rotate_to(patch.faces[f1], e.0);
    let (a, b, c, f1, f2) = if t1[1] == e.1 {
        (t1[0], t1[1], t1[2], f1, f2)
    } else {
        let t2 = rotate_to(patch.faces[f2], e.0);
        (t2[0], t2[1], t2[2], f2, f1)
    };
    let d = rotate_to(patch.faces[f2], b)[2];
    if c == d || edges.contains_key(&key(c, d)) || (flip.has_mesh_edge)(c, d) {
        return false;
    }
    let p = |v: u32| positions[v as usize];
    let opposite = angle_at(p(c), p(a), p(b)) + angle_at(p(d), p(b), p(a));
    if opposite <= std::f64::consts::PI + 1e-12 {
        return false;
    }
    let (n1, n2) = (unit_normal(p(a), p(d), p(c)), unit_normal(p(d), p(b), p(c)));
    let before = add(unit_normal(p(a), p(b), p(c)), unit_normal(p(b), p(a), p(d)));
    if n1 == [0.0; 3] || n2 == [0.0; 3] || dot(n1, n2) <= 0.0 || dot(n1, before) <= 0.0 {
        return false;
    }
    // Nor, when asked, may it fold a new face against its other neighbour in the patch.
    for (x, y, n) in [(a, d, n1), (d, b, n2), (b, c, n2), (c, a, n1)] {
        let other = edges
            .get(&key(x, y))
            .and_then(|l| l.iter().copied().find(|&g| g != f1 && g != f2));
        if let Some(g) = other.filter(|_| flip.keep_unfolded) {
            let t = patch.faces[g];
            if dot(n, unit_normal(p(t[0]), p(t[1]), p(t[2]))) < 0.0 {
                return false;
            }
        }
    }
    patch.faces[f1] = [a, d, c];
    patch.faces[f2] = [d, b, c];
    edges.remove(&e);
    edges.insert(key(c, d), vec![f1, f2]);
    // (b, c) moved from f1 to f2; (a, d) from f2 to f1.
    replace(edges, key(b, c), f1, f2);
    replace(edges, key(a, d), f2, f1);
    true
}
