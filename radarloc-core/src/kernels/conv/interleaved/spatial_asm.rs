//! The interleaved 3 × 3 blocks in Armv7E-M assembly (feature `dsp`).
//!
//! A block is two output channels at two adjacent pixels. Per tap: both
//! channels' pre-split filter pairs (two `LDRD`s, adjacent in the
//! reordered filter), then per pixel its strip word pair (`LDRD`) and four
//! `SMLAD`s, two a channel: 12 instructions per 16 MACs, against 13 for
//! one channel at four pixels, because every staged pair now feeds two
//! channels. That takes all 12 registers (four accumulators, four filter
//! halves, a strip pair, the strip and filter pointers), so the filter
//! row's end is read from the stack once a quad. The strip offsets are
//! assembler expressions of the tap, the pixel and the ring slot.
#![allow(unsafe_code)] // one loop of loads and DSP multiply-accumulates

use core::arch::asm;

/// The two `SMLAD`s of one channel at one pixel: `$acc += $we·{a} +
/// $wo·{b}`; with `first`, an `SMUAD` starts the sum (the block's first
/// tap), so no accumulator is cleared.
macro_rules! mac {
    ($acc:literal, $we:literal, $wo:literal) => {
        concat!(
            "smlad ", $acc, ", ", $we, ", {a}, ", $acc, "\n", "smlad ", $acc, ", ", $wo, ", {b}, ",
            $acc, "\n",
        )
    };
    (first $acc:literal, $we:literal, $wo:literal) => {
        concat!(
            "smuad ", $acc, ", ", $we, ", {a}\n", "smlad ", $acc, ", ", $wo, ", {b}, ", $acc, "\n",
        )
    };
}

/// Tap (`$r`, `$t`) of a quad: the two channels' filter pairs at
/// `(3r + t)·16` bytes, then pixels 0 and 1 (strip pairs at `((p + t)·3 +
/// slot_r)·8`, slot `{k$r}`): channel 0 into `{s0}`, `{s1}`, channel 1
/// into `{s2}`, `{s3}`.
macro_rules! tap {
    ($($first:ident)? $r:literal, $t:literal) => {
        concat!(
            "ldrd {we0}, {wo0}, [{pw}, #(3*", $r, "+", $t, ")*16]\n",
            "ldrd {we1}, {wo1}, [{pw}, #(3*", $r, "+", $t, ")*16+8]\n",
            "ldrd {a}, {b}, [{pin}, #((0+", $t, ")*3+{k", $r, "})*8]\n",
            mac!($($first)? "{s0}", "{we0}", "{wo0}"),
            mac!($($first)? "{s2}", "{we1}", "{wo1}"),
            "ldrd {a}, {b}, [{pin}, #((1+", $t, ")*3+{k", $r, "})*8]\n",
            mac!($($first)? "{s1}", "{we0}", "{wo0}"),
            mac!($($first)? "{s3}", "{we1}", "{wo1}"),
        )
    };
}

