//! The symbolic half of the two-ring operators Δᴬ and Δᴸ: each vertex's two-ring ball as a sorted
//! row pattern, and where each entry of its neighbours' one-rings lands in that row.
//!
//! Row `i` of Δ = D·G sums, over the neighbours `j_k` of `i`, a weight times each entry of the
//! gradient at `j_k`, whose columns are `j_k`'s one-ring and `j_k` itself. Which column each of those
//! entries adds to depends on the connectivity alone, so it is worked out once
//! ([`TwoRingPattern::new`]) and every assembly that is handed the pattern
//! ([`super::assemble_with_pattern`]; a flow reassembles at each step) only does arithmetic: no
//! column map, no sort. This is the split of sparse factorisations into a symbolic and a numeric
//! phase, and the caller holds the symbolic half as faer's users hold a symbolic factorisation.
//!
//! The pattern covers the rows that are interior with interior neighbours and whose two-ring ball
//! has at most [`MAX_TWO_RING_SUPPORT`](crate::operator::MAX_TWO_RING_SUPPORT) vertices; the others
//! are empty, as those operators leave them.

use std::sync::Arc;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::mesh::Topology;
use crate::operator::support::support_too_large;
use crate::sparse::{carve, check_size, Ranker, Structure};

/// The two-ring pattern of a [`Topology`], built once and handed to every assembly of Δᴬ or Δᴸ on
/// it ([`crate::operator::assemble_with_pattern`]). Each assembly on it skips the merge and sort of
/// every row; build it when assembling more than once on the same connectivity.
#[derive(Debug, Clone)]
pub struct TwoRingPattern {
    /// The [`Topology::serial`] of the topology it was built from.
    topology: u64,
    /// `None` when some row is longer than a [`Position`] indexes; assembly then merges its rows.
    rows: Option<TwoRing>,
}

impl TwoRingPattern {
    /// Builds the pattern of every vertex of `topology`, blocks in parallel.
    pub fn new(topology: &Topology) -> Self {
        Self {
            topology: topology.serial(),
            rows: TwoRing::new(topology),
        }
    }

    /// Memory held, in bytes.
    pub fn heap_bytes(&self) -> usize {
        self.rows.as_ref().map_or(0, TwoRing::heap_bytes)
    }

    /// The rows, when `topology` is the one the pattern was built from (or a clone of it).
    ///
    /// # Errors
    /// [`Error::InvalidOption`] when the pattern was built from another topology.
    pub(crate) fn rows_for(&self, topology: &Topology) -> Result<Option<&TwoRing>> {
        if self.topology != topology.serial() {
            return Err(Error::InvalidOption {
                name: "pattern",
                message: "the two-ring pattern was built from another topology".into(),
            });
        }
        Ok(self.rows.as_ref())
    }
}

/// A position within a row, at most two bytes (half the size of a column index), which limits rows
/// to 65,536 entries (a vertex two edges away from that many others).
pub(crate) type Position = u16;

/// A block's positions, one byte each where every row of the block has at most 256 entries (on
/// common meshes every block: a two-ring ball is about 19 vertices), else two. Assembly reads them
/// all each time, so their size is memory traffic.
#[derive(Debug, Clone)]
pub(crate) enum Positions {
    Narrow(Vec<u8>),
    Wide(Vec<u16>),
}

impl Positions {
    fn bytes(&self) -> usize {
        match self {
            Self::Narrow(p) => p.len(),
            Self::Wide(p) => 2 * p.len(),
        }
    }
}

/// Sorted two-ring rows and, per row, the position of every neighbour's one-ring entry.
#[derive(Debug, Clone)]
pub(crate) struct TwoRing {
    /// The rows, shared by the matrices assembled on them.
    structure: Arc<Structure>,
    blocks: Vec<TwoRingBlock>,
}

