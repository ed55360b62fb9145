//! The interleaved blocks with SSE2 on x86-64, for host conformance runs
//! over thousands of scans. `PMADDWD` multiplies eight halfword pairs and
//! adds each pair into a 32-bit lane: four `SMLAD`s in one instruction,
//! the same wrapping sums (a product of two sign-extended `i8`s cannot
//! reach the one case where it wraps, `(−2¹⁵)²·2`).
//!
//! - 1 × 1: the strip's 16 pixels of a quad are eight vectors of two
//!   pixels' `[a, b]` pairs; the filter pair `[we, wo]` broadcast against
//!   them, 16 pixels in eight accumulators.
//! - 3 × 3: a tap of both channels of a pair is one vector `[we0, wo0,
//!   we1, wo1]`; a pixel's strip pair broadcast `[a, b, a, b]` against it
//!   gives both channels at once, four pixels in four accumulators.
//!
//! A lane pair's sum is one output. SSE2 is part of the x86-64 baseline.
#![allow(unsafe_code)] // calls into `#[target_feature(enable = "sse2")]` functions

use super::CHUNK;
use core::arch::x86_64::{
    __m128i, _mm_add_epi32, _mm_cvtsi128_si32, _mm_madd_epi16, _mm_set_epi32, _mm_setzero_si128,
    _mm_shuffle_epi32,
};

/// Every block of a 1 × 1 chunk of the pre-split filter `row` (`[quad][we,
/// wo]`): `false` (nothing written) if the strip does not cover it.
pub(super) fn row_pointwise(row: &[u32], strip: &[u32], acc: &mut [i32; CHUNK]) -> bool {
    if row.len() / 2 * CHUNK * 2 > strip.len() {
        return false;
    }
    // SAFETY: SSE2 is in every x86-64 CPU (the target's baseline).
    unsafe { pointwise(row, strip, acc) };
    true
}

/// Every 3 × 3 block of a row pair (`blocks` pixel pairs from 0), as
/// [`super::row_spatial`] computes them: `false` (nothing written) unless
/// the row is a whole number of four-pixel groups.
pub(super) fn row_spatial<const RS: usize, const ROT: usize>(
    row: &[u32],
    strip: &[u32],
    acc: &mut [i32; 128],
    blocks: usize,
) -> bool {
    if !blocks.is_multiple_of(2) || blocks > 32 {
        return false;
    }
    // SAFETY: SSE2 is in every x86-64 CPU (the target's baseline).
    unsafe { spatial::<RS, ROT>(row, strip, acc, 2 * blocks) };
    true
}

#[target_feature(enable = "sse2")]
fn pointwise(row: &[u32], strip: &[u32], acc: &mut [i32; CHUNK]) {
    let mut sums = [_mm_setzero_si128(); CHUNK / 2];
    let quads = strip.as_chunks::<{ CHUNK * 2 }>().0;
    for (&[we, wo], quad) in row.as_chunks::<2>().0.iter().zip(quads) {
        let w = words(&[we, wo, we, wo]);
        for (s, x) in sums.iter_mut().zip(quad.as_chunks::<4>().0) {
            *s = _mm_add_epi32(*s, _mm_madd_epi16(w, words(x)));
        }
    }
    for (out, s) in acc.as_chunks_mut::<2>().0.iter_mut().zip(sums) {
        let [a0, b0, a1, b1] = lanes(s);
        *out = [a0.wrapping_add(b0), a1.wrapping_add(b1)];
    }
}

