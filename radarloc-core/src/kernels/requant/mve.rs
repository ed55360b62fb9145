//! The short form in Helium assembly (feature `mve`, Cortex-M55), four
//! values a vector: one channel's output run, and the affine's plane.
//!
//! Each loop loads four sums (base included) and runs [`short_tail!`], in
//! a tail-predicated loop (`DLSTP.32`/`LETP`), with every shift and the
//! output offset as `ChannelRequant::folded_terms` decodes them, so any
//! short channel takes it.
#![allow(unsafe_code)] // one tail-predicated loop of vector loads, arithmetic and byte stores

use super::{ChannelRequant, OutputRange};
use core::arch::asm;

/// The short form on the vector `q0` (the sum, base included), with the
/// output offset folded into `{rnd}` (`FoldedTerms`): `VSHL` by the left
/// shift, `VQRDMULH` by M0 (TFLite's SaturatingRoundingDoublingHighMul
/// itself: `SMMULR` of the doubled sum, which is what the short form
/// computes, and it cannot saturate there), the sign correction where a
/// right shift rounds (`VSHR #31`, `VAND` with `q4`, all ones or zeros,
/// `VADD`), the rounding term, the right shift (`VSHL` by a negative
/// register), the clamp (`VMAX` `q2`, `VMIN` `q3`: the range lies inside
/// `i8`, so it saturates too) and a truncating byte store (`VSTRB.32`).
macro_rules! short_tail {
    (general) => {
        concat!(
            "vshl.s32 q0, {left}\n",
            "vqrdmulh.s32 q0, q0, {mult}\n",
            "vshr.s32 q1, q0, #31\n",
            "vand q1, q1, q4\n",
            short_tail!(end),
        )
    };
    // No left shift and a right shift (MICRO's convolutions and affines):
    // the sign correction always applies.
    (folded) => {
        concat!(
            "vqrdmulh.s32 q0, q0, {mult}\n",
            "vshr.s32 q1, q0, #31\n",
            short_tail!(end),
        )
    };
    (end) => {
        concat!(
            "vadd.i32 q0, q0, q1\n",
            "vadd.i32 q0, q0, {rnd}\n",
            "vshl.s32 q0, {right}\n",
            "vmax.s32 q0, q0, q2\n",
            "vmin.s32 q0, q0, q3\n",
            "vstrb.32 q0, [r0], #4\n",
        )
    };
}

/// The setup before the loop: `q2` (min), `q3` (max), and for the
/// general tail `q4`, the sign correction's mask (all ones where a right
/// shift rounds). Registers are short there (the mean's loop takes all
/// 12), so min and max share `{mm}` and `lr` carries the mask before it
/// takes the loop count.
macro_rules! short_setup {
    (folded) => {
        "vdup.32 q2, {min}\nvdup.32 q3, {max}\n"
    };
    (general) => {
        concat!(
            "vdup.32 q3, {mm}\n",
            "vshl.i32 q2, q3, #16\n",
            "vshr.s32 q2, q2, #16\n",
            "vshr.s32 q3, q3, #16\n",
            "asr lr, {right}, #31\n",
            "vdup.32 q4, lr\n",
        )
    };
}

/// The tail-predicated loop over `{n}` values: [`short_setup!`], then per
/// vector `$load` (the sum into `q0`, base included) and [`short_tail!`]
/// of the `$kind` the channel takes.
macro_rules! short_loop {
    ($kind:ident, $load:expr) => {
        concat!(
            short_setup!($kind),
            "dlstp.32 lr, {n}\n",
            "2:\n",
            $load,
            short_tail!($kind),
            "letp lr, 2b\n",
        )
    };
}

/// One loop over the folded terms `$t` (the `folded` tail where the
/// channel has no left shift and a right shift, else the `general` one),
/// the range `$range`, the count `$n` and the output pointer (`r0`, a low
/// register as narrowing stores take), beside the load's `$operands`.
macro_rules! short_asm {
    ($load:expr, $t:expr, $range:expr, $n:expr, $out:expr, $($operands:tt)*) => {
        if $t.x_shift == 1 && $t.sign {
            short_asm!(@folded, $load, $t, $range, $n, $out, $($operands)*
                min = in(reg) $range.min,
                max = in(reg) $range.max,
            )
        } else {
            short_asm!(@general, $load, $t, $range, $n, $out, $($operands)*
                left = in(reg) $t.x_shift as i32 - 1,
                // min in the low half, max in the high one (both `i8`).
                mm = in(reg) ($range.max << 16) | ($range.min & 0xffff),
                out("q4") _,
            )
        }
    };
    (@$kind:ident, $load:expr, $t:expr, $range:expr, $n:expr, $out:expr, $($operands:tt)*) => {
        asm!(
            short_loop!($kind, $load),
            $($operands)*
            n = in(reg) $n,
            inout("r0") $out => _,
            mult = in(reg) $t.multiplier,
            rnd = in(reg) $t.round,
            right = in(reg) -($t.right as i32),
            out("lr") _,
            out("q0") _,
            out("q1") _,
            out("q2") _,
            out("q3") _,
            options(nostack)
        )
    };
}