/// The rows `lo..lo + BLOCK` of a [`TwoRing`].
#[derive(Debug, Clone)]
pub(crate) struct TwoRingBlock {
    /// For each row, for each neighbour `j_k` in ring order: the positions in the row of the
    /// columns of `j_k`'s one-ring, in its ring order, then of `j_k` itself; nothing for an empty
    /// row.
    pub scatter: Positions,
    /// Row `i`'s positions are `scatter[scatter_offsets[i − lo]..scatter_offsets[i − lo + 1]]`.
    pub scatter_offsets: Vec<usize>,
}

/// A block's rows while they are built: their columns, one row after another, and where each
/// starts.
struct BlockRows {
    cols: Vec<u32>,
    offsets: Vec<usize>,
}

impl TwoRing {
    /// Rows per block: what the numeric phase takes at a time.
    pub(crate) const BLOCK: usize = 8192;

    /// Builds the pattern of every vertex, blocks in parallel; `None` when some row is longer than
    /// a [`Position`] can index (or the rows hold more entries than a `u32` offset).
    pub(crate) fn new(topology: &Topology) -> Option<Self> {
        Self::with_limit(topology, usize::MAX)
    }

    /// [`TwoRing::new`] for rows of at most `limit` entries (and no more than a [`Position`] indexes).
    pub(crate) fn with_limit(topology: &Topology, limit: usize) -> Option<Self> {
        let limit = limit.min(usize::from(Position::MAX) + 1);
        let n = topology.vertex_count();
        let (blocks, rows): (Vec<_>, Vec<_>) = (0..n.div_ceil(Self::BLOCK))
            .into_par_iter()
            .map_init(Vec::new, |column_slot, b| {
                let (lo, hi) = (b * Self::BLOCK, ((b + 1) * Self::BLOCK).min(n));
                build_block(topology, lo, hi, limit, column_slot)
            })
            .collect::<Option<Vec<_>>>()?
            .into_iter()
            .unzip();
        let total = rows.iter().map(|block| block.cols.len()).sum();
        check_size(n, n, total).ok()?;
        let mut row_offsets = Vec::with_capacity(n + 1);
        row_offsets.push(0u32);
        for block in &rows {
            let base = row_offsets[row_offsets.len() - 1];
            row_offsets.extend(block.offsets[1..].iter().map(|&o| base + o as u32));
        }
        let mut col_indices = vec![0u32; total];
        crate::memory::advise_huge_pages(&col_indices);
        carve(&mut col_indices, rows.iter().map(|block| block.cols.len()))
            .into_par_iter()
            .zip(&rows)
            .for_each(|(piece, block)| piece.copy_from_slice(&block.cols));
        let structure = Arc::new(Structure {
            row_offsets,
            col_indices,
        });
        Some(Self { structure, blocks })
    }

    /// The rows: row `i` is `col_indices[row_offsets[i]..row_offsets[i + 1]]`.
    pub(crate) fn structure(&self) -> &Arc<Structure> {
        &self.structure
    }

    /// The blocks of [`TwoRing::BLOCK`] rows, in order.
    pub(crate) fn blocks(&self) -> &[TwoRingBlock] {
        &self.blocks
    }

    /// Bytes held.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.structure.row_offsets.len() * 4
            + self.structure.col_indices.len() * 4
            + self
                .blocks
                .iter()
                .map(|b| b.scatter.bytes() + b.scatter_offsets.len() * std::mem::size_of::<usize>())
                .sum::<usize>()
    }
}

/// A row being built: its distinct columns in order of first appearance, and each entry's index
/// among them.
struct Row<'a> {
    /// Per vertex, its index in `distinct` (`u32::MAX` when not in the row).
    column_slot: &'a mut [u32],
    /// Room for every entry of the row.
    distinct: &'a mut [u32],
    entry_slot: &'a mut [u32],
    len: usize,
    entries: usize,
}

