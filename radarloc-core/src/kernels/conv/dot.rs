//! The inner loop of [`super::im2col`]: two filter rows against two
//! columns, four wrapping `i32` dot products.
//!
//! The im2col schedule gathers a pixel's patch into `i8` taps and hands it
//! to [`Columns::load`], which lays it out for this loop:
//!
//! - Portable Rust (the default): the taps as they are. LLVM makes the loop
//!   `SMLABB`s on Cortex-M: one MAC per instruction, four loads per four
//!   MACs.
//! - With the core's `dsp` feature on an Arm target, the two pixels' taps
//!   are interleaved per quad and pre-split into halfwords, as CMSIS-NN
//!   widens its im2col columns to `q15` once: tap quad `(t0, t1, t2, t3)`
//!   of a column becomes the words `(t0 | t2 << 16)` and `(t1 | t3 << 16)`,
//!   which is what `SXTB16` makes of a filter word (bytes 0 and 2) and of
//!   the filter word rotated by 8 (bytes 1 and 3). So the loop splits only
//!   the two filter words of a quad; `SMLAD` adds both halfword products to
//!   an accumulator, and a 2 × 2 block takes its 16 MACs in 8 `SMLAD`s,
//!   4 `SXTB16`s and 6 loads. A column is split once per pixel and used by
//!   every output channel, and the loop needs 13 registers, so nothing
//!   spills (the split-in-the-loop version did: 30 instructions a quad
//!   against 20). The last `taps % 4` taps run in the plain loop.
//!
//! `SMLAD` wraps modulo 2³² like the portable sum, so both give the same
//! bits.

use crate::error::Error;

/// Taps (`cin·k²`) a column holds: the im2col staging column and the two
/// pre-split ones ([`Columns`]) are 2.5 KiB of stack with the `dsp`
/// feature. MICRO's largest patch is 432 (3×3 over 48 channels).
pub(super) const MAX_TAPS: usize = 512;

/// Two pixels' columns, as [`dot_2x2`] reads them.
pub(super) struct Columns {
    #[cfg(not(all(feature = "dsp", target_arch = "arm")))]
    taps: [[i8; MAX_TAPS]; 2],
    /// Per tap quad: pixel 0's even and odd halfword pairs, then pixel 1's.
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    quads: [[u32; 4]; MAX_TAPS / 4],
    /// The last `taps % 4` taps of each pixel.
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    tails: [[i8; 4]; 2],
    /// Taps per column.
    len: usize,
}

impl Columns {
    /// No columns yet.
    const EMPTY: Self = Self {
        #[cfg(not(all(feature = "dsp", target_arch = "arm")))]
        taps: [[0; MAX_TAPS]; 2],
        #[cfg(all(feature = "dsp", target_arch = "arm"))]
        quads: [[0; 4]; MAX_TAPS / 4],
        #[cfg(all(feature = "dsp", target_arch = "arm"))]
        tails: [[0; 4]; 2],
        len: 0,
    };

    /// Empty columns of `len` taps (at most [`MAX_TAPS`]: more are cut
    /// there, and [`Columns::load`] then refuses every column). From a
    /// constant: a struct literal was built in one 2 KiB stack slot and
    /// copied into another, doubling the schedule's frame.
    #[inline(always)]
    pub(super) fn new(len: usize) -> Self {
        let mut c = Self::EMPTY;
        c.len = len.min(MAX_TAPS + 1);
        c
    }

    /// Stores `taps` (`len` of them) as pixel `pixel`'s column (0 or 1).
    pub(super) fn load(&mut self, pixel: usize, taps: &[i8]) -> Result<(), Error> {
        if taps.len() != self.len || pixel > 1 {
            return Err(Error::OperandShape);
        }
        #[cfg(not(all(feature = "dsp", target_arch = "arm")))]
        {
            let column = self.taps.get_mut(pixel).ok_or(Error::OperandShape)?;
            let column = column.get_mut(..taps.len()).ok_or(Error::OperandShape)?;
            column.copy_from_slice(taps);
        }
        #[cfg(all(feature = "dsp", target_arch = "arm"))]
        {
            let (quads, tail) = taps.as_chunks::<4>();
            for (q, t) in self.quads.iter_mut().zip(quads) {
                let (even, odd) = dsp::halves(dsp::word(t));
                let at = 2 * pixel;
                if let Some(pair) = q.get_mut(at..at + 2) {
                    pair.copy_from_slice(&[even, odd]);
                }
            }
            // A loop of constant length: `copy_from_slice` of 0–3 bytes was
            // a `memcpy` call per pixel.
            let dst = self.tails.get_mut(pixel).ok_or(Error::OperandShape)?;
            for (i, d) in dst.iter_mut().enumerate() {
                *d = tail.get(i).copied().unwrap_or(0);
            }
        }
        Ok(())
    }
}

