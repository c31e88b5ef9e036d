//! A fill-reducing ordering by nested dissection on the graph of a symmetric sparse pattern, for
//! the Cholesky factorisation of the semi-implicit flow systems.
//!
//! The matrices of a flow step have the graph of the mesh (or its two-ring), a surface: nested
//! dissection orders each half before the separator between them, giving the `O(n log n)` fill and
//! `O(n^{3/2})` work of a planar graph, with large dense separator blocks at the top of the
//! elimination tree that the supernodal factorisation handles by dense kernels. Separators are
//! breadth-first level sets: the middle level of a level structure rooted at a pseudo-peripheral
//! vertex (George's automatic nested dissection). Cost: a few breadth-first searches per level of
//! dissection, `O(nnz · log n)` in all, well below that of minimum degree on large meshes.

/// Parts at or below this size are not dissected further: their vertices keep breadth-first order.
const LEAF: usize = 64;

/// The nested dissection ordering of the `n × n` pattern given in CSR form (both triangles, any
/// diagonal): `order[k]` is the original index eliminated `k`-th.
pub(crate) fn nested_dissection(n: usize, row_offsets: &[usize], cols: &[usize]) -> Vec<usize> {
    // part[v]: the part v belongs to (parts get fresh ids); SEPARATED once v has a position.
    const SEPARATED: u32 = u32::MAX;
    let mut part = vec![0u32; n];
    let mut next_id = 1u32;
    let mut level = vec![u32::MAX; n];
    let mut order = vec![0usize; n];
    let mut bfs = Vec::new();
    // (part id, vertices, first position of the range the part fills)
    let mut stack: Vec<(u32, Vec<usize>, usize)> = Vec::new();
    // Connected components of the whole graph first.
    let all: Vec<usize> = (0..n).collect();
    split_components(
        &all,
        0,
        row_offsets,
        cols,
        &mut part,
        &mut next_id,
        &mut stack,
        0,
    );
    while let Some((id, verts, start)) = stack.pop() {
        let (far, _) = levels(verts[0], id, row_offsets, cols, &part, &mut level, &mut bfs);
        reset(&bfs, &mut level);
        if bfs.len() < verts.len() {
            // A side of a separator may be disconnected: its components become parts.
            split_components(
                &verts,
                id,
                row_offsets,
                cols,
                &mut part,
                &mut next_id,
                &mut stack,
                start,
            );
            continue;
        }
        // Levels rooted at a pseudo-peripheral vertex: the last one reached from any start (one
        // sweep; more sweeps lengthen the structure little on meshes and cost a search each).
        // `level` keeps the distances until the part is split.
        let separator = (verts.len() > LEAF)
            .then(|| {
                let (_, depth) = levels(far, id, row_offsets, cols, &part, &mut level, &mut bfs);
                if depth < 2 {
                    reset(&bfs, &mut level);
                    return None;
                }
                // The level holding the median vertex in breadth-first order.
                Some(level[bfs[bfs.len() / 2]].clamp(1, depth - 1))
            })
            .flatten();
        match separator {
            None => {
                // A leaf (connected): breadth-first order, a banded profile, fills its range.
                for (k, &v) in bfs.iter().enumerate() {
                    order[start + k] = v;
                    part[v] = SEPARATED;
                }
            }
            Some(mid) => {
                // Separator last; the nearer side, then the farther one.
                let (mut near, mut far) = (Vec::new(), Vec::new());
                let mut end = start + verts.len();
                for &v in &verts {
                    let l = level[v];
                    if l == mid {
                        end -= 1;
                        order[end] = v;
                        part[v] = SEPARATED;
                    } else if l < mid {
                        near.push(v);
                    } else {
                        far.push(v);
                    }
                }
                reset(&bfs, &mut level);
                let near_len = near.len();
                for (side, first) in [(near, start), (far, start + near_len)] {
                    if side.is_empty() {
                        continue;
                    }
                    for &v in &side {
                        part[v] = next_id;
                    }
                    stack.push((next_id, side, first));
                    next_id += 1;
                }
            }
        }
    }
    order
}