impl Row<'_> {
    /// Adds entry column `c`, without a branch on whether it is new (which no predictor guesses).
    #[inline(always)]
    fn put(&mut self, c: u32) {
        let (e, len) = (self.entries, self.len);
        debug_assert!((c as usize) < self.column_slot.len() && e < self.entry_slot.len());
        // SAFETY: `c` is a vertex, and `column_slot` has one slot per vertex; `distinct` and
        // `entry_slot` have room for every entry of the row, and `len ≤ e`.
        unsafe {
            let slot = self.column_slot.get_unchecked_mut(c as usize);
            let new = *slot == u32::MAX;
            let s = if new { len as u32 } else { *slot };
            *slot = s;
            *self.entry_slot.get_unchecked_mut(e) = s;
            *self.distinct.get_unchecked_mut(len) = c;
            self.len = len + usize::from(new);
        }
        self.entries = e + 1;
    }
}

/// Whether row `i` has a two-ring pattern: it is interior, and so are its neighbours, and its
/// support is not too large.
fn has_pattern(topology: &Topology, i: usize) -> bool {
    let boundary = topology.boundary_flags();
    let ring = topology.one_ring(i);
    !ring.is_empty()
        && !boundary[i]
        && ring.iter().all(|&j| !boundary[j as usize])
        && !support_too_large(topology, i)
}

/// The rows `lo..hi`, with `column_slot` (per vertex, `u32::MAX` when not in the row; left so) as
/// the column map; `None` when a row is longer than `limit`.
fn build_block(
    topology: &Topology,
    lo: usize,
    hi: usize,
    limit: usize,
    column_slot: &mut Vec<u32>,
) -> Option<(TwoRingBlock, BlockRows)> {
    let n = topology.vertex_count();
    if column_slot.len() < n {
        column_slot.resize(n, u32::MAX);
    }
    let mut scatter: Vec<Position> = Vec::with_capacity(block_entries(topology, lo, hi));
    let mut scatter_offsets = Vec::with_capacity(hi - lo + 1);
    let mut rows = BlockRows {
        // About 19 columns a row at valence 6.
        cols: Vec::with_capacity((hi - lo) * 20),
        offsets: Vec::with_capacity(hi - lo + 1),
    };
    scatter_offsets.push(0);
    rows.offsets.push(0);
    let mut longest = 0;
    let (offsets, ring) = topology.ring_arrays();
    let mut scratch = RowScratch::default();
    for i in lo..hi {
        if has_pattern(topology, i) {
            let (len, entries) = scratch.gather(offsets, ring, &mut column_slot[..n], i);
            if len > limit {
                return None;
            }
            scratch.append_sorted(len, entries, &mut scatter, &mut rows);
            longest = longest.max(len);
        }
        scatter_offsets.push(scatter.len());
        rows.offsets.push(rows.cols.len());
    }
    let scatter = if longest <= 256 {
        Positions::Narrow(scatter.iter().map(|&p| p as u8).collect())
    } else {
        Positions::Wide(scatter)
    };
    let block = TwoRingBlock {
        scatter,
        scatter_offsets,
    };
    Some((block, rows))
}

/// The entries of the rows `lo..hi`: one per neighbour's neighbour, and one per neighbour.
fn block_entries(topology: &Topology, lo: usize, hi: usize) -> usize {
    (lo..hi)
        .map(|i| {
            let ring = topology.one_ring(i);
            ring.len()
                + ring
                    .iter()
                    .map(|&j| topology.valence(j as usize))
                    .sum::<usize>()
        })
        .sum()
}

/// Per row: its distinct columns in order of first appearance, each entry's index among them, and
/// their ranks.
#[derive(Default)]
struct RowScratch {
    ranker: Ranker,
    distinct: Vec<u32>,
    entry_slot: Vec<u32>,
    ranks: Vec<i32>,
}

