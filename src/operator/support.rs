//! The support bound of the two-ring operators.
//!
//! Next to a vertex of valence `V` every row of a two-ring operator has about `V` columns, and there
//! are about `V` such rows: `V²` entries, and more work still where each row is fitted or sorted
//! (a fan of 10,000 triangles would make 10⁸). So the two-ring operators (Δᴬ, Δᴸ, two-ring Δᶠ,
//! and `auto` where it would use them) give a row only where the two-ring ball has at most
//! [`MAX_TWO_RING_SUPPORT`] vertices; elsewhere the row is empty with status
//! [`VertexStatus::SupportTooLarge`](crate::VertexStatus::SupportTooLarge). Rows kept have at most
//! that many columns, and deciding costs `O(valence)` per row on common meshes (the ball counted
//! with repetitions is small enough) and at most that many marks per row next to a vertex of high
//! valence, so assembly stays near-linear in the mesh.

use crate::mesh::Topology;

/// The largest two-ring ball (a vertex, its neighbours and theirs) on which the two-ring operators
/// give a row: 2,048 vertices, a hundred times the ball at valence 6, reached only next to a vertex
/// of valence near 2,000. See the [module docs](self) for why there is a bound.
pub const MAX_TWO_RING_SUPPORT: usize = 2048;

thread_local! {
    /// Per thread: per vertex, the last count of [`support_too_large`] that saw it, and that count.
    static SUPPORT_MARKS: std::cell::RefCell<(Vec<u32>, u32)> =
        const { std::cell::RefCell::new((Vec::new(), 0)) };
}

/// Whether vertex `i`'s two-ring ball (`i`, its neighbours and theirs) has more than
/// [`MAX_TWO_RING_SUPPORT`] vertices. Counted with repetitions first (`O(valence)`, and enough
/// below the bound); exactly only above it.
pub(crate) fn support_too_large(topology: &Topology, i: usize) -> bool {
    let limit = MAX_TWO_RING_SUPPORT;
    let ring = topology.one_ring(i);
    // `i` and its ring are distinct, and so is each neighbour with its own ring.
    let mut with_repetitions = 1 + ring.len();
    if with_repetitions > limit {
        return true;
    }
    for &j in ring {
        let v = topology.valence(j as usize);
        if v + 1 > limit {
            return true;
        }
        with_repetitions += v;
    }
    if with_repetitions <= limit {
        return false;
    }
    SUPPORT_MARKS.with(|cell| {
        let (marks, count) = &mut *cell.borrow_mut();
        let n = topology.vertex_count();
        if marks.len() < n {
            marks.resize(n, 0);
        }
        *count = count.wrapping_add(1);
        if *count == 0 {
            marks.fill(0);
            *count = 1;
        }
        let stamp = *count;
        let mut distinct = 0;
        let mut see = |v: u32| {
            let m = &mut marks[v as usize];
            if *m != stamp {
                *m = stamp;
                distinct += 1;
            }
            distinct > limit
        };
        if see(i as u32) {
            return true;
        }
        for &j in ring {
            if see(j) || topology.one_ring(j as usize).iter().any(|&v| see(v)) {
                return true;
            }
        }
        false
    })
}