#[target_feature(enable = "sse2")]
fn spatial<const RS: usize, const ROT: usize>(
    row: &[u32],
    strip: &[u32],
    acc: &mut [i32; 128],
    pixels: usize,
) {
    let (ch0, ch1) = acc.split_at_mut(64);
    let groups = ch0
        .as_chunks_mut::<4>()
        .0
        .iter_mut()
        .zip(ch1.as_chunks_mut::<4>().0);
    let quads = row.as_chunks::<4>().0.chunks_exact(9);
    for (g, (out0, out1)) in groups.take(pixels / 4).enumerate() {
        let mut sums = [_mm_setzero_si128(); 4];
        for (taps, quad) in quads.clone().zip(strip.chunks_exact(RS * 6)) {
            // The quad's positions, six words each (three slots' pairs).
            let cells = quad.as_chunks::<6>().0;
            for (tap, w) in taps.iter().enumerate() {
                let (r, t) = (tap / 3, tap % 3);
                let slot = (r + ROT) % 3;
                let w = words(w);
                let Some(four) = cells.get(4 * g + t..4 * g + t + 4) else {
                    continue;
                };
                for (s, cell) in sums.iter_mut().zip(four) {
                    if let (Some(&a), Some(&b)) = (cell.get(2 * slot), cell.get(2 * slot + 1)) {
                        *s = _mm_add_epi32(*s, _mm_madd_epi16(w, words(&[a, b, a, b])));
                    }
                }
            }
        }
        for (p, s) in sums.into_iter().enumerate() {
            let [a0, b0, a1, b1] = lanes(s);
            if let (Some(o0), Some(o1)) = (out0.get_mut(p), out1.get_mut(p)) {
                (*o0, *o1) = (a0.wrapping_add(b0), a1.wrapping_add(b1));
            }
        }
    }
}

/// Four words as a vector (lane 0 first).
#[target_feature(enable = "sse2")]
fn words(&[w0, w1, w2, w3]: &[u32; 4]) -> __m128i {
    _mm_set_epi32(w3 as i32, w2 as i32, w1 as i32, w0 as i32)
}

/// A vector's four 32-bit lanes.
#[target_feature(enable = "sse2")]
fn lanes(v: __m128i) -> [i32; 4] {
    [
        _mm_cvtsi128_si32(v),
        _mm_cvtsi128_si32(_mm_shuffle_epi32::<0b01>(v)),
        _mm_cvtsi128_si32(_mm_shuffle_epi32::<0b10>(v)),
        _mm_cvtsi128_si32(_mm_shuffle_epi32::<0b11>(v)),
    ]
}

#[cfg(test)]
mod tests {
    use super::super::{portable_pointwise, portable_spatial, CHUNK};

    /// A word of two halfwords in `i8` range, as staging and the filter
    /// split make them.
    fn pair(state: &mut u32) -> u32 {
        let mut half = || {
            *state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            u32::from((*state >> 24) as u8 as i8 as i16 as u16)
        };
        half() | half() << 16
    }

    /// Both SSE2 blocks give the portable blocks' sums, for every quad
    /// count MICRO has and every ring rotation, extremes included.
    #[test]
    fn equal_the_portable_blocks() {
        let mut state = 7;
        for quads in [1, 3, 4, 12, 37] {
            let row: [u32; 74] = core::array::from_fn(|_| pair(&mut state));
            let strip: [u32; 1184] = core::array::from_fn(|_| pair(&mut state));
            let row = &row[..2 * quads];
            let (mut fast, mut plain) = ([0; CHUNK], [0; CHUNK]);
            assert!(super::row_pointwise(row, &strip, &mut fast));
            portable_pointwise(row, &strip, &mut plain);
            assert_eq!(fast, plain, "1 × 1, {quads} quads");
        }
        let lowest = u32::from(-128i16 as u16) * 0x1_0001;
        for quads in [1, 2, 12] {
            for fill in [None, Some(lowest)] {
                let word = |s: &mut u32| fill.unwrap_or_else(|| pair(s));
                let row: [u32; 432] = core::array::from_fn(|_| word(&mut state));
                let strip: [u32; 1584] = core::array::from_fn(|_| word(&mut state));
                let row = &row[..36 * quads];
                let (mut fast, mut plain) = ([0; 128], [0; 128]);
                assert!(super::row_spatial::<18, 1>(row, &strip, &mut fast, 8));
                portable_spatial::<18, 1>(row, &strip, &mut plain, 8);
                assert_eq!(fast, plain, "3 × 3, {quads} quads, fill {fill:?}");
                assert!(super::row_spatial::<66, 2>(row, &strip, &mut fast, 32));
                portable_spatial::<66, 2>(row, &strip, &mut plain, 32);
                assert_eq!(
                    fast, plain,
                    "3 × 3 at 64 wide, {quads} quads, fill {fill:?}"
                );
            }
        }
    }
}
