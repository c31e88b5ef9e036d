//! Fairing by the steady state of a flow, solved directly: `Δᵏx = 0` on the free vertices, with
//! every other vertex held (k = 1 membrane/G⁰, k = 2 thin plate/G¹, k = 3 minimum variation/G²;
//! the k rings of held vertices around the patch fix position, tangent plane and curvature).
//!
//! Δ is the cotangent Laplacian with the mixed-area mass (Meyer et al. 2003), `Δ = −M⁻¹K` with
//! `K` the cotangent stiffness. `M Δᵏ = ±K (M⁻¹K)ᵏ⁻¹`, so the system solved is
//! `A_FF x_F = −A_FH x_H` with `A = K (M⁻¹K)ᵏ⁻¹`: symmetric positive definite on the free
//! vertices, factorised once by sparse Cholesky for the three coordinates. No time step.

use std::collections::HashMap;

use crate::error::{Error, Result};
use crate::flow::SparseSolver;
use crate::geometry::{cot_at, mixed_area_at};

/// Solves in a row, each with the weights and masses of the previous solution: the first one's
/// come from the initial patch (flat, or dented), whose angles and areas are not the faired
/// surface's.
pub const PASSES: usize = 3;

/// Vertex → incident faces, as CSR arrays over the whole mesh.
pub struct Incidence {
    offsets: Vec<usize>,
    faces: Vec<u32>,
}

impl Incidence {
    /// Builds the incidence of `faces` over `vertex_count` vertices.
    pub fn new(vertex_count: usize, faces: &[[u32; 3]]) -> Self {
        let mut offsets = vec![0usize; vertex_count + 1];
        for t in faces {
            for &v in t {
                offsets[v as usize + 1] += 1;
            }
        }
        for i in 0..vertex_count {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut list = vec![0u32; offsets[vertex_count]];
        for (f, t) in faces.iter().enumerate() {
            for &v in t {
                list[fill[v as usize]] = f as u32;
                fill[v as usize] += 1;
            }
        }
        Self {
            offsets,
            faces: list,
        }
    }

    /// The faces at vertex `v`.
    pub fn at(&self, v: u32) -> &[u32] {
        &self.faces[self.offsets[v as usize]..self.offsets[v as usize + 1]]
    }
}

/// Row `v` of `K` (cotangent stiffness: `K_vv = Σ w`, `K_vj = −w_vj`) and `M_v` (mixed area).
fn stiffness_row(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    incidence: &Incidence,
    v: u32,
) -> (Vec<(u32, f64)>, f64) {
    let mut row: Vec<(u32, f64)> = Vec::new();
    let mut mass = 0.0;
    let mut diagonal = 0.0;
    let p = |i: u32| positions[i as usize];
    for &f in incidence.at(v) {
        let t = faces[f as usize];
        let k = t.iter().position(|&x| x == v).unwrap_or(0);
        let (j, l) = (t[(k + 1) % 3], t[(k + 2) % 3]);
        // Edge (v, j) is opposite l; edge (v, l) opposite j.
        let wj = 0.5 * cot_at(p(l), p(v), p(j));
        let wl = 0.5 * cot_at(p(j), p(v), p(l));
        row.push((j, -wj));
        row.push((l, -wl));
        diagonal += wj + wl;
        mass += mixed_area_at(p(v), p(j), p(l));
    }
    row.push((v, diagonal));
    (row, mass)
}

/// Solves `Δᵏx = 0` for the vertices flagged in `free` (all positions of the others held) and
/// writes the solution into `positions`.
///
/// # Errors
/// [`Error::FactorizationFailed`] for a singular system (a free vertex not connected to any held
/// one, degenerate triangles), [`Error::InvalidOption`] for `k` outside 1…3.
pub fn solve(
    positions: &mut [[f64; 3]],
    faces: &[[u32; 3]],
    incidence: &Incidence,
    free: &[u32],
    k: usize,
) -> Result<()> {
    if !(1..=3).contains(&k) {
        return Err(Error::InvalidOption {
            name: "continuity",
            message: format!("the steady state of Δ^{k} is not offered; 1, 2 or 3"),
        });
    }
    if free.is_empty() {
        return Ok(());
    }
    let local: HashMap<u32, usize> = free.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    // Rows of M⁻¹K for the vertices within k − 1 rings of the free ones, computed on demand.
    let mut scaled: HashMap<u32, Vec<(u32, f64)>> = HashMap::new();
    let accumulate = |row: &[(u32, f64)],
                      scaled: &mut HashMap<u32, Vec<(u32, f64)>>|
     -> Result<Vec<(u32, f64)>> {
        let mut acc: Vec<(u32, f64)> = Vec::new();
        for &(j, w) in row {
            if let std::collections::hash_map::Entry::Vacant(slot) = scaled.entry(j) {
                let (r, m) = stiffness_row(positions, faces, incidence, j);
                if !(m > 0.0) {
                    return Err(Error::FactorizationFailed {
                        message: format!("vertex {j} has no area"),
                    });
                }
                slot.insert(r.into_iter().map(|(x, y)| (x, y / m)).collect());
            }
            acc.extend(scaled[&j].iter().map(|&(l, y)| (l, w * y)));
        }
        Ok(merge(acc))
    };
    let n = free.len();
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::with_capacity(n);
    let mut rhs = vec![0.0; 3 * n];
    for (i, &v) in free.iter().enumerate() {
        let (mut row, _) = stiffness_row(positions, faces, incidence, v);
        for _ in 1..k {
            row = accumulate(&row, &mut scaled)?;
        }
        let mut entries = Vec::with_capacity(row.len());
        for (j, w) in merge(row) {
            if let Some(&c) = local.get(&j) {
                entries.push((c, w));
            } else {
                let q = positions[j as usize];
                for c in 0..3 {
                    rhs[c * n + i] -= w * q[c];
                }
            }
        }
        entries.sort_unstable_by_key(|e| e.0);
        rows.push(entries);
    }
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0);
    let (mut cols, mut values) = (Vec::new(), Vec::new());
    for r in &rows {
        for &(c, w) in r {
            cols.push(c);
            values.push(w);
        }
        offsets.push(cols.len());
    }
    let mut solver = SparseSolver::new();
    solver.factorize(n, &offsets, &cols, &values, true)?;
    solver.solve_in_place(&mut rhs, 3)?;
    for (i, &v) in free.iter().enumerate() {
        positions[v as usize] = [rhs[i], rhs[n + i], rhs[2 * n + i]];
    }
    Ok(())
}

/// Sums the entries of equal index, in index order (deterministic, unlike a hash map's order).
fn merge(mut entries: Vec<(u32, f64)>) -> Vec<(u32, f64)> {
    entries.sort_by_key(|e| e.0);
    let mut out: Vec<(u32, f64)> = Vec::with_capacity(entries.len());
    for (j, w) in entries {
        match out.last_mut() {
            Some(last) if last.0 == j => last.1 += w,
            _ => out.push((j, w)),
        }
    }
    out
}