/// Breadth-first levels from `root` within part `id`: fills `bfs` with the visit order and `level`
/// with the distances; returns the last vertex visited and the depth.
fn levels(
    root: usize,
    id: u32,
    row_offsets: &[usize],
    cols: &[usize],
    part: &[u32],
    level: &mut [u32],
    bfs: &mut Vec<usize>,
) -> (usize, u32) {
    bfs.clear();
    bfs.push(root);
    level[root] = 0;
    let mut head = 0;
    while head < bfs.len() {
        let u = bfs[head];
        head += 1;
        let next = level[u] + 1;
        for &j in &cols[row_offsets[u]..row_offsets[u + 1]] {
            if part[j] == id && level[j] == u32::MAX {
                level[j] = next;
                bfs.push(j);
            }
        }
    }
    let last = *bfs.last().expect("root visited");
    (last, level[last])
}

fn reset(bfs: &[usize], level: &mut [u32]) {
    for &v in bfs {
        level[v] = u32::MAX;
    }
}

/// Pushes the connected components of the vertices of `verts` still in part `id` as new parts,
/// filling consecutive ranges from `start`.
#[allow(clippy::too_many_arguments)]
fn split_components(
    verts: &[usize],
    id: u32,
    row_offsets: &[usize],
    cols: &[usize],
    part: &mut [u32],
    next_id: &mut u32,
    stack: &mut Vec<(u32, Vec<usize>, usize)>,
    mut start: usize,
) {
    for &s in verts {
        if part[s] != id {
            continue;
        }
        let new = *next_id;
        *next_id += 1;
        let mut comp = vec![s];
        part[s] = new;
        let mut head = 0;
        while head < comp.len() {
            let u = comp[head];
            head += 1;
            for &j in &cols[row_offsets[u]..row_offsets[u + 1]] {
                if part[j] == id {
                    part[j] = new;
                    comp.push(j);
                }
            }
        }
        let len = comp.len();
        stack.push((new, comp, start));
        start += len;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use faer::perm::PermRef;
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
    };
    use faer::sparse::SymbolicSparseColMatRef;
    use faer::Side;

    /// The 5-point pattern of a `w × h` grid.
    fn grid(w: usize, h: usize) -> (Vec<usize>, Vec<usize>) {
        let mut ro = vec![0];
        let mut cols = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let mut row = vec![i];
                if x > 0 {
                    row.push(i - 1);
                }
                if x + 1 < w {
                    row.push(i + 1);
                }
                if y > 0 {
                    row.push(i - w);
                }
                if y + 1 < h {
                    row.push(i + w);
                }
                row.sort();
                cols.extend(row);
                ro.push(cols.len());
            }
        }
        (ro, cols)
    }

    /// On a grid the ordering is a permutation, and faer's symbolic Cholesky finds its fill well
    /// below that of the banded natural order (≈ n·w) and close to that of minimum degree.
    #[test]
    fn orders_a_grid_with_little_fill() {
        let (w, h) = (120usize, 100usize);
        let n = w * h;
        let (ro, cols) = grid(w, h);
        let order = nested_dissection(n, &ro, &cols);
        let mut inverse = vec![usize::MAX; n];
        for (k, &v) in order.iter().enumerate() {
            assert_eq!(inverse[v], usize::MAX, "vertex {v} ordered twice");
            inverse[v] = k;
        }
        let pattern = SymbolicSparseColMatRef::new_checked(n, n, &ro, None, &cols);
        let fill = |ord| {
            factorize_symbolic_cholesky(
                pattern,
                Side::Lower,
                ord,
                CholeskySymbolicParams::default(),
            )
            .unwrap()
            .len_val()
        };
        let nd = fill(SymmetricOrdering::Custom(PermRef::new_checked(
            &order, &inverse, n,
        )));
        let natural = fill(SymmetricOrdering::Identity);
        let amd = fill(SymmetricOrdering::Amd);
        assert!(2 * nd < natural, "nd {nd}, natural {natural}");
        assert!(nd < 2 * amd, "nd {nd}, amd {amd}");
    }
}
