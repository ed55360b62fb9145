//! Nearest-neighbour ×2 upsample with requantization: a 256-entry table
//! per call (each input value has one output), each entry stored twice in
//! a halfword because each input value is written twice in each of two
//! output rows.

use super::params::{Dims, OffsetParams, PerTensorQuant};
use super::requant::{ChannelRequant, OutputRange};
use crate::error::Error;

/// The requantized value of every input byte, doubled: entry `v + 128`
/// is `y·0x0101` for `y = clamp(MBQM(v + input_offset) + output_offset)`.
/// Word-aligned: the assembly builder stores two entries a word.
#[repr(C, align(4))]
struct DoubledTable([u16; 256]);

impl DoubledTable {
    /// The entry for result `y`: `y` in both bytes.
    fn entry(y: i8) -> u16 {
        u16::from(y as u8) * 0x0101
    }

    /// Fills the table in place (512 bytes: returned by value they would
    /// be copied once more).
    fn fill(&mut self, params: OffsetParams, quant: PerTensorQuant) {
        #[cfg(all(feature = "dsp", target_arch = "arm"))]
        if asm::table(self, params, quant).is_some() {
            return;
        }
        let table = &mut self.0;
        let twice = Self::entry;
        let q = ChannelRequant::new(params.input_offset, quant.pair(), 128);
        if q.is_short() {
            // Two entries a step in the short form (|x + offset| is small).
            let range = OutputRange::new(
                params.output_offset,
                params.activation.min,
                params.activation.max,
            );
            for (x, t) in (-64i32..).zip(table.as_chunks_mut::<2>().0) {
                let [a, b] = q.pair_as::<true>(2 * x, 2 * x + 1, &range);
                *t = [twice(a), twice(b)];
            }
        } else {
            for (x, t) in (-128i32..).zip(table.iter_mut()) {
                *t = twice(params.requantize(x + params.input_offset, quant.pair()));
            }
        }
    }

    /// `y·0x0101` for input `v`.
    #[inline(always)]
    fn get(&self, v: i8) -> u16 {
        // `v as u8 ^ 0x80` is `v + 128`: below 256, so the check folds away.
        self.0
            .get(usize::from(v as u8 ^ 0x80))
            .copied()
            .unwrap_or(0)
    }

    /// `y` for input `v`.
    #[inline(always)]
    fn value(&self, v: i8) -> i8 {
        self.get(v) as u8 as i8
    }
}

