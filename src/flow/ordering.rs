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

use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering::Relaxed};

/// Parts at or below this size are not dissected further: their vertices keep breadth-first order.
const LEAF: usize = 64;

/// Parts at least this large order their two sides on two threads: below it the work of a side is
/// too small to pay for handing it over.
const PARALLEL_MIN: usize = 8_192;

/// `part[v]` once `v` has its position.
const SEPARATED: u32 = u32::MAX;

/// A part waiting to be ordered: (part id, vertices, first position of the range it fills).
type Part = (u32, Vec<usize>, usize);

/// The nested dissection ordering of the `n × n` pattern given in CSR form (both triangles, any
/// diagonal): `order[k]` is the original index eliminated `k`-th.
///
/// The two sides of a separator are ordered in parallel. Each part reads and writes the state of
/// its own vertices only and tells its neighbours in other parts by their different part ids, so
/// the ordering does not depend on the schedule.
pub(crate) fn nested_dissection(n: usize, row_offsets: &[usize], cols: &[usize]) -> Vec<usize> {
    let d = Dissection {
        row_offsets,
        cols,
        part: (0..n).map(|_| AtomicU32::new(0)).collect(),
        next_id: AtomicU32::new(1),
        level: (0..n).map(|_| AtomicU32::new(u32::MAX)).collect(),
        order: (0..n).map(|_| AtomicUsize::new(0)).collect(),
    };
    // Connected components of the whole graph first.
    let all: Vec<usize> = (0..n).collect();
    let mut bfs = Vec::new();
    for component in d.split_components(&all, 0, 0) {
        d.order_part(component, &mut bfs);
    }
    d.order.into_iter().map(AtomicUsize::into_inner).collect()
}

/// The state of [`nested_dissection`] on one graph, shared by the threads that order its parts;
/// every vertex's entries are touched only by the part that holds it.
struct Dissection<'a> {
    row_offsets: &'a [usize],
    cols: &'a [usize],
    /// The part each vertex belongs to (parts get fresh ids), or [`SEPARATED`].
    part: Vec<AtomicU32>,
    next_id: AtomicU32,
    /// Breadth-first distances, `u32::MAX` where none.
    level: Vec<AtomicU32>,
    order: Vec<AtomicUsize>,
}

