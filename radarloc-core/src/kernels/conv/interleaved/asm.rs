//! The interleaved 1 × 1 blocks in Armv7E-M assembly (feature `dsp`; the
//! 3 × 3 blocks are [`super::spatial_asm`]).
//!
//! A block is one output channel at four pixels. One quad: the filter
//! word's halfword pairs (pre-split once a call, one `LDRD`), then per
//! pixel its strip word pair (`LDRD`) and two `SMLAD`s: 13 instructions
//! per 16 MACs, in 11 registers (four accumulators, the filter word's
//! halves, a strip word pair, the strip and filter pointers and the end),
//! so nothing spills.
#![allow(unsafe_code)] // one loop of loads and DSP multiply-accumulates

use super::CHUNK;
use core::arch::asm;

/// A pixel's two `SMLAD`s into `$acc` (`{we}·{a}`, `{wo}·{b}`). With
/// `first`, the block's first tap: an `SMUAD` starts the sum, so no
/// accumulator is cleared before the loop.
macro_rules! mac {
    ($acc:literal) => {
        concat!(
            "smlad ",
            $acc,
            ", {we}, {a}, ",
            $acc,
            "\n",
            "smlad ",
            $acc,
            ", {wo}, {b}, ",
            $acc,
            "\n",
        )
    };
    (first $acc:literal) => {
        concat!(
            "smuad ",
            $acc,
            ", {we}, {a}\n",
            "smlad ",
            $acc,
            ", {wo}, {b}, ",
            $acc,
            "\n",
        )
    };
}

/// One pixel of a tap: the word pair at byte offset `$off` of `{pin}`,
/// then [`mac!`].
macro_rules! pixel {
    ($($first:ident)? $acc:literal, $off:expr) => {
        concat!("ldrd {a}, {b}, [{pin}, #", $off, "]\n", mac!($($first)? $acc))
    };
}

/// The blocks of a row, around a block loop `$quads` (which advances
/// `{pin}` by the quads it read and `{pw}` to `{end}`, and starts the four
/// sums with `SMUAD`s): per block the loop, the four sums stored, the
/// strip pointer stepped `$step` bytes from the block's start and the
/// filter pointer rewound, until the accumulator pointer reaches the row's
/// end. The loop state (accumulator pointer, block start, accumulator end,
/// filter start) lives in 16 bytes of stack: the 12 registers are taken.
macro_rules! row_loop {
    ($step:literal, $quads:expr) => {
        concat!(
            "sub sp, sp, #16\n",
            "str {s0}, [sp]\n",
            "str {pin}, [sp, #4]\n",
            "str {s1}, [sp, #8]\n",
            "str {pw}, [sp, #12]\n",
            "3:\n",
            $quads,
            "ldr {a}, [sp]\n",
            "strd {s2}, {s3}, [{a}, #8]\n",
            "strd {s0}, {s1}, [{a}], #16\n",
            "str {a}, [sp]\n",
            "ldr {pin}, [sp, #4]\n",
            "add {pin}, {pin}, #",
            $step,
            "\n",
            "str {pin}, [sp, #4]\n",
            "ldr {pw}, [sp, #12]\n",
            "ldr {b}, [sp, #8]\n",
            "cmp {a}, {b}\n",
            "bne 3b\n",
            "add sp, sp, #16\n",
        )
    };
}

/// The row loop `row_loop!($step, $quads)` with the operands both kernels
/// share (strip, filter row and its end, the accumulator row and the end
/// of its `$blocks` blocks) and `$consts`, the quad loop's constants.
macro_rules! row_asm {
    ($step:literal, $quads:expr, $strip:expr, $row:expr, $acc:expr, $blocks:expr, $($consts:tt)*) => {
        asm!(
            row_loop!($step, $quads),
            pin = inout(reg) $strip => _,
            pw = inout(reg) $row.as_ptr() => _,
            end = in(reg) $row.as_ptr().wrapping_add($row.len()),
            s0 = inout(reg) $acc => _,
            s1 = inout(reg) $acc.wrapping_add(4 * $blocks) => _,
            s2 = out(reg) _,
            s3 = out(reg) _,
            we = out(reg) _,
            wo = out(reg) _,
            a = out(reg) _,
            b = out(reg) _,
            $($consts)*
        )
    };
}

/// One 1 × 1 quad of a block: the pre-split filter pair (`LDRD`, the
/// filter pointer stepped), then pixel 0's pair, which steps the strip
/// pointer to the next quad, and the other three read back from there.
/// With `first`, the block's first quad, whose `SMUAD`s start the sums.
macro_rules! quad_1x1 {
    ($($first:ident)?) => {
        concat!(
            "ldrd {we}, {wo}, [{pw}], #8\n",
            "ldrd {a}, {b}, [{pin}], #{qstride}\n",
            mac!($($first)? "{s0}"),
            pixel!($($first)? "{s1}", "8-{qstride}"),
            pixel!($($first)? "{s2}", "16-{qstride}"),
            pixel!($($first)? "{s3}", "24-{qstride}"),
        )
    };
}

/// The 1 × 1 quad loop: the first quad (`SMUAD`s), an odd quad if the
/// rest is odd (the rest is `8·quads` bytes of the row, so bit 3 of its
/// length says), then two quads a pass, so the loop test is paid once per
/// 32 MACs.
macro_rules! quads_1x1 {
    () => {
        concat!(
            quad_1x1!(first),
            "sub {a}, {end}, {pw}\n",
            "tst {a}, #8\n",
            "beq 5f\n",
            quad_1x1!(),
            "5:\n",
            "cmp {pw}, {end}\n",
            "beq 6f\n",
            "2:\n",
            quad_1x1!(),
            quad_1x1!(),
            "cmp {pw}, {end}\n",
            "bne 2b\n",
            "6:\n",
        )
    };
}

/// Every block of a 1 × 1 chunk (four, its 16 pixels) of the pre-split
/// filter `row` (`[quad][we, wo]`): `false` (nothing written) if the
/// operands do not cover it.
pub(super) fn row_pointwise(row: &[u32], strip: &[u32], acc: &mut [i32; CHUNK]) -> bool {
    let quads = row.len() / 2;
    if quads == 0 || row.len() != quads * 2 || quads * CHUNK * 2 > strip.len() {
        return false;
    }
    // SAFETY: block `j` (of 4) runs quads `quads` times in all (the first,
    // one more if the rest is odd, then two a pass; the filter pointer
    // advances 8 bytes a quad to `end`, `8·quads` bytes on, and is rewound
    // per block); quad `q` reads the row's word pair 2q and strip words
    // 8j + 32q + 0..8, inside the strip's first quads·32 words (checked).
    // It writes `acc[4j .. 4j + 4]`. LDRD/STRD on the word arrays are
    // word-aligned. The 16 bytes of stack are allocated and freed inside
    // the block, with no call between. Flags only from `tst`/`cmp`/`subs`.
    unsafe {
        row_asm!(
            "32",
            quads_1x1!(),
            strip.as_ptr(),
            row,
            acc.as_mut_ptr(),
            CHUNK / 4,
            qstride = const CHUNK * 8,
        );
    }
    true
}