/// Nearest-neighbour upsample of every plane onto `out_dims` (at most twice
/// the input size), requantized into the output's group:
/// `y = clamp(MBQM(x + input_offset) + output_offset)`.
pub fn upsample2x_s8(
    input: &[i8],
    in_dims: Dims,
    params: OffsetParams,
    quant: PerTensorQuant,
    out: &mut [i8],
    out_dims: Dims,
) -> Result<(), Error> {
    let (ip, op) = (in_dims.plane(), out_dims.plane());
    if input.len() != in_dims.elems()
        || out.len() != out_dims.elems()
        || in_dims.c != out_dims.c
        || out_dims.h > 2 * in_dims.h
        || out_dims.w > 2 * in_dims.w
        || ip == 0
        || op == 0
    {
        return Err(Error::OperandShape);
    }
    let mut table = DoubledTable([0; 256]);
    table.fill(params, quant);
    let (iw, ow) = (in_dims.w, out_dims.w);
    let exact = out_dims.h == 2 * in_dims.h && ow == 2 * iw;
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    if exact && asm::doubled_rows(input, iw, &table, out) {
        return Ok(());
    }
    for (x, y) in input
        .chunks_exact(ip.max(1))
        .zip(out.chunks_exact_mut(op.max(1)))
    {
        // Output rows 2i and 2i + 1 both repeat input row i.
        // `saturating_mul`: a wrapped product could be 0, a panic path.
        for (iy, rows) in y.chunks_mut(ow.max(1).saturating_mul(2)).enumerate() {
            let Some(in_row) = x.get(iy * iw..iy * iw + iw) else {
                return Err(Error::OperandShape);
            };
            let (first, second) = rows.split_at_mut(ow.min(rows.len()));
            if exact {
                // Both rows at once, four input values (16 outputs) a step:
                // two doubled entries make a word (a a b b).
                let (f8, _) = first.as_chunks_mut::<8>();
                let (s8, _) = second.as_chunks_mut::<8>();
                let (quads, _) = in_row.as_chunks::<4>();
                for ((f, s), &[a, b, c, d]) in f8.iter_mut().zip(s8.iter_mut()).zip(quads) {
                    let pair =
                        |x: i8, y: i8| u32::from(table.get(x)) | u32::from(table.get(y)) << 16;
                    let v = (u64::from(pair(c, d)) << 32 | u64::from(pair(a, b)))
                        .to_le_bytes()
                        .map(|b| b as i8);
                    *f = v;
                    *s = v;
                }
                let done = 4 * quads.len();
                for (k, &v) in in_row.iter().enumerate().skip(done) {
                    let t = table.value(v);
                    if let (Some(f), Some(s)) = (
                        first.get_mut(2 * k..2 * k + 2),
                        second.get_mut(2 * k..2 * k + 2),
                    ) {
                        f.copy_from_slice(&[t, t]);
                        s.copy_from_slice(&[t, t]);
                    }
                }
                continue;
            }
            let (pairs, odd) = first.as_chunks_mut::<2>();
            for (pair, &v) in pairs.iter_mut().zip(in_row) {
                let t = table.value(v);
                *pair = [t, t];
            }
            if let (Some(o), Some(&v)) = (odd.first_mut(), in_row.get(pairs.len())) {
                *o = table.value(v);
            }
            if let Some(src) = first.get(..second.len()) {
                second.copy_from_slice(src);
            }
        }
    }
    Ok(())
}

/// The exact ×2 upsample of a whole tensor in one assembly loop, 16 input
/// values (64 outputs) a pass: per 8 values one `LDRD`, eight `SXTB`/`ASR`
/// index extractions, eight `LDRH`s of doubled entries, four `ORR`s making
/// `a a b b` words and four `STRD`s (two to each output row): 25
/// instructions for 32 outputs on a Cortex-M4, against ~36 compiled.
#[cfg(all(feature = "dsp", target_arch = "arm"))]
#[allow(unsafe_code)] // one loop of loads, table reads and word stores
mod asm {
    use super::super::params::{OffsetParams, PerTensorQuant};
    use super::super::requant::{ChannelRequant, OutputRange};
    use super::DoubledTable;
    use core::arch::asm;

    /// The table in the short form with the offset folded, two entries a
    /// pass: `SMMLAR` adds the rounding term to the high product, so an
    /// entry is `SMMLAR`, the step to the next `x`, `ASR`, `SSAT` (the
    /// clamp, when the activation is the full `i8` range), and a pair is
    /// doubled by `PKHBT`, `UXTB16` and one `ORR`: 14 instructions a pair,
    /// against ~40 compiled. The sign correction `−[h < 0]` is folded too:
    /// `h` rises with the input value, so the entries below the first
    /// `h ≥ 0` are one loop with the rounding term less one, the rest
    /// another. `None` where that form does not apply.
    pub(super) fn table(
        table: &mut DoubledTable,
        params: OffsetParams,
        quant: PerTensorQuant,
    ) -> Option<()> {
        if params.activation.min > -128 || params.activation.max < 127 {
            return None;
        }
        let q = ChannelRequant::new(params.input_offset, quant.pair(), 128);
        let f = q.folded_terms(params.output_offset)?;
        let x_of = |v: i32| f.base.wrapping_add(v).wrapping_shl(f.x_shift);
        let h_of = |v: i32| super::super::dsp::smmulr(x_of(v), f.multiplier);
        // Entries 0..k have h < 0 (none if there is no sign correction).
        let (mut lo, mut hi) = (-128i32, 128i32);
        if f.sign {
            while lo < hi {
                let mid = (lo + hi) >> 1;
                if h_of(mid) < 0 {
                    lo = mid + 1;
                } else {
                    hi = mid;
                }
            }
        }
        let k = (lo + 128) as usize;
        let (pairs, _) = table.0.as_chunks_mut::<2>();
        let (below, above) = pairs.split_at_mut_checked(k / 2)?;
        fill_pairs(below, x_of(-128), f, f.round.wrapping_sub(1));
        let above = if k % 2 == 1 {
            // The pair across the boundary, in the plain short form.
            let (first, rest) = above.split_first_mut()?;
            let v = 2 * (k / 2) as i32 - 128;
            let range = OutputRange::new(params.output_offset, -128, 127);
            let [a, b] = q.pair_as::<true>(v, v + 1, &range);
            *first = [DoubledTable::entry(a), DoubledTable::entry(b)];
            rest
        } else {
            above
        };
        let v = 128 - 2 * above.len() as i32;
        fill_pairs(above, x_of(v), f, f.round);
        Some(())
    }

