//! Sorting a row of distinct columns by rank, counted in SIMD lanes.

/// Sorts rows of distinct columns by placing each entry at its rank (the number of smaller columns),
/// counted in SIMD lanes: no branches and no moves, where a comparison sort of the 13 to 19 columns
/// of a two-ring row branches unpredictably at every step. Equal columns are detected, not
/// merged: the ranks then sum to less than `0 + 1 + … + (n − 1)`. Where the processor has AVX2 with
/// the rest of x86-64-v3 (checked once, when the ranker is made, by `pulp`), the lanes are eight wide
/// instead of four; the ranks, integers, are the same either way.
pub(crate) struct Ranker {
    /// Ranks of rows longer than [`Ranker::WIDEST`].
    ranks: Vec<i32>,
    /// The proof that the processor has x86-64-v3 (AVX2), when it has.
    avx2: Option<Avx2>,
}

#[cfg(target_arch = "x86_64")]
type Avx2 = pulp::x86::V3;

/// No AVX2 off x86-64.
#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy)]
enum Avx2 {}

/// Where a sorted row goes: its columns and values, as long as the row.
pub(crate) struct Slots<'a> {
    cols: &'a mut [u32],
    vals: &'a mut [f64],
}

impl<'a> Slots<'a> {
    pub(crate) fn new(cols: &'a mut [u32], vals: &'a mut [f64]) -> Self {
        Self { cols, vals }
    }
}

impl Default for Ranker {
    fn default() -> Self {
        Self {
            ranks: Vec::new(),
            #[cfg(target_arch = "x86_64")]
            avx2: Avx2::try_new(),
            #[cfg(not(target_arch = "x86_64"))]
            avx2: None,
        }
    }
}

impl Ranker {
    /// The ranker without AVX2, to test both paths on one machine.
    #[cfg(test)]
    fn portable() -> Self {
        Self {
            ranks: Vec::new(),
            avx2: None,
        }
    }

    /// Writes `(cols[k], vals[k])` into `out` (of the same length) sorted by column;
    /// returns `false`, having written nothing, when two columns are equal.
    pub(crate) fn place(&mut self, cols: &[u32], vals: &[f64], out: Slots<'_>) -> bool {
        let n = cols.len();
        debug_assert!(vals.len() == n && out.cols.len() == n && out.vals.len() == n);
        // With the number of eight-column chunks known at compile time, keys and ranks stay in
        // registers.
        match n.div_ceil(8) {
            0 => true,
            1 => self.place_in::<1>(cols, vals, out),
            2 => self.place_in::<2>(cols, vals, out),
            3 => self.place_in::<3>(cols, vals, out),
            4 => self.place_in::<4>(cols, vals, out),
            5 => self.place_in::<5>(cols, vals, out),
            6 => self.place_in::<6>(cols, vals, out),
            _ => {
                let mut ranks = std::mem::take(&mut self.ranks);
                ranks.clear();
                self.long_ranks(cols, &mut ranks);
                let placed = scatter(&ranks, cols, vals, out);
                self.ranks = ranks;
                placed
            }
        }
    }

    /// Rows longer than this are ranked by a comparison sort: counting is quadratic in the row's
    /// length, which rows next to a vertex of high valence make large (a two-ring row next to a
    /// vertex of valence 10,000 has 10,000 columns).
    const COUNTED: usize = 512;

    /// The ranks of rows longer than 48 columns: counted in chunks up to [`Ranker::COUNTED`]
    /// columns, by sorting above. Equal columns get equal ranks, which [`scatter`] detects.
    fn long_ranks(&mut self, cols: &[u32], out: &mut Vec<i32>) {
        if cols.len() <= Self::COUNTED {
            for part in cols.chunks(48) {
                out.extend_from_slice(&self.rank::<6>(part, cols).as_flattened()[..part.len()]);
            }
            return;
        }
        let mut keys: Vec<u64> = cols
            .iter()
            .enumerate()
            .map(|(k, &c)| (u64::from(c) << 32) | k as u64)
            .collect();
        keys.sort_unstable();
        let at = out.len();
        out.resize(at + cols.len(), 0);
        let mut rank = 0;
        for (r, pair) in keys.iter().enumerate() {
            if r > 0 && (keys[r - 1] >> 32) != (pair >> 32) {
                rank = r as i32;
            }
            out[at + (*pair as u32 as usize)] = rank;
        }
    }

    /// Appends to `out` the rank of each of the distinct `cols` among them (its position once
    /// sorted).
    pub(crate) fn ranks(&mut self, cols: &[u32], out: &mut Vec<i32>) {
        let n = cols.len();
        let mut push = |r: &[i32]| out.extend_from_slice(&r[..n]);
        match n.div_ceil(8) {
            0 => {}
            1 => push(self.rank::<1>(cols, cols).as_flattened()),
            2 => push(self.rank::<2>(cols, cols).as_flattened()),
            3 => push(self.rank::<3>(cols, cols).as_flattened()),
            4 => push(self.rank::<4>(cols, cols).as_flattened()),
            _ => self.long_ranks(cols, out),
        }
    }