/// Every block of a row: per block the quads (the first quad's first tap
/// before the loop, with `SMUAD`s, the loop entered after it at label
/// `7`), the four sums stored (channel 0's pair at the accumulator
/// pointer, channel 1's 256 bytes on), the strip pointer stepped two
/// positions from the block's start and the filter pointer rewound, until
/// the accumulator pointer reaches its end. The loop state lives in 24
/// bytes of stack: accumulator pointer, block start, accumulator end,
/// filter start, filter end.
macro_rules! blocks {
    () => {
        concat!(
            "sub sp, sp, #24\n",
            "str {s0}, [sp]\n",
            "str {pin}, [sp, #4]\n",
            "str {s1}, [sp, #8]\n",
            "str {pw}, [sp, #12]\n",
            "str {s2}, [sp, #16]\n",
            "3:\n",
            tap!(first "0", "0"),
            "b 7f\n",
            "2:\n",
            tap!("0", "0"),
            "7:\n",
            tap!("0", "1"),
            tap!("0", "2"),
            tap!("1", "0"),
            tap!("1", "1"),
            tap!("1", "2"),
            tap!("2", "0"),
            tap!("2", "1"),
            tap!("2", "2"),
            "add {pw}, {pw}, #144\n",
            "add {pin}, {pin}, #{qstride}\n",
            "ldr {a}, [sp, #16]\n",
            "cmp {pw}, {a}\n",
            "bne 2b\n",
            "ldr {a}, [sp]\n",
            "strd {s2}, {s3}, [{a}, #256]\n",
            "strd {s0}, {s1}, [{a}], #8\n",
            "str {a}, [sp]\n",
            "ldr {pin}, [sp, #4]\n",
            "add {pin}, {pin}, #48\n",
            "str {pin}, [sp, #4]\n",
            "ldr {pw}, [sp, #12]\n",
            "ldr {b}, [sp, #8]\n",
            "cmp {a}, {b}\n",
            "bne 3b\n",
            "add sp, sp, #24\n",
        )
    };
}

/// Every block of a 3 × 3 output row pair (`blocks` pixel pairs from 0)
/// of the filter rows `row` of two channels (`[quad][ky][kx][channel][we,
/// wo]`), kernel row 0 in ring slot `ROT`: channel 0's sums into `acc[..2
/// blocks]`, channel 1's into `acc[64..64 + 2 blocks]`. `false` (nothing
/// written) if the operands do not cover it.
pub(super) fn row_spatial<const RS: usize, const ROT: usize>(
    row: &[u32],
    strip: &[u32],
    acc: &mut [i32; 128],
    blocks: usize,
) -> bool {
    let quads = row.len() / 36;
    // Block `j` reads positions 2j ..= 2j + 3 of every quad's RS·6 words.
    let Some(last_quad) = quads.checked_sub(1) else {
        return false;
    };
    let last = last_quad * RS * 6 + ((2 * blocks + 1) * 3 + 2) * 2 + 2;
    if blocks == 0 || blocks > 32 || row.len() != quads * 36 || last > strip.len() {
        return false;
    }
    let acc = acc.as_mut_ptr();
    // SAFETY: block `j` (of `blocks`: the loop ends when the accumulator
    // pointer, 8 bytes a block from `acc`, reaches `acc + 2·blocks`) runs
    // the quad loop `quads` times (the filter pointer advances 144 bytes a
    // pass from the row's start to its end, and is rewound per block);
    // pass `q` reads the row's word pairs at 144q + {0, 8, …, 136} bytes
    // and strip word pairs at 12j + q·RS·6 + ((p + t)·3 + slot)·2 words,
    // p < 2, t < 3, slot < 3: below `last` (checked). It writes
    // `acc[2j .. 2j + 2]` and `acc[64 + 2j .. 64 + 2j + 2]`, inside the 128
    // (`blocks ≤ 32`). The strip, the filter row and `acc` are word arrays,
    // so every LDRD/STRD is word-aligned. The 24 bytes of stack are
    // allocated and freed inside the block, with no call between. Flags
    // only from `cmp`.
    unsafe {
        asm!(
            blocks!(),
            pin = inout(reg) strip.as_ptr() => _,
            pw = inout(reg) row.as_ptr() => _,
            s0 = inout(reg) acc => _,
            s1 = inout(reg) acc.wrapping_add(2 * blocks) => _,
            s2 = inout(reg) row.as_ptr().wrapping_add(row.len()) => _,
            s3 = out(reg) _,
            we0 = out(reg) _,
            wo0 = out(reg) _,
            we1 = out(reg) _,
            wo1 = out(reg) _,
            a = out(reg) _,
            b = out(reg) _,
            k0 = const ROT % 3,
            k1 = const (ROT + 1) % 3,
            k2 = const (ROT + 2) % 3,
            qstride = const RS * 24,
        );
    }
    true
}