    /// `out[i]` = the doubled entries for `x + 2i·step` and
    /// `x + (2i + 1)·step` (`step = 2^x_shift`), rounding term `round`.
    fn fill_pairs(out: &mut [[u16; 2]], x: i32, f: super::super::requant::FoldedTerms, round: i32) {
        if out.is_empty() {
            return;
        }
        let p = out.as_mut_ptr();
        // SAFETY: writes `out.len() ≥ 1` words from `p` (STR; the pairs are
        // word-aligned in `DoubledTable`, and STR would allow a halfword-
        // aligned pair anyway on Armv7E-M and Armv8-M Mainline), the
        // do-while ending exactly at `end`.
        // Registers only besides those stores; flags from CMP.
        unsafe {
            asm!(
                "2:",
                "smmlar {a}, {x}, {m}, {rnd}",
                "add {x}, {x}, {step}",
                "smmlar {b}, {x}, {m}, {rnd}",
                "add {x}, {x}, {step}",
                "asr {a}, {a}, {right}",
                "asr {b}, {b}, {right}",
                "ssat {a}, #8, {a}",
                "ssat {b}, #8, {b}",
                "pkhbt {a}, {a}, {b}, lsl #16",
                "uxtb16 {a}, {a}",
                "orr {a}, {a}, {a}, lsl #8",
                "str {a}, [{p}], #4",
                "cmp {p}, {end}",
                "bne 2b",
                p = inout(reg) p => _,
                end = in(reg) p.wrapping_add(out.len()),
                x = inout(reg) x => _,
                step = in(reg) 1i32.wrapping_shl(f.x_shift),
                m = in(reg) f.multiplier,
                rnd = in(reg) round,
                right = in(reg) f.right,
                a = out(reg) _,
                b = out(reg) _,
                options(nostack)
            );
        }
    }

    /// Eight input values (one `LDRD` at `{pin}`) into 16 bytes of each of
    /// the two output rows (`{p1}`, `{p2}`), through the table `{t}`
    /// indexed by the signed value (it points at entry 128).
    macro_rules! eight {
        ($second:expr) => {
            concat!(
                "ldrd {w0}, {w1}, [{pin}], #8\n",
                four!("{w0}", $second),
                four!("{w1}", $second),
            )
        };
    }

    /// The four values of word `$w` (consumed): 8 bytes of each row, the
    /// second row's by the store `$second` (of `{a}`, `{b}`).
    macro_rules! four {
        ($w:literal, $second:expr) => {
            concat!(
                "sxtb {a}, ",
                $w,
                "\n",
                "sxtb {b}, ",
                $w,
                ", ror #8\n",
                "ldrh {a}, [{t}, {a}, lsl #1]\n",
                "ldrh {b}, [{t}, {b}, lsl #1]\n",
                "orr {a}, {a}, {b}, lsl #16\n",
                "sxtb {b}, ",
                $w,
                ", ror #16\n",
                "asr ",
                $w,
                ", ",
                $w,
                ", #24\n",
                "ldrh {b}, [{t}, {b}, lsl #1]\n",
                "ldrh ",
                $w,
                ", [{t}, ",
                $w,
                ", lsl #1]\n",
                "orr {b}, {b}, ",
                $w,
                ", lsl #16\n",
                "strd {a}, {b}, [{p1}], #8\n",
                $second,
                "\n",
            )
        };
    }