    /// [`Ranker::place`] for rows of at most `8C` columns.
    #[inline(always)]
    fn place_in<const C: usize>(&self, cols: &[u32], vals: &[f64], out: Slots<'_>) -> bool {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = self.avx2 {
            return simd.vectorize(move || place_avx2::<C>(simd, cols, vals, out));
        }
        let ranks = self.rank::<C>(cols, cols);
        scatter(&ranks.as_flattened()[..cols.len()], cols, vals, out)
    }

    /// The ranks among `all` of the columns `part` (at most `8C`); lanes past `part` are padding.
    #[inline(always)]
    fn rank<const C: usize>(&self, part: &[u32], all: &[u32]) -> [[i32; 8]; C] {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = self.avx2 {
            return simd.vectorize(move || rank_avx2::<C>(simd, part, all));
        }
        rank_portable::<C>(part, all)
    }
}

/// Writes each entry at its rank, unless the ranks show a repeated column.
#[inline(always)]
fn scatter(ranks: &[i32], cols: &[u32], vals: &[f64], out: Slots<'_>) -> bool {
    let n = cols.len();
    let total: usize = ranks.iter().map(|&r| r as usize).sum();
    if total != n * n.saturating_sub(1) / 2 {
        return false;
    }
    for ((&r, &c), &v) in ranks.iter().zip(cols).zip(vals) {
        out.cols[r as usize] = c;
        out.vals[r as usize] = v;
    }
    true
}

/// Flipping the top bit orders u32 as i32 (vector compares are signed). Padding lanes, at
/// i32::MAX, are greater than every column (columns are below u32::MAX).
#[inline(always)]
fn padded_keys<const C: usize>(part: &[u32]) -> [[i32; 8]; C] {
    let mut keys = [[i32::MAX; 8]; C];
    for (key, &c) in keys.as_flattened_mut().iter_mut().zip(part) {
        *key = (c ^ 0x8000_0000) as i32;
    }
    keys
}

/// Lane `k` counts the columns of `all` smaller than `part[k]`, four lanes to a vector.
#[inline(always)]
fn rank_portable<const C: usize>(part: &[u32], all: &[u32]) -> [[i32; 8]; C] {
    use wide::{i32x4, CmpGt};
    let keys = padded_keys::<C>(part);
    let mut lo = [i32x4::ZERO; C];
    let mut hi = [i32x4::ZERO; C];
    let split = |k: &[i32; 8]| {
        (
            i32x4::new([k[0], k[1], k[2], k[3]]),
            i32x4::new([k[4], k[5], k[6], k[7]]),
        )
    };
    let keys = keys.map(|k| split(&k));
    for &c in all {
        let c = i32x4::splat((c ^ 0x8000_0000) as i32);
        for ((l, h), (kl, kh)) in lo.iter_mut().zip(hi.iter_mut()).zip(&keys) {
            // True lanes are −1.
            *l -= kl.cmp_gt(c);
            *h -= kh.cmp_gt(c);
        }
    }
    let mut ranks = [[0i32; 8]; C];
    for ((r, l), h) in ranks.iter_mut().zip(&lo).zip(&hi) {
        r[..4].copy_from_slice(&l.to_array());
        r[4..].copy_from_slice(&h.to_array());
    }
    ranks
}

/// [`rank_portable`] eight lanes to a vector, inlined into [`pulp::x86::V3::vectorize`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn rank_avx2<const C: usize>(simd: Avx2, part: &[u32], all: &[u32]) -> [[i32; 8]; C] {
    use pulp::{bytemuck::cast, i32x8};
    let keys: [i32x8; C] = padded_keys::<C>(part).map(cast);
    let mut ranks = [simd.splat_i32x8(0); C];
    for &c in all {
        let c = simd.splat_i32x8((c ^ 0x8000_0000) as i32);
        for (rank, key) in ranks.iter_mut().zip(&keys) {
            // True lanes are −1.
            *rank = simd.wrapping_sub_i32x8(*rank, cast(simd.cmp_gt_i32x8(*key, c)));
        }
    }
    ranks.map(cast)
}

