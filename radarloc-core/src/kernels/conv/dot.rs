//! The inner loop of [`super::im2col`]: two filter rows against two
//! columns, four wrapping `i32` dot products.
//!
//! Portable Rust by default (LLVM makes it `SMLABB`s on Cortex-M: one MAC
//! per instruction, four loads per four MACs). With the core's `dsp` feature
//! on an Arm target, four taps at a time go through the DSP extension:
//! `SXTB16` sign-extends bytes 0 and 2 of a word (or, rotated by 8, bytes 1
//! and 3) into two halfwords, and `SMLAD` adds both halfword products to an
//! accumulator, so a 2 × 2 block takes 16 MACs in 8 `SMLAD`s from 4 word
//! loads. Both operands are split the same way, so the pairs match without
//! reordering the columns (CMSIS-NN reorders its `q15` columns instead).
//! `SMLAD` wraps modulo 2³² like the portable sum, so both give the same
//! bits.

/// `[w0·c0, w0·c1, w1·c0, w1·c1]`, wrapping. The four slices have one
/// length (a filter row's taps).
#[inline(always)]
pub(super) fn dot_2x2(w0: &[i8], w1: &[i8], c0: &[i8], c1: &[i8]) -> [i32; 4] {
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    {
        dsp::dot_2x2(w0, w1, c0, c1)
    }
    #[cfg(not(all(feature = "dsp", target_arch = "arm")))]
    {
        portable(w0, w1, c0, c1, [0; 4])
    }
}

/// The plain loop, from the accumulators `s`.
#[inline(always)]
fn portable(w0: &[i8], w1: &[i8], c0: &[i8], c1: &[i8], s: [i32; 4]) -> [i32; 4] {
    let [mut s00, mut s01, mut s10, mut s11] = s;
    for (((&a, &b), &x), &y) in w0.iter().zip(w1).zip(c0).zip(c1) {
        let (a, b, x, y) = (i32::from(a), i32::from(b), i32::from(x), i32::from(y));
        s00 = s00.wrapping_add(a * x);
        s01 = s01.wrapping_add(a * y);
        s10 = s10.wrapping_add(b * x);
        s11 = s11.wrapping_add(b * y);
    }
    [s00, s01, s10, s11]
}

#[cfg(all(feature = "dsp", target_arch = "arm"))]
#[allow(unsafe_code)] // three register-only DSP instructions, nothing else
mod dsp {
    use core::arch::asm;

    /// Four bytes as the word a little-endian load gives.
    #[inline(always)]
    fn word(&[b0, b1, b2, b3]: &[i8; 4]) -> u32 {
        u32::from_le_bytes([b0 as u8, b1 as u8, b2 as u8, b3 as u8])
    }

    /// `(sxtb16(x), sxtb16(x ror 8))`: bytes (0, 2) and (1, 3) as halfwords.
    #[inline(always)]
    fn halves(x: u32) -> (u32, u32) {
        let (even, odd): (u32, u32);
        // SAFETY: SXTB16 reads and writes registers only: no memory, no
        // stack, no flags.
        unsafe {
            asm!(
                "sxtb16 {e}, {x}",
                "sxtb16 {o}, {x}, ror #8",
                x = in(reg) x,
                // Written before `x` is read again: not `lateout`.
                e = out(reg) even,
                o = lateout(reg) odd,
                options(pure, nomem, nostack, preserves_flags)
            );
        }
        (even, odd)
    }

    /// `acc + lo(a)·lo(b) + hi(a)·hi(b)`, wrapping (SMLAD).
    #[inline(always)]
    fn smlad(a: u32, b: u32, acc: i32) -> i32 {
        let r: i32;
        // SAFETY: SMLAD reads and writes registers only (it may set the
        // sticky Q flag on overflow, which nothing here reads): no memory,
        // no stack.
        unsafe {
            asm!(
                "smlad {r}, {a}, {b}, {acc}",
                a = in(reg) a,
                b = in(reg) b,
                acc = in(reg) acc,
                r = lateout(reg) r,
                options(pure, nomem, nostack)
            );
        }
        r
    }

    #[inline(always)]
    pub(super) fn dot_2x2(w0: &[i8], w1: &[i8], c0: &[i8], c1: &[i8]) -> [i32; 4] {
        let (mut s00, mut s01, mut s10, mut s11) = (0i32, 0i32, 0i32, 0i32);
        // Arrays, not `chunks_exact`: a zip of four slice iterators has one
        // length check per call and inlines; four `ChunksExact` did not.
        let (w0q, w0t) = w0.as_chunks::<4>();
        let (w1q, w1t) = w1.as_chunks::<4>();
        let (c0q, c0t) = c0.as_chunks::<4>();
        let (c1q, c1t) = c1.as_chunks::<4>();
        for (((a, b), x), y) in w0q.iter().zip(w1q).zip(c0q).zip(c1q) {
            let (a0, a1) = halves(word(a));
            let (x0, x1) = halves(word(x));
            s00 = smlad(a1, x1, smlad(a0, x0, s00));
            let (y0, y1) = halves(word(y));
            s01 = smlad(a1, y1, smlad(a0, y0, s01));
            let (b0, b1) = halves(word(b));
            s10 = smlad(b1, x1, smlad(b0, x0, s10));
            s11 = smlad(b1, y1, smlad(b0, y0, s11));
        }
        // The last taps % 4 in the plain loop (equal lengths, so the quads
        // and tails line up).
        super::portable(w0t, w1t, c0t, c1t, [s00, s01, s10, s11])
    }
}