    /// `out` (`4·input.len()` bytes) as the exact ×2 upsample of `input`
    /// (planes of rows of `iw` values, contiguous): `false` (nothing
    /// written) unless `iw` is a non-zero multiple of 16 dividing
    /// `input.len()` and both slices are word-aligned (`LDRD`/`STRD`).
    pub(super) fn doubled_rows(
        input: &[i8],
        iw: usize,
        table: &DoubledTable,
        out: &mut [i8],
    ) -> bool {
        let n = input.len();
        let aligned = (input.as_ptr() as usize | out.as_ptr() as usize).is_multiple_of(4);
        if iw == 0
            || !iw.is_multiple_of(16)
            || !n.is_multiple_of(iw)
            || out.len() / 4 != n
            || !out.len().is_multiple_of(4)
            || !aligned
        {
            return false;
        }
        let t = table.0.as_ptr().wrapping_add(128);
        let p1 = out.as_mut_ptr();
        let end = input.as_ptr().wrapping_add(n);
        // One row a pass for the fixed widths: the second row's stores
        // reach it from the first's pointer (`2·iw − 8` past it once
        // advanced), and the pointer skips that row after each pass.
        macro_rules! fixed_width {
            ($second:literal, $skip:literal, $($eight:ident),+) => {
                asm!(
                    "2:",
                    $($eight!(concat!("strd {a}, {b}, [{p1}, ", $second, "]")),)+
                    concat!("add {p1}, {p1}, ", $skip),
                    "cmp {pin}, {end}",
                    "bne 2b",
                    pin = inout(reg) input.as_ptr() => _,
                    end = in(reg) end,
                    t = in(reg) t,
                    p1 = inout(reg) p1 => _,
                    w0 = out(reg) _,
                    w1 = out(reg) _,
                    a = out(reg) _,
                    b = out(reg) _,
                    options(nostack)
                )
            };
        }
        // SAFETY: reads `n` bytes of `input` (8 a step, word-aligned:
        // LDRD) and table entries at `t + v` for signed bytes `v`, i.e.
        // entries 0..256; writes, for each input row `r` (of `n / iw`),
        // output rows `2r` (from `p1`) and `2r + 1` (from `p2`, or at
        // `p1 + 2·iw` for the fixed widths), `2·iw` bytes each, 8 a step word-aligned (STRD): `4·n` bytes, the
        // length of `out`. Every loop is a do-while: `iw ≥ 16` values a
        // row, `n ≥ iw` values in all, and `iw` and `n` are multiples of
        // the step, so each loop ends exactly at its end pointer. Flags
        // from CMP only; no stack.
        unsafe {
            match iw {
                16 => fixed_width!("#24", "#32", eight, eight),
                32 => fixed_width!("#56", "#64", eight, eight, eight, eight),
                _ => asm!(
                    "2:",
                    "add {re}, {pin}, {iw}",
                    "3:",
                    eight!("strd {a}, {b}, [{p2}], #8"),
                    eight!("strd {a}, {b}, [{p2}], #8"),
                    "cmp {pin}, {re}",
                    "bne 3b",
                    "add {p1}, {p1}, {iw}, lsl #1",
                    "add {p2}, {p2}, {iw}, lsl #1",
                    "cmp {pin}, {end}",
                    "bne 2b",
                    pin = inout(reg) input.as_ptr() => _,
                    end = in(reg) end,
                    iw = in(reg) iw,
                    re = out(reg) _,
                    t = in(reg) t,
                    p1 = inout(reg) p1 => _,
                    p2 = inout(reg) p1.wrapping_add(2 * iw) => _,
                    w0 = out(reg) _,
                    w1 = out(reg) _,
                    a = out(reg) _,
                    b = out(reg) _,
                    options(nostack)
                ),
            }
        }
        true
    }
}