impl Dissection<'_> {
    /// Orders one connected or disconnected part into its range; `bfs` is scratch.
    fn order_part(&self, (id, verts, start): Part, bfs: &mut Vec<usize>) {
        let (far, _) = self.levels(verts[0], id, bfs);
        self.reset_levels(bfs);
        if bfs.len() < verts.len() {
            // A side of a separator may be disconnected: its components become parts.
            for component in self.split_components(&verts, id, start) {
                self.order_part(component, bfs);
            }
            return;
        }
        let separator = if verts.len() > LEAF {
            self.separator_level(far, id, bfs)
        } else {
            None
        };
        let Some(mid) = separator else {
            self.place_leaf(start, bfs);
            return;
        };
        // At most two sides: the near one and the far one.
        let mut sides = self.dissect(&verts, start, mid, bfs).into_iter();
        match (sides.next(), sides.next()) {
            (Some(near), Some(far)) if verts.len() >= PARALLEL_MIN => {
                drop(verts);
                rayon::join(
                    || self.order_part(near, &mut Vec::new()),
                    || self.order_part(far, &mut Vec::new()),
                );
            }
            (first, second) => {
                for side in first.into_iter().chain(second) {
                    self.order_part(side, bfs);
                }
            }
        }
    }

    /// Breadth-first levels from `root` within part `id`: fills `bfs` with the visit order and
    /// `level` with the distances; returns the last vertex visited and the depth.
    fn levels(&self, root: usize, id: u32, bfs: &mut Vec<usize>) -> (usize, u32) {
        let (cols, row_offsets) = (self.cols, self.row_offsets);
        let (level, part) = (&self.level, &self.part);
        bfs.clear();
        bfs.push(root);
        level[root].store(0, Relaxed);
        let mut head = 0;
        while head < bfs.len() {
            let u = bfs[head];
            head += 1;
            let next = level[u].load(Relaxed) + 1;
            for &j in &cols[row_offsets[u]..row_offsets[u + 1]] {
                if part[j].load(Relaxed) == id && level[j].load(Relaxed) == u32::MAX {
                    level[j].store(next, Relaxed);
                    bfs.push(j);
                }
            }
        }
        let last = *bfs.last().expect("root visited");
        (last, level[last].load(Relaxed))
    }

    /// Clears the levels of the last search.
    fn reset_levels(&self, bfs: &[usize]) {
        for &v in bfs {
            self.level[v].store(u32::MAX, Relaxed);
        }
    }

    /// The separator of part `id`: a middle level of the structure rooted at a pseudo-peripheral
    /// vertex, the last one `far` reached from any start (one sweep; more sweeps lengthen the
    /// structure little on meshes and cost a search each). `None` when the structure is too
    /// shallow to split; otherwise `level` keeps the distances until the part is split.
    fn separator_level(&self, far: usize, id: u32, bfs: &mut Vec<usize>) -> Option<u32> {
        let (_, depth) = self.levels(far, id, bfs);
        if depth < 2 {
            self.reset_levels(bfs);
            return None;
        }
        // The level holding the median vertex in breadth-first order.
        let median = self.level[bfs[bfs.len() / 2]].load(Relaxed);
        Some(median.clamp(1, depth - 1))
    }

    /// A leaf (connected): breadth-first order, a banded profile, fills its range from `start`.
    fn place_leaf(&self, start: usize, bfs: &[usize]) {
        for (k, &v) in bfs.iter().enumerate() {
            self.order[start + k].store(v, Relaxed);
            self.part[v].store(SEPARATED, Relaxed);
        }
    }

    /// Splits the part `verts` filling the range from `start` at level `mid`: separator last; the
    /// nearer side, then the farther one, become parts, which it returns.
    fn dissect(&self, verts: &[usize], start: usize, mid: u32, bfs: &[usize]) -> Vec<Part> {
        let (mut near, mut far) = (Vec::new(), Vec::new());
        let mut end = start + verts.len();
        for &v in verts {
            let l = self.level[v].load(Relaxed);
            if l == mid {
                end -= 1;
                self.order[end].store(v, Relaxed);
                self.part[v].store(SEPARATED, Relaxed);
            } else if l < mid {
                near.push(v);
            } else {
                far.push(v);
            }
        }
        self.reset_levels(bfs);
        let near_len = near.len();
        let mut sides = Vec::with_capacity(2);
        for (side, first) in [(near, start), (far, start + near_len)] {
            if side.is_empty() {
                continue;
            }
            let id = self.next_id.fetch_add(1, Relaxed);
            for &v in &side {
                self.part[v].store(id, Relaxed);
            }
            sides.push((id, side, first));
        }
        sides
    }

    /// The connected components of the vertices of `verts` still in part `id`, as new parts
    /// filling consecutive ranges from `start`.
    fn split_components(&self, verts: &[usize], id: u32, mut start: usize) -> Vec<Part> {
        let (cols, row_offsets) = (self.cols, self.row_offsets);
        let mut parts = Vec::new();
        for &s in verts {
            if self.part[s].load(Relaxed) != id {
                continue;
            }
            let new = self.next_id.fetch_add(1, Relaxed);
            let mut comp = vec![s];
            self.part[s].store(new, Relaxed);
            let mut head = 0;
            while head < comp.len() {
                let u = comp[head];
                head += 1;
                for &j in &cols[row_offsets[u]..row_offsets[u + 1]] {
                    if self.part[j].load(Relaxed) == id {
                        self.part[j].store(new, Relaxed);
                        comp.push(j);
                    }
                }
            }
            let len = comp.len();
            parts.push((new, comp, start));
            start += len;
        }
        parts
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

    /// The sides of a separator are ordered on several threads, yet the ordering is the same on
    /// one thread as on four.
    #[test]
    fn the_ordering_does_not_depend_on_the_threads() {
        let (w, h) = (300usize, 200usize);
        let (ro, cols) = grid(w, h);
        let on = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| nested_dissection(w * h, &ro, &cols))
        };
        assert_eq!(on(1), on(4));
    }
}
