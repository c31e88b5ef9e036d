//! Sorting a row of distinct columns by rank, counted in SIMD lanes.

/// Sorts rows of distinct columns by placing each entry at its rank (the number of smaller columns),
/// counted in SIMD lanes: no branches and no moves, where a comparison sort of the 13 to 19 columns
/// of a two-ring row branches unpredictably at every step. Equal columns are detected, not
/// merged: the ranks then sum to less than `0 + 1 + … + (n − 1)`. Where the processor has AVX2
/// (checked once, when the ranker is made), the lanes are eight wide instead of four; the ranks,
/// integers, are the same either way.
pub(crate) struct Ranker {
    /// Ranks of rows longer than [`Ranker::WIDEST`].
    ranks: Vec<i32>,
    avx2: bool,
}

impl Default for Ranker {
    fn default() -> Self {
        Self {
            ranks: Vec::new(),
            avx2: has_avx2(),
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn has_avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

#[cfg(not(target_arch = "x86_64"))]
fn has_avx2() -> bool {
    false
}

impl Ranker {
    /// The ranker without AVX2, to test both paths on one machine.
    #[cfg(test)]
    fn portable() -> Self {
        Self {
            ranks: Vec::new(),
            avx2: false,
        }
    }

    /// Writes `(cols[k], vals[k])` into `out_cols`/`out_vals` (of the same length) sorted by column;
    /// returns `false`, having written nothing, when two columns are equal.
    pub(crate) fn place(
        &mut self,
        cols: &[u32],
        vals: &[f64],
        out_cols: &mut [u32],
        out_vals: &mut [f64],
    ) -> bool {
        let n = cols.len();
        debug_assert!(vals.len() == n && out_cols.len() == n && out_vals.len() == n);
        // With the number of eight-column chunks known at compile time, keys and ranks stay in
        // registers.
        match n.div_ceil(8) {
            0 => true,
            1 => self.place_in::<1>(cols, vals, out_cols, out_vals),
            2 => self.place_in::<2>(cols, vals, out_cols, out_vals),
            3 => self.place_in::<3>(cols, vals, out_cols, out_vals),
            4 => self.place_in::<4>(cols, vals, out_cols, out_vals),
            5 => self.place_in::<5>(cols, vals, out_cols, out_vals),
            6 => self.place_in::<6>(cols, vals, out_cols, out_vals),
            _ => {
                let mut ranks = std::mem::take(&mut self.ranks);
                ranks.clear();
                self.long_ranks(cols, &mut ranks);
                let placed = scatter(&ranks, cols, vals, out_cols, out_vals);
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
    fn place_in<const C: usize>(
        &self,
        cols: &[u32],
        vals: &[f64],
        out_cols: &mut [u32],
        out_vals: &mut [f64],
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: AVX2 was detected when the ranker was made.
            return unsafe { place_avx2::<C>(cols, vals, out_cols, out_vals) };
        }
        let ranks = self.rank::<C>(cols, cols);
        scatter(
            &ranks.as_flattened()[..cols.len()],
            cols,
            vals,
            out_cols,
            out_vals,
        )
    }

    /// The ranks among `all` of the columns `part` (at most `8C`); lanes past `part` are padding.
    #[inline(always)]
    fn rank<const C: usize>(&self, part: &[u32], all: &[u32]) -> [[i32; 8]; C] {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: AVX2 was detected when the ranker was made.
            return unsafe { rank_avx2::<C>(part, all) };
        }
        rank_portable::<C>(part, all)
    }
}

/// Writes each entry at its rank, unless the ranks show a repeated column.
#[inline(always)]
fn scatter(
    ranks: &[i32],
    cols: &[u32],
    vals: &[f64],
    out_cols: &mut [u32],
    out_vals: &mut [f64],
) -> bool {
    let n = cols.len();
    let total: usize = ranks.iter().map(|&r| r as usize).sum();
    if total != n * n.saturating_sub(1) / 2 {
        return false;
    }
    for ((&r, &c), &v) in ranks.iter().zip(cols).zip(vals) {
        out_cols[r as usize] = c;
        out_vals[r as usize] = v;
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

/// [`rank_portable`] eight lanes to a vector.
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rank_avx2<const C: usize>(part: &[u32], all: &[u32]) -> [[i32; 8]; C] {
    use std::arch::x86_64::{
        __m256i, _mm256_cmpgt_epi32, _mm256_loadu_si256, _mm256_set1_epi32, _mm256_setzero_si256,
        _mm256_storeu_si256, _mm256_sub_epi32,
    };
    let lanes = padded_keys::<C>(part);
    let mut keys = [_mm256_setzero_si256(); C];
    for (key, lane) in keys.iter_mut().zip(&lanes) {
        *key = _mm256_loadu_si256(lane.as_ptr().cast::<__m256i>());
    }
    let mut ranks = [_mm256_setzero_si256(); C];
    for &c in all {
        let c = _mm256_set1_epi32((c ^ 0x8000_0000) as i32);
        for (rank, key) in ranks.iter_mut().zip(&keys) {
            // True lanes are −1.
            *rank = _mm256_sub_epi32(*rank, _mm256_cmpgt_epi32(*key, c));
        }
    }
    let mut out = [[0i32; 8]; C];
    for (o, rank) in out.iter_mut().zip(&ranks) {
        _mm256_storeu_si256(o.as_mut_ptr().cast::<__m256i>(), *rank);
    }
    out
}

/// [`Ranker::place`] for `8(C − 1) < n ≤ 8C` columns on AVX2, in one pass: the keys are loaded
/// under a mask, the ranks summed in the vector lanes, and the entries placed without bounds checks
/// (a rank counts the other columns smaller than one's own, so it is below `n`).
///
/// # Safety
/// The processor must support AVX2; `vals`, `out_cols` and `out_vals` are as long as `cols`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn place_avx2<const C: usize>(
    cols: &[u32],
    vals: &[f64],
    out_cols: &mut [u32],
    out_vals: &mut [f64],
) -> bool {
    use std::arch::x86_64::{
        __m256i, _mm256_add_epi32, _mm256_blendv_epi8, _mm256_castsi256_si128, _mm256_cmpgt_epi32,
        _mm256_extracti128_si256, _mm256_maskload_epi32, _mm256_set1_epi32, _mm256_setr_epi32,
        _mm256_setzero_si256, _mm256_storeu_si256, _mm256_sub_epi32, _mm256_xor_si256,
        _mm_add_epi32, _mm_cvtsi128_si32, _mm_shuffle_epi32,
    };
    let n = cols.len();
    debug_assert!(n > 8 * (C - 1) && n <= 8 * C);
    debug_assert!(vals.len() == n && out_cols.len() == n && out_vals.len() == n);
    let flip = _mm256_set1_epi32(i32::MIN);
    let padding = _mm256_set1_epi32(i32::MAX);
    let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    // Flipping the top bit orders u32 as i32; padding lanes, at i32::MAX, are greater than every
    // column (columns are below u32::MAX) and are not read from `cols`.
    let mut keys = [_mm256_setzero_si256(); C];
    let mut flat = [[0i32; 8]; C];
    for (q, (key, out)) in keys.iter_mut().zip(flat.iter_mut()).enumerate() {
        let inside = _mm256_cmpgt_epi32(_mm256_set1_epi32((n - 8 * q) as i32), lane);
        let loaded = _mm256_maskload_epi32(cols.as_ptr().add(8 * q).cast::<i32>(), inside);
        *key = _mm256_blendv_epi8(padding, _mm256_xor_si256(loaded, flip), inside);
        _mm256_storeu_si256(out.as_mut_ptr().cast::<__m256i>(), *key);
    }
    let mut ranks = [_mm256_setzero_si256(); C];
    for &c in &flat.as_flattened()[..n] {
        let c = _mm256_set1_epi32(c);
        for (rank, key) in ranks.iter_mut().zip(&keys) {
            // True lanes are −1.
            *rank = _mm256_sub_epi32(*rank, _mm256_cmpgt_epi32(*key, c));
        }
    }
    let mut total = ranks[0];
    for rank in &ranks[1..] {
        total = _mm256_add_epi32(total, *rank);
    }
    let half = _mm_add_epi32(
        _mm256_castsi256_si128(total),
        _mm256_extracti128_si256::<1>(total),
    );
    let half = _mm_add_epi32(half, _mm_shuffle_epi32::<0b01_00_11_10>(half));
    let half = _mm_add_epi32(half, _mm_shuffle_epi32::<0b10_11_00_01>(half));
    // Padding lanes have rank n.
    let sum = _mm_cvtsi128_si32(half) as i64 - ((8 * C - n) * n) as i64;
    if sum != (n * (n - 1) / 2) as i64 {
        return false;
    }
    for (out, rank) in flat.iter_mut().zip(&ranks) {
        _mm256_storeu_si256(out.as_mut_ptr().cast::<__m256i>(), *rank);
    }
    for (k, &r) in flat.as_flattened()[..n].iter().enumerate() {
        let r = r as usize;
        debug_assert!(r < n);
        *out_cols.get_unchecked_mut(r) = *cols.get_unchecked(k);
        *out_vals.get_unchecked_mut(r) = *vals.get_unchecked(k);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::Ranker;
    use rand::{seq::SliceRandom, Rng, SeedableRng};

    #[test]
    fn ranker_sorts_distinct_columns_and_refuses_repeats() {
        // The detected path (AVX2 where the processor has it) and the portable one.
        for mut ranker in [Ranker::default(), Ranker::portable()] {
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
            assert!(ranker.place(&cols, &vals, &mut oc, &mut ov), "n = {n}");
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
                    assert!(!ranker.place(&repeated, &vals, &mut rc, &mut rv), "n = {n}");
                    assert!(rc.iter().all(|&c| c == 7) && rv.iter().all(|&v| v == 7.0));
                }
            }
        }
    }
}