/// `out[i] = clamp(MBQM(acc[i]) + offset)` in the folded short form, for
/// every `i < min(acc.len(), out.len())`: the bits of the `dsp` loop and
/// of the portable short form (`ChannelRequant::pair_as`). `round` is the
/// channel's `ChannelRequant::folded_round`, which the caller decoded once
/// (so the channel is short, with no left shift and a right shift): 11
/// instructions per four outputs, against 20 per two for the `dsp` loop.
#[inline(always)]
pub(super) fn requantize_run(
    q: &ChannelRequant,
    round: i32,
    range: &OutputRange,
    acc: &[i32],
    out: &mut [i8],
) -> bool {
    let n = acc.len().min(out.len());
    if n == 0 {
        return true;
    }
    // SAFETY: the tail-predicated loop runs over `n` elements (`DLSTP.32`
    // counts them, the last vector predicated to those left): it reads
    // `acc[..n]` (word loads, 4-aligned: an `i32` slice) and writes
    // `out[..n]` (byte stores, one a lane), both at least `n` long. It
    // writes only the declared registers and `lr`; no stack.
    unsafe {
        short_asm!(
            @folded,
            "vldrw.u32 q0, [{acc}], #16\nvadd.i32 q0, q0, {base}\n",
            ChannelTerms { multiplier: q.multiplier, round, right: u32::from(q.right) },
            range, n, out.as_mut_ptr(),
            acc = inout(reg) acc.as_ptr() => _,
            base = in(reg) q.base,
            min = in(reg) range.min,
            max = in(reg) range.max,
        );
    }
    true
}

/// The terms the folded tail reads, for [`requantize_run`], whose caller
/// decoded the rounding term (`FoldedTerms` without the checks).
struct ChannelTerms {
    multiplier: i32,
    round: i32,
    right: u32,
}

/// The affine's plane: `y[i] = clamp(MBQM(base + w·x[i]) + offset)` for
/// every `i < min(x.len(), y.len())`, the loop of [`requantize_run`] with
/// a widening byte load (`VLDRB.S32`) and a `VMUL` by `w` in front (14
/// instructions per four outputs, against 9.5 an output for the `dsp`
/// loop). Returns how many it wrote, or `None` (nothing written) unless
/// the channel is short.
#[inline(always)]
pub(super) fn requantize_scaled(
    q: &ChannelRequant,
    range: &OutputRange,
    w: i8,
    x: &[i8],
    y: &mut [i8],
) -> Option<usize> {
    let n = x.len().min(y.len());
    let t = q.folded_terms(range.offset)?;
    if n == 0 {
        return Some(0);
    }
    // SAFETY: the tail-predicated loop runs over `n` elements: it reads
    // `x[..n]` and writes `y[..n]`, a byte a lane, both at least `n` long.
    // It writes only the declared registers and `lr`; no stack.
    unsafe {
        short_asm!(
            "vldrb.s32 q0, [r1], #4\nvmul.i32 q0, q0, {w}\nvadd.i32 q0, q0, {base}\n",
            t, range, n, y.as_mut_ptr(),
            // Widening loads take low base registers.
            inout("r1") x.as_ptr() => _,
            w = in(reg) i32::from(w),
            base = in(reg) t.base,
        );
    }
    Some(n)
}

/// The three-group mean's outputs: `out[i] = clamp(MBQM(base + a[i] +
/// b[i] + c[i]) + offset)` for every `i` below the shortest length, three
/// widening loads and three `VADD`s before [`short_tail!`] (16
/// instructions per four outputs). Returns how many it wrote, or `None`
/// (nothing written) unless the channel is short.
#[inline(always)]
pub(super) fn requantize_sum3(
    q: &ChannelRequant,
    range: &OutputRange,
    [a, b, c]: [&[i8]; 3],
    out: &mut [i8],
) -> Option<usize> {
    let n = a.len().min(b.len()).min(c.len()).min(out.len());
    let t = q.folded_terms(range.offset)?;
    if n == 0 {
        return Some(0);
    }
    // SAFETY: the tail-predicated loop runs over `n` elements: it reads
    // `a[..n]`, `b[..n]`, `c[..n]` and writes `out[..n]`, a byte a lane,
    // each at least `n` long. It writes only the declared registers and
    // `lr`; no stack.
    unsafe {
        short_asm!(
            concat!(
                "vldrb.s32 q0, [r1], #4\n",
                "vldrb.s32 q1, [r2], #4\n",
                "vadd.i32 q0, q0, q1\n",
                "vldrb.s32 q1, [r3], #4\n",
                "vadd.i32 q0, q0, q1\n",
                "vadd.i32 q0, q0, {base}\n",
            ),
            t, range, n, out.as_mut_ptr(),
            // Widening loads take low base registers.
            inout("r1") a.as_ptr() => _,
            inout("r2") b.as_ptr() => _,
            inout("r3") c.as_ptr() => _,
            base = in(reg) t.base,
        );
    }
    Some(n)
}
