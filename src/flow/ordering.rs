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

/// `part[v]` once `v` has its position.
const SEPARATED: u32 = u32::MAX;

/// A part waiting to be ordered: (part id, vertices, first position of the range it fills).
type Part = (u32, Vec<usize>, usize);

/// The nested dissection ordering of the `n × n` pattern given in CSR form (both triangles, any
/// diagonal): `order[k]` is the original index eliminated `k`-th.
pub(crate) fn nested_dissection(n: usize, row_offsets: &[usize], cols: &[usize]) -> Vec<usize> {
    let mut d = Dissection {
        row_offsets,
        cols,
        part: vec![0u32; n],
        next_id: 1,
        level: vec![u32::MAX; n],
        order: vec![0usize; n],
        bfs: Vec::new(),
        stack: Vec::new(),
    };
    // Connected components of the whole graph first.
    let all: Vec<usize> = (0..n).collect();
    d.split_components(&all, 0, 0);
    while let Some((id, verts, start)) = d.stack.pop() {
        let (far, _) = d.levels(verts[0], id);
        d.reset_levels();
        if d.bfs.len() < verts.len() {
            // A side of a separator may be disconnected: its components become parts.
            d.split_components(&verts, id, start);
            continue;
        }
        let separator = if verts.len() > LEAF {
            d.separator_level(far, id)
        } else {
            None
        };
        match separator {
            None => d.place_leaf(start),
            Some(mid) => d.dissect(&verts, start, mid),
        }
    }
    d.order
}

/// The state of [`nested_dissection`] on one graph.
struct Dissection<'a> {
    row_offsets: &'a [usize],
    cols: &'a [usize],
    /// The part each vertex belongs to (parts get fresh ids), or [`SEPARATED`].
    part: Vec<u32>,
    next_id: u32,
    /// Breadth-first distances, `u32::MAX` where none.
    level: Vec<u32>,
    order: Vec<usize>,
    /// The last breadth-first visit order.
    bfs: Vec<usize>,
    stack: Vec<Part>,
}

impl Dissection<'_> {
    /// Breadth-first levels from `root` within part `id`: fills `bfs` with the visit order and
    /// `level` with the distances; returns the last vertex visited and the depth.
    fn levels(&mut self, root: usize, id: u32) -> (usize, u32) {
        let (cols, row_offsets) = (self.cols, self.row_offsets);
        let (bfs, level, part) = (&mut self.bfs, &mut self.level, &self.part);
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

    /// Clears the levels of the last search.
    fn reset_levels(&mut self) {
        for &v in &self.bfs {
            self.level[v] = u32::MAX;
        }
    }

    /// The separator of part `id`: a middle level of the structure rooted at a pseudo-peripheral
    /// vertex, the last one `far` reached from any start (one sweep; more sweeps lengthen the
    /// structure little on meshes and cost a search each). `None` when the structure is too
    /// shallow to split; otherwise `level` keeps the distances until the part is split.
    fn separator_level(&mut self, far: usize, id: u32) -> Option<u32> {
        let (_, depth) = self.levels(far, id);
        if depth < 2 {
            self.reset_levels();
            return None;
        }
        // The level holding the median vertex in breadth-first order.
        Some(self.level[self.bfs[self.bfs.len() / 2]].clamp(1, depth - 1))
    }

    /// A leaf (connected): breadth-first order, a banded profile, fills its range from `start`.
    fn place_leaf(&mut self, start: usize) {
        for (k, &v) in self.bfs.iter().enumerate() {
            self.order[start + k] = v;
            self.part[v] = SEPARATED;
        }
    }

    /// Splits the part `verts` filling the range from `start` at level `mid`: separator last; the
    /// nearer side, then the farther one, become parts.
    fn dissect(&mut self, verts: &[usize], start: usize, mid: u32) {
        let (mut near, mut far) = (Vec::new(), Vec::new());
        let mut end = start + verts.len();
        for &v in verts {
            let l = self.level[v];
            if l == mid {
                end -= 1;
                self.order[end] = v;
                self.part[v] = SEPARATED;
            } else if l < mid {
                near.push(v);
            } else {
                far.push(v);
            }
        }
        self.reset_levels();
        let near_len = near.len();
        for (side, first) in [(near, start), (far, start + near_len)] {
            if side.is_empty() {
                continue;
            }
            for &v in &side {
                self.part[v] = self.next_id;
            }
            self.stack.push((self.next_id, side, first));
            self.next_id += 1;
        }
    }

    /// Pushes the connected components of the vertices of `verts` still in part `id` as new
    /// parts, filling consecutive ranges from `start`.
    fn split_components(&mut self, verts: &[usize], id: u32, mut start: usize) {
        let (cols, row_offsets) = (self.cols, self.row_offsets);
        for &s in verts {
            if self.part[s] != id {
                continue;
            }
            let new = self.next_id;
            self.next_id += 1;
            let mut comp = vec![s];
            self.part[s] = new;
            let mut head = 0;
            while head < comp.len() {
                let u = comp[head];
                head += 1;
                for &j in &cols[row_offsets[u]..row_offsets[u + 1]] {
                    if self.part[j] == id {
                        self.part[j] = new;
                        comp.push(j);
                    }
                }
            }
            let len = comp.len();
            self.stack.push((new, comp, start));
            start += len;
        }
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