/// [`Ranker::place`] for `8(C − 1) < n ≤ 8C` columns on AVX2, in one pass, inlined into
/// [`pulp::x86::V3::vectorize`]: the keys are loaded under a mask, the ranks summed in the vector
/// lanes, and the entries placed without bounds checks (a rank counts the other columns smaller
/// than one's own, so it is below `n`). `vals` and `out` are as long as `cols`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn place_avx2<const C: usize>(simd: Avx2, cols: &[u32], vals: &[f64], out: Slots<'_>) -> bool {
    use pulp::{bytemuck::cast, i32x8, MemMask, Simd};
    let n = cols.len();
    debug_assert!(n > 8 * (C - 1) && n <= 8 * C);
    assert!(vals.len() == n && out.cols.len() == n && out.vals.len() == n);
    let flip = simd.splat_i32x8(i32::MIN);
    let padding = simd.splat_i32x8(i32::MAX);
    let lane: i32x8 = cast([0, 1, 2, 3, 4, 5, 6, 7]);
    // Flipping the top bit orders u32 as i32; padding lanes, at i32::MAX, are greater than every
    // column (columns are below u32::MAX) and are not read from `cols`.
    let mut keys = [padding; C];
    let mut flat = [[0i32; 8]; C];
    for (q, (key, out)) in keys.iter_mut().zip(flat.iter_mut()).enumerate() {
        let inside = simd.cmp_gt_i32x8(simd.splat_i32x8(n as i32 - 8 * q as i32), lane);
        // SAFETY: the lanes loaded, `8q + k < n`, are inside `cols`.
        let loaded = unsafe {
            simd.mask_load_ptr_i32s(MemMask::new(inside), cols.as_ptr().add(8 * q).cast::<i32>())
        };
        *key = simd.select_i32x8(inside, simd.xor_i32x8(loaded, flip), padding);
        *out = cast(*key);
    }
    let mut ranks = [simd.splat_i32x8(0); C];
    for &c in &flat.as_flattened()[..n] {
        let c = simd.splat_i32x8(c);
        for (rank, key) in ranks.iter_mut().zip(&keys) {
            // True lanes are −1.
            *rank = simd.wrapping_sub_i32x8(*rank, cast(simd.cmp_gt_i32x8(*key, c)));
        }
    }
    let mut total = ranks[0];
    for rank in &ranks[1..] {
        total = simd.wrapping_add_i32x8(total, *rank);
    }
    let total: [i32; 8] = cast(total);
    // Padding lanes have rank n.
    let sum = total.iter().sum::<i32>() as usize - (8 * C - n) * n;
    if sum != n * (n - 1) / 2 {
        return false;
    }
    for (out, rank) in flat.iter_mut().zip(&ranks) {
        *out = cast(*rank);
    }
    for (k, &r) in flat.as_flattened()[..n].iter().enumerate() {
        let r = r as usize;
        debug_assert!(r < n);
        // SAFETY: `k < n` and `r < n`, and the four slices are `n` long.
        unsafe {
            *out.cols.get_unchecked_mut(r) = *cols.get_unchecked(k);
            *out.vals.get_unchecked_mut(r) = *vals.get_unchecked(k);
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::{Ranker, Slots};
    use rand::{seq::SliceRandom, Rng, SeedableRng};

    #[test]
    fn ranker_sorts_distinct_columns_and_refuses_repeats() {
        // The detected path (AVX2 where the processor has it) and the portable one. Miri detects
        // no AVX2, so there both would be the portable path: it runs once.
        let rankers = if cfg!(miri) {
            vec![Ranker::portable()]
        } else {
            vec![Ranker::default(), Ranker::portable()]
        };
        for mut ranker in rankers {
            check_ranker(&mut ranker);
        }
    }

    fn check_ranker(ranker: &mut Ranker) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // Under miri, fewer lengths that still reach every path: chunks of eight, counted long
        // rows, and rows beyond `COUNTED` that are sorted.
        let lengths: Vec<usize> = if cfg!(miri) {
            (0..50).chain([100, 600]).collect()
        } else {
            (0..150).chain([511, 512, 513, 700, 2000]).collect()
        };
        for n in lengths {
            // Distinct columns across the whole u32 range (the top bit is where signed lanes
            // would go wrong), shuffled, with values that travel along.
            let mut cols: Vec<u32> = (0..n as u32)
                .map(|k| k.wrapping_mul(0x9E37_79B9) ^ (k << 31))
                .map(|c| c.min(u32::MAX - 1))
                .collect();
            cols.sort_unstable();
            cols.dedup();
            cols.shuffle(&mut rng);
            let vals: Vec<f64> = cols.iter().map(|&c| f64::from(c) * 0.5).collect();
            let len = cols.len();
            let (mut oc, mut ov) = (vec![0u32; len], vec![0.0; len]);
            assert!(
                ranker.place(&cols, &vals, Slots::new(&mut oc, &mut ov)),
                "n = {n}"
            );
            let mut want = cols.clone();
            want.sort_unstable();
            assert_eq!(oc, want, "n = {n}");
            assert!(oc.iter().zip(&ov).all(|(&c, &v)| v == f64::from(c) * 0.5));
            if len >= 2 {
                // One column repeated: refused, and nothing written.
                let mut repeated = cols.clone();
                let (a, b) = (rng.gen_range(0..len), rng.gen_range(0..len));
                if a != b {
                    repeated[a] = repeated[b];
                    let (mut rc, mut rv) = (vec![7u32; len], vec![7.0; len]);
                    assert!(
                        !ranker.place(&repeated, &vals, Slots::new(&mut rc, &mut rv)),
                        "n = {n}"
                    );
                    assert!(rc.iter().all(|&c| c == 7) && rv.iter().all(|&v| v == 7.0));
                }
            }
        }
    }
}
