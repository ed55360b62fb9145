//! `Σ w` over one output channel's filter, for the input offset folded out
//! of every schedule's sums (`Σ w·(x + off) = Σ w·x + off·Σ w`).
//!
//! Once per output channel and call: MICRO sums 0.23 M weights a scan. A
//! byte at a time that was 3.5 instructions a weight on the M4F (0.68 M a
//! scan); four bytes a word it is a load, an `EOR` and one `USADA8` (the
//! `dsp` feature) or two masked adds (portable). Both give the same bits:
//! an integer sum has one value.
//!
//! The word trick: `w ^ 0x80` is `w + 128` as an unsigned byte, so the sum
//! of four flipped bytes is `Σ w + 512`. `USADA8` adds the four bytes'
//! absolute differences from zero (themselves) to an accumulator; the
//! portable form adds bytes 0 + 1 and 2 + 3 into two 16-bit lanes, which
//! hold `LANE_WORDS` words' worth (2·255 each) before they could carry.

/// The wrapping sum of `filter`'s values.
#[cfg(not(all(feature = "mve", target_arch = "arm")))]
pub(super) fn filter_sum(filter: &[i8]) -> i32 {
    let (words, tail) = filter.as_chunks::<4>();
    let tail = tail.iter().fold(0i32, |s, &w| s + i32::from(w));
    // 128 a word, modulo 2³² as the sum is.
    let bias = (words.len() as i32).wrapping_mul(512);
    words_sum(words).wrapping_sub(bias).wrapping_add(tail)
}

/// The wrapping sum of `filter`'s values with Helium: `VADDVA.S8` adds 16
/// bytes to a scalar a vector, in a tail-predicated loop (two
/// instructions per 16 weights).
#[cfg(all(feature = "mve", target_arch = "arm"))]
#[allow(unsafe_code)] // one tail-predicated loop of vector loads and adds
pub(super) fn filter_sum(filter: &[i8]) -> i32 {
    if filter.is_empty() {
        return 0;
    }
    let mut sum = 0i32;
    // SAFETY: the loop reads `filter[..len]` (the last vector predicated
    // to the bytes left) and writes only `sum`, `lr` and `q0`; no stack.
    unsafe {
        core::arch::asm!(
            "dlstp.8 lr, {n}",
            "2:",
            "vldrb.u8 q0, [{p}], #16",
            "vaddva.s8 r2, q0",
            "letp lr, 2b",
            n = in(reg) filter.len(),
            p = inout(reg) filter.as_ptr() => _,
            // `VADDVA` accumulates in an even register.
            inout("r2") sum,
            out("lr") _,
            out("q0") _,
            options(nostack, readonly)
        );
    }
    sum
}

/// `Σ (w + 128)` over the words' bytes, modulo 2³².
#[cfg(all(feature = "dsp", target_arch = "arm", not(feature = "mve")))]
fn words_sum(words: &[[i8; 4]]) -> i32 {
    let sum = words.iter().fold(0u32, |acc, w| {
        super::super::dsp::usada8(super::super::dsp::word(w) ^ 0x8080_8080, 0, acc)
    });
    sum as i32
}

/// `Σ (w + 128)` over the words' bytes, modulo 2³².
#[cfg(not(all(any(feature = "dsp", feature = "mve"), target_arch = "arm")))]
fn words_sum(words: &[[i8; 4]]) -> i32 {
    // Words a lane accumulator takes before it is folded
    // (`128 · 2 · 255 = 65 280 < 2¹⁶`).
    const LANE_WORDS: usize = 128;
    words.chunks(LANE_WORDS).fold(0i32, |total, block| {
        let lanes = block.iter().fold(0u32, |acc, &[b0, b1, b2, b3]| {
            let v = u32::from_le_bytes([b0 as u8, b1 as u8, b2 as u8, b3 as u8]) ^ 0x8080_8080;
            acc + (v & 0x00ff_00ff) + ((v >> 8) & 0x00ff_00ff)
        });
        total.wrapping_add(((lanes & 0xffff) + (lanes >> 16)) as i32)
    })
}

#[cfg(test)]
mod tests {
    use super::filter_sum;

    /// Every length to 600 (lane folds, tails), extreme and mixed values.
    #[test]
    fn equals_the_plain_sum() {
        let mut state = 0x1234_5678u32;
        let mut buf = [0i8; 600];
        for len in 0..buf.len() {
            for fill in [None, Some(-128i8), Some(127)] {
                let v = &mut buf[..len];
                for w in v.iter_mut() {
                    state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    *w = fill.unwrap_or((state >> 24) as i8);
                }
                let plain: i32 = v.iter().map(|&w| i32::from(w)).sum();
                assert_eq!(filter_sum(v), plain, "len {len}, fill {fill:?}");
            }
        }
    }
}
