//! Tangential relaxation of a patch's new vertices: each moves half-way to the mean of its
//! neighbours, with the component along its normal removed, so the triangles even out without the
//! patch changing shape.

use crate::geometry::{add, cross, dot, norm, scale, sub};

/// Relaxes the vertices `free` of the faces `faces` for `iterations` Jacobi sweeps.
pub fn relax(positions: &mut [[f64; 3]], faces: &[[u32; 3]], free: &[u32], iterations: usize) {
    if free.is_empty() {
        return;
    }
    let local: std::collections::HashMap<u32, usize> =
        free.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); free.len()];
    let mut incident: Vec<Vec<usize>> = vec![Vec::new(); free.len()];
    for (f, t) in faces.iter().enumerate() {
        for e in 0..3 {
            if let Some(&i) = local.get(&t[e]) {
                incident[i].push(f);
                for o in [t[(e + 1) % 3], t[(e + 2) % 3]] {
                    if !neighbours[i].contains(&o) {
                        neighbours[i].push(o);
                    }
                }
            }
        }
    }
    for _ in 0..iterations {
        let moved: Vec<[f64; 3]> = free
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let p = positions[v as usize];
                if neighbours[i].is_empty() {
                    return p;
                }
                let mean = scale(
                    neighbours[i]
                        .iter()
                        .fold([0.0; 3], |acc, &j| add(acc, positions[j as usize])),
                    1.0 / neighbours[i].len() as f64,
                );
                let normal = incident[i].iter().fold([0.0; 3], |acc, &f| {
                    let t = faces[f];
                    let (a, b, c) = (
                        positions[t[0] as usize],
                        positions[t[1] as usize],
                        positions[t[2] as usize],
                    );
                    add(acc, cross(sub(b, a), sub(c, a)))
                });
                let l = norm(normal);
                let mut d = sub(mean, p);
                if l > 0.0 {
                    let n = scale(normal, 1.0 / l);
                    d = sub(d, scale(n, dot(d, n)));
                }
                add(p, scale(d, 0.5))
            })
            .collect();
        for (&v, p) in free.iter().zip(moved) {
            positions[v as usize] = p;
        }
    }
}