impl RowScratch {
    /// Row `i`'s entries (each neighbour's one-ring, then the neighbour) from the ring arrays
    /// `offsets`, `ring`; returns (distinct columns, entries). `column_slot` is left all
    /// `u32::MAX`.
    fn gather(
        &mut self,
        offsets: &[u32],
        ring: &[u32],
        column_slot: &mut [u32],
        i: usize,
    ) -> (usize, usize) {
        let one_ring = |j: usize| &ring[offsets[j] as usize..offsets[j + 1] as usize];
        let neighbours = one_ring(i);
        let most = neighbours.len()
            + neighbours
                .iter()
                .map(|&j| one_ring(j as usize).len())
                .sum::<usize>();
        if self.distinct.len() < most {
            self.distinct.resize(most, 0);
            self.entry_slot.resize(most, 0);
        }
        let mut row = Row {
            column_slot: &mut *column_slot,
            distinct: &mut self.distinct[..most],
            entry_slot: &mut self.entry_slot[..most],
            len: 0,
            entries: 0,
        };
        for &j in neighbours {
            for &c in one_ring(j as usize) {
                row.put(c);
            }
            row.put(j);
        }
        let (len, entries) = (row.len, row.entries);
        for &c in &self.distinct[..len] {
            column_slot[c as usize] = u32::MAX;
        }
        (len, entries)
    }

