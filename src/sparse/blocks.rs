//! Cutting output arrays into the disjoint pieces that parallel workers fill: the one place where
//! a slice is carved, so every parallel fill of the crate splits its arrays the same way.

/// The row ranges `lo..hi` of consecutive blocks of `size` rows (the last one shorter) out of `n`.
pub(crate) fn row_blocks(n: usize, size: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n).step_by(size).map(move |lo| (lo, (lo + size).min(n)))
}

/// Cuts `data` into consecutive pieces of the given lengths (whatever is left after them is not
/// handed out), each owned by one worker.
///
/// # Panics
/// When the lengths add up to more than `data.len()` (a bug in the caller's offsets).
pub(crate) fn carve<T>(data: &mut [T], lens: impl IntoIterator<Item = usize>) -> Vec<&mut [T]> {
    let mut rest = data;
    lens.into_iter()
        .map(|len| {
            let (piece, after) = std::mem::take(&mut rest).split_at_mut(len);
            rest = after;
            piece
        })
        .collect()
}

/// [`carve`] by blocks of rows: block `lo..hi` takes `offsets[hi] − offsets[lo]` items.
pub(crate) fn carve_by_offsets<'a, T, O>(
    data: &'a mut [T],
    offsets: &[O],
    blocks: &[(usize, usize)],
) -> Vec<&'a mut [T]>
where
    O: Copy + Into<u64>,
{
    let at = |i: usize| offsets[i].into() as usize;
    carve(data, blocks.iter().map(|&(lo, hi)| at(hi) - at(lo)))
}

/// [`carve`] by blocks of rows, one item a row (statuses, lengths).
pub(crate) fn carve_rows<'a, T>(data: &'a mut [T], blocks: &[(usize, usize)]) -> Vec<&'a mut [T]> {
    carve(data, blocks.iter().map(|&(lo, hi)| hi - lo))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_follow_the_lengths_and_blocks() {
        let mut data: Vec<u32> = (0..10).collect();
        let pieces = carve(&mut data, [3, 0, 4]);
        assert_eq!(pieces.len(), 3);
        assert_eq!(&*pieces[0], &[0, 1, 2]);
        assert!(pieces[1].is_empty());
        assert_eq!(&*pieces[2], &[3, 4, 5, 6]);
        let blocks: Vec<_> = row_blocks(5, 2).collect();
        assert_eq!(blocks, [(0, 2), (2, 4), (4, 5)]);
        let offsets = [0u32, 1, 3, 6, 6, 10];
        let lens: Vec<usize> = carve_by_offsets(&mut data, &offsets, &blocks)
            .iter()
            .map(|p| p.len())
            .collect();
        assert_eq!(lens, [3, 3, 4]);
        let rows: Vec<usize> = carve_rows(&mut data, &blocks)
            .iter()
            .map(|p| p.len())
            .collect();
        assert_eq!(rows, [2, 2, 1]);
    }
}