/// `[w0·c0, w0·c1, w1·c0, w1·c1]`, wrapping, where `c0`, `c1` are the two
/// loaded columns; `w0`, `w1` have the columns' length (a filter row).
#[inline(always)]
pub(super) fn dot_2x2(w0: &[i8], w1: &[i8], columns: &Columns) -> [i32; 4] {
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    {
        dsp::dot_2x2(w0, w1, columns)
    }
    #[cfg(not(all(feature = "dsp", target_arch = "arm")))]
    {
        let n = columns.len;
        let [c0, c1] = &columns.taps;
        match (c0.get(..n), c1.get(..n)) {
            (Some(c0), Some(c1)) => portable(w0, w1, c0, c1, [0; 4]),
            _ => [0; 4],
        }
    }
}

/// [`dot_2x2`] for the channel pairs `(2k, 2k + 1)`, `k < acc.len()`, of
/// `filter` (rows of `taps`): `acc[k]` gets their block. With the `dsp`
/// feature one assembly loop walks every pair (the per-pair Rust around
/// [`dot_2x2`] was ~130 instructions a block, as much as the MACs of a
/// short 1 × 1 row). Rows past the filter leave their blocks zero.
pub(super) fn pairs_2x2(filter: &[i8], taps: usize, columns: &Columns, acc: &mut [[i32; 4]]) {
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    if taps.is_multiple_of(4) && dsp::pairs_2x2(filter, taps, columns, acc) {
        return;
    }
    let mut rows = filter.chunks_exact(taps.max(1));
    for a in acc.iter_mut() {
        *a = match (rows.next(), rows.next()) {
            (Some(w0), Some(w1)) => dot_2x2(w0, w1, columns),
            _ => [0; 4],
        };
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
#[allow(unsafe_code)] // one loop of loads and DSP multiply-accumulates
mod dsp {
    pub(super) use super::super::super::dsp::{halves, word};
    use super::Columns;
    use core::arch::asm;

    /// The quads of one 2 × 2 block (label `2`): per quad, each filter
    /// word loaded and split, the pixel pair's four pre-split column words
    /// (the last load post-increments), eight `SMLAD`s; until `pc` is `end`.
    macro_rules! quad_loop {
        () => {
            concat!(
                "2:\n",
                "ldr {w13}, [{p0}], #4\n",
                "sxtb16 {w02}, {w13}\n",
                "sxtb16 {w13}, {w13}, ror #8\n",
                "ldrd {c0}, {c1}, [{pc}]\n",
                "smlad {s00}, {w02}, {c0}, {s00}\n",
                "smlad {s00}, {w13}, {c1}, {s00}\n",
                "ldrd {c0}, {c1}, [{pc}, #8]\n",
                "smlad {s01}, {w02}, {c0}, {s01}\n",
                "smlad {s01}, {w13}, {c1}, {s01}\n",
                "ldr {w13}, [{p1}], #4\n",
                "sxtb16 {w02}, {w13}\n",
                "sxtb16 {w13}, {w13}, ror #8\n",
                "smlad {s11}, {w02}, {c0}, {s11}\n",
                "smlad {s11}, {w13}, {c1}, {s11}\n",
                "ldrd {c0}, {c1}, [{pc}], #16\n",
                "smlad {s10}, {w02}, {c0}, {s10}\n",
                "smlad {s10}, {w13}, {c1}, {s10}\n",
                "cmp {pc}, {end}\n",
                "bne 2b",
            )
        };
    }

    /// The quads of a 2 × 2 block: `s[0] += w0·c0`, `s[1] += w0·c1`,
    /// `s[2] += w1·c0`, `s[3] += w1·c1` over `min(w0.len(), w1.len(),
    /// quads.len())` quads.
    ///
    /// In assembly because the register budget is the whole point: LLVM
    /// kept two of the accumulators on the stack whatever the Rust looked
    /// like (r6 and r7 are reserved on Thumb with frame pointers, leaving
    /// 12 registers). This loop takes exactly 12: four accumulators, three
    /// pointers and an end, a filter word's two halves, and a column pair.
    /// 19 instructions per 16 MACs, against 27–30 for the compiled loop.
    #[inline(always)]
    fn quads_2x2(w0: &[[i8; 4]], w1: &[[i8; 4]], quads: &[[u32; 4]], s: &mut [i32; 4]) {
        let n = w0.len().min(w1.len()).min(quads.len());
        if n == 0 {
            return;
        }
        let [mut s00, mut s01, mut s10, mut s11] = *s;
        // SAFETY: the loop reads `n` quads (4 bytes) from each filter row
        // and `n` column quads (16 bytes), each a prefix of its slice
        // (`n` is the shortest length and is non-zero, so the do-while
        // runs 1..=n times); the loads are word and doubleword loads the
        // Cortex-M4/M7/M33 allow unaligned (LDR) or from word-aligned
        // `[u32; 4]` (LDRD). It writes only the named registers; the
        // pointer operands are dead after the block. No stack, no flags
        // beyond those `cmp` sets, which nothing reads after it.
        unsafe {
            asm!(
                quad_loop!(),
                p0 = inout(reg) w0.as_ptr() => _,
                p1 = inout(reg) w1.as_ptr() => _,
                pc = inout(reg) quads.as_ptr() => _,
                end = in(reg) quads.as_ptr().add(n),
                s00 = inout(reg) s00,
                s01 = inout(reg) s01,
                s10 = inout(reg) s10,
                s11 = inout(reg) s11,
                w02 = out(reg) _,
                w13 = out(reg) _,
                c0 = out(reg) _,
                c1 = out(reg) _,
                options(nostack, readonly)
            );
        }
        *s = [s00, s01, s10, s11];
    }

    /// [`super::pairs_2x2`] for `taps` a multiple of 4: `false` (nothing
    /// written) if the operands do not cover `acc.len()` pairs.
    ///
    /// The loop of [`quads_2x2`] inside a loop over the pairs, which keeps
    /// its state (block pointer, column start, row length, pairs left) in
    /// 16 bytes of stack: the 12 registers are taken. 16 instructions a
    /// pair around the quads.
    pub(super) fn pairs_2x2(
        filter: &[i8],
        taps: usize,
        columns: &Columns,
        acc: &mut [[i32; 4]],
    ) -> bool {
        let n = taps / 4;
        let pairs = acc.len();
        if n == 0 || pairs == 0 || n > columns.quads.len() || filter.len() < 2 * pairs * taps {
            return false;
        }
        let quads = columns.quads.as_ptr();
        let p0 = filter.as_ptr();
        // SAFETY: pair k reads rows 2k and 2k + 1 of `filter` (taps bytes
        // each, inside: 2·pairs·taps ≤ len, checked) in words from `p0`
        // (advanced to the next pair's first row after each pair) and
        // `p1 = p0 + taps`, and the first `n` column quads (16 bytes each,
        // inside `columns.quads`: checked); it writes the `pairs` blocks of
        // `acc` (16 bytes each) through the block pointer. The stack
        // scratch is allocated and freed inside the block (no calls in
        // between). Unaligned LDR is allowed on Armv7E-M / Armv8-M
        // Mainline; LDRD/STRD go to the word-aligned quads and blocks.
        unsafe {
            asm!(
                "sub sp, sp, #16",
                "str {w02}, [sp]",
                "str {pc}, [sp, #4]",
                "str {w13}, [sp, #8]",
                "str {c0}, [sp, #12]",
                "3:",
                "movs {s00}, #0",
                "movs {s01}, #0",
                "movs {s10}, #0",
                "movs {s11}, #0",
                quad_loop!(),
                // Store the block, rewind the columns, step to the next pair
                // (its first row starts where this pair's second ended).
                "ldr {w02}, [sp]",
                "strd {s00}, {s01}, [{w02}]",
                "strd {s10}, {s11}, [{w02}, #8]",
                "add {w02}, {w02}, #16",
                "str {w02}, [sp]",
                "ldr {pc}, [sp, #4]",
                "ldr {w02}, [sp, #8]",
                "mov {p0}, {p1}",
                "add {p1}, {p1}, {w02}",
                "ldr {w02}, [sp, #12]",
                "subs {w02}, {w02}, #1",
                "str {w02}, [sp, #12]",
                "bne 3b",
                "add sp, sp, #16",
                p0 = inout(reg) p0 => _,
                p1 = inout(reg) p0.wrapping_add(taps) => _,
                pc = inout(reg) quads => _,
                end = in(reg) quads.wrapping_add(n),
                s00 = out(reg) _,
                s01 = out(reg) _,
                s10 = out(reg) _,
                s11 = out(reg) _,
                w02 = inout(reg) acc.as_mut_ptr() => _,
                w13 = inout(reg) taps => _,
                c0 = inout(reg) pairs => _,
                c1 = out(reg) _,
            );
        }
        true
    }

    #[inline(always)]
    pub(super) fn dot_2x2(w0: &[i8], w1: &[i8], columns: &Columns) -> [i32; 4] {
        let mut s = [0i32; 4];
        let (w0q, w0t) = w0.as_chunks::<4>();
        let (w1q, w1t) = w1.as_chunks::<4>();
        quads_2x2(w0q, w1q, &columns.quads, &mut s);
        // The last taps % 4 in the plain loop.
        let n = w0t.len();
        let [t0, t1] = &columns.tails;
        match (t0.get(..n), t1.get(..n)) {
            (Some(c0), Some(c1)) => super::portable(w0t, w1t, c0, c1, s),
            _ => s,
        }
    }
}