    /// Ranks the row last gathered (`len` columns, `entries` entries), appends each entry's
    /// position to `scatter` and the sorted columns to `rows`.
    fn append_sorted(
        &mut self,
        len: usize,
        entries: usize,
        scatter: &mut Vec<Position>,
        rows: &mut BlockRows,
    ) {
        let distinct = &self.distinct[..len];
        let ranks = &mut self.ranks;
        ranks.clear();
        self.ranker.ranks(distinct, ranks);
        let entry_slot = &self.entry_slot[..entries];
        debug_assert!(entry_slot.iter().all(|&s| (s as usize) < len));
        // A rank is below `len ≤ limit`, which a `Position` holds. SAFETY: an entry's slot is
        // below `len`, the number of ranks.
        scatter.extend(
            entry_slot
                .iter()
                .map(|&s| unsafe { *ranks.get_unchecked(s as usize) } as Position),
        );
        let at = rows.cols.len();
        rows.cols.resize(at + len, 0);
        let sorted = &mut rows.cols[at..];
        for (&c, &r) in distinct.iter().zip(ranks.iter()) {
            sorted[r as usize] = c;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operator::MAX_TWO_RING_SUPPORT;
    use crate::shapes;

    /// Checks each row against the two-ring ball from [`Topology::k_ring`], and each position
    /// against the column it should name.
    fn check(topology: &Topology, pattern: &TwoRing) -> usize {
        let n = topology.vertex_count();
        let Structure {
            row_offsets,
            col_indices,
        } = &**pattern.structure();
        assert_eq!(row_offsets.len(), n + 1);
        let (mut scratch, mut ball) = (vec![false; n], Vec::new());
        let mut rows = 0;
        for i in 0..n {
            let row = &col_indices[row_offsets[i] as usize..row_offsets[i + 1] as usize];
            let block = &pattern.blocks()[i / TwoRing::BLOCK];
            let r = i % TwoRing::BLOCK;
            let span = block.scatter_offsets[r]..block.scatter_offsets[r + 1];
            let positions: Vec<usize> = match &block.scatter {
                Positions::Narrow(p) => p[span].iter().map(|&p| usize::from(p)).collect(),
                Positions::Wide(p) => p[span].iter().map(|&p| usize::from(p)).collect(),
            };
            if !has_pattern(topology, i) {
                assert!(row.is_empty() && positions.is_empty(), "row {i}");
                continue;
            }
            rows += 1;
            topology.k_ring(i, 2, &mut scratch, &mut ball);
            ball.push(i as u32);
            ball.sort_unstable();
            assert_eq!(row, &ball[..], "row {i}");
            let named = topology
                .one_ring(i)
                .iter()
                .flat_map(|&j| topology.one_ring(j as usize).iter().copied().chain([j]));
            let mut count = 0;
            for (c, &p) in named.zip(&positions) {
                assert_eq!(row[p], c, "row {i}");
                count += 1;
            }
            assert_eq!(count, positions.len(), "row {i}");
        }
        rows
    }

    #[test]
    fn rows_are_the_sorted_two_ring_balls_and_positions_name_their_columns() {
        // The large torus spans several blocks; the grid's rows near its boundary are empty.
        for mesh in [
            shapes::jittered_torus(1.0, 0.4, 160, 128, 0.3, 5),
            shapes::jittered_grid(12, 9, 0.3, 1),
            shapes::icosahedron(1.0),
        ] {
            let topology = Topology::new(&mesh).unwrap();
            let pattern = TwoRing::new(&topology).expect("rows fit");
            let rows = check(&topology, &pattern);
            assert!(rows > 0 && rows < topology.vertex_count() + 1);
            assert!(matches!(pattern.blocks()[0].scatter, Positions::Narrow(_)));
        }
    }

    #[test]
    fn rows_longer_than_a_byte_indexes_get_two_byte_positions() {
        // A bipyramid over 300 equator vertices: every row holds all 302 vertices.
        let m = 300;
        let mesh = shapes::bipyramid(m);
        let topology = Topology::new(&mesh).unwrap();
        let pattern = TwoRing::new(&topology).expect("rows fit");
        assert_eq!(check(&topology, &pattern), m + 2);
        assert!(matches!(pattern.blocks()[0].scatter, Positions::Wide(_)));
    }

    #[test]
    fn the_support_bound_is_the_size_of_the_two_ring_ball() {
        // Bipyramids over m equator vertices: every two-ring ball holds all m + 2 vertices, and
        // the balls counted with repetitions are several times larger.
        for (m, too_large) in [
            (MAX_TWO_RING_SUPPORT - 2, false),
            (MAX_TWO_RING_SUPPORT - 1, true),
            (3 * MAX_TWO_RING_SUPPORT, true),
        ] {
            let topology = Topology::new(&shapes::bipyramid(m)).unwrap();
            for i in [0, m / 2, m, m + 1] {
                assert_eq!(
                    support_too_large(&topology, i),
                    too_large,
                    "m = {m}, vertex {i}"
                );
            }
            let pattern = TwoRing::new(&topology).expect("rows fit");
            let rows = check(&topology, &pattern);
            assert_eq!(rows, if too_large { 0 } else { m + 2 }, "m = {m}");
        }
        // Against the ball itself on a mesh with a range of valences.
        let mesh = shapes::jittered_grid(12, 9, 0.3, 1);
        let topology = Topology::new(&mesh).unwrap();
        let (mut scratch, mut ball) = (vec![false; topology.vertex_count()], Vec::new());
        for i in 0..topology.vertex_count() {
            topology.k_ring(i, 2, &mut scratch, &mut ball);
            assert_eq!(
                support_too_large(&topology, i),
                ball.len() + 1 > MAX_TWO_RING_SUPPORT
            );
        }
    }

    #[test]
    fn rows_longer_than_the_limit_leave_no_pattern() {
        let topology = Topology::new(&shapes::torus(1.0, 0.4, 24, 12)).unwrap();
        // At valence 6 a two-ring ball has 19 vertices.
        assert!(TwoRing::with_limit(&topology, 18).is_none());
        assert!(TwoRing::with_limit(&topology, 19).is_some());
    }

    #[test]
    fn a_pattern_serves_its_topology_and_its_clones_only() {
        let mesh = shapes::torus(1.0, 0.4, 24, 12);
        let topology = Topology::new(&mesh).unwrap();
        let pattern = TwoRingPattern::new(&topology);
        assert!(pattern.heap_bytes() > 24 * 12 * 19 * 4);
        assert!(pattern.rows_for(&topology).unwrap().is_some());
        assert!(pattern.rows_for(&topology.clone()).unwrap().is_some());
        // The same connectivity built again is another topology to the pattern.
        let other = Topology::new(&mesh).unwrap();
        assert!(matches!(
            pattern.rows_for(&other),
            Err(Error::InvalidOption {
                name: "pattern",
                ..
            })
        ));
    }
}
