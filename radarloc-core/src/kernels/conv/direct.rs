//! The direct 3 × 3 schedule (stride 1, padding 1: every 3 × 3 layer of
//! MICRO): no im2col. For each output row the three input rows it reads
//! are copied, for every input channel, into a padded strip (the zero
//! point on both sides), and each 2 × 2 block (two output channels, two
//! adjacent pixels) reads its taps straight from the strip: one word at
//! `x − 1` holds both pixels' three taps of a row (`b0 b1 b2` and
//! `b1 b2 b3`), and one word of the filter holds a row's three weights.
//!
//! With the core's `dsp` feature on Arm a row of a block is one word load
//! and two `SXTB16`s of input, the same per output channel for its
//! weights, and four multiply-accumulates (`SMLAD` for the outer taps,
//! `SMLABB`/`SMLABT` for the middle one): 17 instructions per 12 MACs, and
//! no per-pixel gather (im2col copied and split every tap of every pixel:
//! about 4.5 instructions a tap, which dominated the 4- and 8-channel
//! layers). Portable Rust computes the same sums from the same strip.
//!
//! The offset is folded out as in [`super::im2col`] (`Σ w·x + off·Σ w`;
//! a padding cell holds `x = −off`, so it adds nothing).

use super::super::params::{Activation, OffsetParams};
use super::super::requant::{ChannelRequant, OutputRange};
use super::Conv;
use crate::error::Error;

/// Strip bytes: `cin · 3 · RS` must fit (MICRO's largest, 16 channels of
/// 64 columns, is 3 264 B; 48 of 16 is 2 880 B). About the stack the
/// im2col schedule takes, in a frame of its own.
const STRIP: usize = 3328;

/// Output channels whose `bias + off·Σ w` fit the stack table (256 B).
const MAX_COUT: usize = 64;

/// Strip row stride for an input `W` wide: a pad, `W` values, a pad, and
/// room for the last word load of an odd width.
const fn row_stride(w: usize) -> usize {
    w + 4
}

/// Whether the direct schedule runs this convolution: 3 × 3, stride 1,
/// padding 1, a width it is compiled for, three to [`MAX_COUT`] output
/// channels (a filter word reads one byte beyond a 3-weight row, or one
/// before it: inside the filter when another channel's row is there), a
/// strip that fits, and a zero point that is an `i8`.
pub(super) fn applies(conv: &Conv<'_, '_>) -> bool {
    let w = conv.input.w;
    conv.window.k == 3
        && conv.window.stride == 1
        && conv.window.pad == 1
        && matches!(w, 4 | 8 | 16 | 32 | 64)
        && (3..=MAX_COUT).contains(&conv.out.c)
        && conv.taps / 9 * 3 * row_stride(w) <= STRIP
        && conv.pad_value().is_some()
}

/// Runs the direct schedule on checked operands ([`applies`] holds).
pub(super) fn convolve(conv: &Conv<'_, '_>, out: &mut [i8]) -> Result<(), Error> {
    match conv.input.w {
        4 => convolve_w::<8>(conv, out),
        8 => convolve_w::<12>(conv, out),
        16 => convolve_w::<20>(conv, out),
        32 => convolve_w::<36>(conv, out),
        64 => convolve_w::<68>(conv, out),
        _ => Err(Error::OperandShape),
    }
}

/// [`convolve`] for strip rows `RS` apart. Not inlined: each width's strip
/// is a frame of its own, not one frame holding all five, and none of
/// them adds to the im2col schedule's.
#[inline(never)]
fn convolve_w<const RS: usize>(conv: &Conv<'_, '_>, out: &mut [i8]) -> Result<(), Error> {
    let (h, w) = (conv.input.h, conv.input.w);
    let (taps, cout, plane) = (conv.taps, conv.out.c, conv.out.plane());
    let cin = taps / 9;
    let zero = conv.pad_value().ok_or(Error::OperandShape)?;
    let OffsetParams {
        output_offset,
        activation: Activation { min, max },
        ..
    } = conv.params;
    let range = OutputRange::new(output_offset, min, max);
    if RS != row_stride(w) || cin * 9 != taps || conv.out.w != w || conv.out.h != h {
        return Err(Error::OperandShape);
    }
    let mut strip = [zero; STRIP];
    let strip = strip.get_mut(..cin * 3 * RS).ok_or(Error::OperandShape)?;
    // Per channel: bias + off·Σ w once; the requantization is decoded
    // per row and channel pair (cheap next to a row of blocks).
    let mut bases = [0i32; MAX_COUT];
    let bases = bases.get_mut(..cout).ok_or(Error::OperandShape)?;
    for (co, b) in bases.iter_mut().enumerate() {
        *b = conv.folded_bias(co)?;
    }
    let channel = |co: usize| -> Result<ChannelRequant, Error> {
        let base = bases.get(co).copied().ok_or(Error::OperandShape)?;
        Ok(ChannelRequant::new(
            base,
            conv.channel(co)?.quant,
            conv.sum_bound(),
        ))
    };
    let filter = conv.filter.get(..cout * taps).ok_or(Error::OperandShape)?;
    // One output row's blocks of a channel pair (w ≤ 64).
    let mut row_blocks = [[0i32; 4]; 32];
    for y in 0..h {
        fill_strip::<RS>(conv, y, zero, strip)?;
        for co in (0..cout).step_by(2) {
            let co1 = if co + 1 < cout { co + 1 } else { co };
            let (q0, q1) = (channel(co)?, channel(co1)?);
            let rows = Rows::new(filter, taps, co, co1)?;
            let row0 = co * plane + y * w;
            let row1 = co1 * plane + y * w;
            // The row's blocks first, then each channel's outputs in one
            // tight loop: its requantization stays in registers (between
            // blocks, the 12-register assembly left none for it).
            let blocks = row_blocks.get_mut(..w / 2).ok_or(Error::OperandShape)?;
            for (x, b) in (0..w).step_by(2).zip(blocks.iter_mut()) {
                *b = rows.block::<RS>(strip, x)?;
            }
            let mut put = |row: usize, q: &ChannelRequant, lane: usize| {
                let Some(y) = out.get_mut(row..row + w) else {
                    return;
                };
                // The form is the channel's, chosen once for its row (in
                // assembly with the `dsp` feature where it applies).
                if q.requantize_row(&range, blocks, lane, y) {
                } else if q.is_short() {
                    requantize_row::<true>(y, blocks, lane, q, &range);
                } else {
                    requantize_row::<false>(y, blocks, lane, q, &range);
                }
            };
            put(row0, &q0, 0);
            if co1 != co {
                put(row1, &q1, 2);
            }
        }
    }
    Ok(())
}

/// One channel's output row from lanes `lane`, `lane + 1` of its blocks
/// (two pixels each), requantized in the short form if `SHORT`.
#[inline(always)]
fn requantize_row<const SHORT: bool>(
    y: &mut [i8],
    blocks: &[[i32; 4]],
    lane: usize,
    q: &ChannelRequant,
    range: &OutputRange,
) {
    for (o, b) in y.as_chunks_mut::<2>().0.iter_mut().zip(blocks) {
        let (Some(&a), Some(&c)) = (b.get(lane), b.get(lane + 1)) else {
            return;
        };
        *o = q.pair_as::<SHORT>(a, c, range);
    }
}

/// Copies input rows `y − 1`, `y`, `y + 1` of every channel into `strip`
/// (`cin` blocks of three rows `RS` apart, each row `zero, x₀ … x_{w−1},
/// zero, …`); a row outside the image is all `zero`.
fn fill_strip<const RS: usize>(
    conv: &Conv<'_, '_>,
    y: usize,
    zero: i8,
    strip: &mut [i8],
) -> Result<(), Error> {
    let (h, w) = (conv.input.h, conv.input.w);
    let mut rows = strip.chunks_exact_mut(RS);
    for plane in conv.input.planes() {
        for r in 0..3 {
            let row = rows.next().ok_or(Error::OperandShape)?;
            let src = (y + r)
                .checked_sub(1)
                .filter(|&iy| iy < h)
                .and_then(|iy| plane.get(iy * w..iy * w + w));
            let inner = row.get_mut(1..=w).ok_or(Error::OperandShape)?;
            match src {
                Some(src) => copy_words(inner, src),
                None => inner.fill(zero),
            }
        }
    }
    Ok(())
}

/// `dst.copy_from_slice(src)` (equal lengths, a multiple of 4) four bytes
/// a step: the rows are short, and a `memcpy` call per row cost more.
#[inline(always)]
fn copy_words(dst: &mut [i8], src: &[i8]) {
    let (d, dt) = dst.as_chunks_mut::<4>();
    let (s, st) = src.as_chunks::<4>();
    for (d, s) in d.iter_mut().zip(s) {
        *d = *s;
    }
    for (d, &s) in dt.iter_mut().zip(st) {
        *d = s;
    }
}

/// The filter rows of a channel pair.
struct Rows<'a> {
    /// The whole filter (`cout · taps`).
    filter: &'a [i8],
    /// Offsets of the two rows.
    at: [usize; 2],
    taps: usize,
}

impl<'a> Rows<'a> {
    fn new(filter: &'a [i8], taps: usize, co: usize, co1: usize) -> Result<Self, Error> {
        let rows = Self {
            filter,
            at: [co * taps, co1 * taps],
            taps,
        };
        // Both rows, and one byte past the later one or before the
        // earlier one (the word loads), are inside the filter.
        let end = co.max(co1) * taps + taps;
        if end > filter.len() || taps == 0 {
            return Err(Error::OperandShape);
        }
        Ok(rows)
    }

    /// The 2 × 2 block at pixels `x`, `x + 1` of the strip's output row:
    /// `[w0·x, w0·(x+1), w1·x, w1·(x+1)]`, wrapping.
    #[inline(always)]
    fn block<const RS: usize>(&self, strip: &[i8], x: usize) -> Result<[i32; 4], Error> {
        #[cfg(all(feature = "dsp", target_arch = "arm"))]
        {
            dsp::block::<RS>(self, strip, x)
        }
        #[cfg(not(all(feature = "dsp", target_arch = "arm")))]
        {
            self.block_portable::<RS>(strip, x)
        }
    }

    /// [`Rows::block`] in plain Rust.
    #[cfg_attr(all(feature = "dsp", target_arch = "arm"), allow(dead_code))]
    fn block_portable<const RS: usize>(&self, strip: &[i8], x: usize) -> Result<[i32; 4], Error> {
        let (Some(w0), Some(w1)) = (
            self.filter.get(self.at[0]..self.at[0] + self.taps),
            self.filter.get(self.at[1]..self.at[1] + self.taps),
        ) else {
            return Err(Error::OperandShape);
        };
        let mut s = [0i32; 4];
        for ((k0, k1), rows) in w0
            .chunks_exact(3)
            .zip(w1.chunks_exact(3))
            .zip(strip.chunks_exact(RS))
        {
            let b = rows.get(x..x + 4).ok_or(Error::OperandShape)?;
            for t in 0..3 {
                let (Some(&a), Some(&c), Some(&p), Some(&q)) =
                    (k0.get(t), k1.get(t), b.get(t), b.get(t + 1))
                else {
                    return Err(Error::OperandShape);
                };
                let (a, c, p, q) = (i32::from(a), i32::from(c), i32::from(p), i32::from(q));
                s[0] = s[0].wrapping_add(a * p);
                s[1] = s[1].wrapping_add(a * q);
                s[2] = s[2].wrapping_add(c * p);
                s[3] = s[3].wrapping_add(c * q);
            }
        }
        Ok(s)
    }
}

#[cfg(all(feature = "dsp", target_arch = "arm"))]
#[allow(unsafe_code)] // one loop of loads and DSP multiply-accumulates
mod dsp {
    use super::Rows;
    use crate::error::Error;
    use core::arch::asm;

    /// One 3-tap row of the block: the strip word at `[pin + $row]` split
    /// into `e` (taps at x − 1, x + 1) and `o` (x, x + 2), then channel 1's
    /// and channel 0's filter words. `$ror_e` / `$ror_o` are the rotations
    /// that put weights 0 and 2 in `ke` and weight 1 in `ko`, `$x0` / `$x1`
    /// the middle tap's multiply-accumulates for pixels x and x + 1.
    macro_rules! row {
        ($row:literal, $ror_e:literal, $ror_o:literal, $x0:literal, $x1:literal) => {
            concat!(
                "ldr {o}, [{pin}",
                $row,
                "]\n",
                "sxtb16 {e}, {o}\n",
                "sxtb16 {o}, {o}, ror #8\n",
                "ldr {ko}, [{pw}, {off1}]\n",
                taps!("{s10}", "{s11}", $ror_e, $ror_o, $x0, $x1),
                "ldr {ko}, [{pw}], #3\n",
                taps!("{s00}", "{s01}", $ror_e, $ror_o, $x0, $x1),
            )
        };
    }

    /// One channel's three taps of a row for both pixels, its filter word
    /// in `ko`: split, then the outer taps by `SMLAD` and the middle one by
    /// `$x0` / `$x1` into accumulators `$a` (pixel x) and `$b` (x + 1).
    macro_rules! taps {
        ($a:literal, $b:literal, $ror_e:literal, $ror_o:literal, $x0:literal, $x1:literal) => {
            concat!(
                "sxtb16 {ke}, {ko}",
                $ror_e,
                "\n",
                "sxtb16 {ko}, {ko}",
                $ror_o,
                "\n",
                "smlad ",
                $a,
                ", {ke}, {e}, ",
                $a,
                "\n",
                $x0,
                " ",
                $a,
                ", {ko}, {o}, ",
                $a,
                "\n",
                "smlad ",
                $b,
                ", {ke}, {o}, ",
                $b,
                "\n",
                $x1,
                " ",
                $b,
                ", {ko}, {e}, ",
                $b,
                "\n",
            )
        };
    }

    /// The loop over input channels: three rows, then the next channel's
    /// block of the strip.
    macro_rules! block_asm {
        ($ror_e:literal, $ror_o:literal, $x0:literal, $x1:literal,
         $pin:ident, $pw:ident, $end:ident, $off1:ident, $s:ident, $rs:ident) => {
            asm!(
                "2:",
                row!("", $ror_e, $ror_o, $x0, $x1),
                row!(", #{rs}", $ror_e, $ror_o, $x0, $x1),
                row!(", #{rs2}", $ror_e, $ror_o, $x0, $x1),
                "add {pin}, {pin}, #{rs3}",
                "cmp {pw}, {end}",
                "bne 2b",
                pin = inout(reg) $pin => _,
                pw = inout(reg) $pw => _,
                end = in(reg) $end,
                off1 = in(reg) $off1,
                s00 = inout(reg) $s[0],
                s01 = inout(reg) $s[1],
                s10 = inout(reg) $s[2],
                s11 = inout(reg) $s[3],
                e = out(reg) _,
                o = out(reg) _,
                ke = out(reg) _,
                ko = out(reg) _,
                rs = const $rs,
                rs2 = const 2 * $rs,
                rs3 = const 3 * $rs,
                options(nostack, readonly)
            )
        };
    }

    /// The block in assembly: 12 registers (four accumulators, a strip
    /// word's two halves, a filter word's two halves, the strip and filter
    /// pointers, the second row's offset and the end), so nothing spills.
    ///
    /// A filter word covers a 3-weight row and one byte more: after the
    /// row (`k0 k1 k2 ·`, split unrotated) while a later channel's row
    /// follows, else before it (`· k0 k1 k2`, split rotated, tap 1 in the
    /// top half: the last pair of channels, whose first channel is not the
    /// filter's first since `applies` wants three or more).
    #[inline(always)]
    pub(super) fn block<const RS: usize>(
        rows: &Rows<'_>,
        strip: &[i8],
        x: usize,
    ) -> Result<[i32; 4], Error> {
        let cin = rows.taps / 9;
        // The loop reads strip bytes [x, x + 4) of every row of the `cin`
        // blocks.
        let strip_end = (cin.max(1) - 1) * 3 * RS + 2 * RS + x + 4;
        let [a0, a1] = rows.at;
        let after = a1 + rows.taps < rows.filter.len();
        let (first, last) = if after {
            (a0, a1 + rows.taps + 1)
        } else {
            (a0.wrapping_sub(1), a1 + rows.taps)
        };
        if cin == 0 || a1 < a0 || first > a0 || strip_end > strip.len() || last > rows.filter.len()
        {
            return Err(Error::OperandShape);
        }
        let mut s = [0i32; 4];
        let pin = strip.as_ptr().wrapping_add(x);
        let pw = rows.filter.as_ptr().wrapping_add(first);
        let end = pw.wrapping_add(rows.taps);
        let off1 = a1 - a0;
        // SAFETY: the loop runs `cin` times (the filter pointer advances
        // 9 bytes a pass and stops at `end`, cin·9 bytes on); pass `c`
        // reads strip words at `x + c·3·RS + {0, RS, 2·RS}` (checked above
        // to end inside `strip`) and filter words at `first + 9c + {0,3,6}`
        // and `first + off1 + 9c + {0,3,6}`, 4 bytes each: from `first`
        // (≥ 0, checked) to `last` (inside the filter, checked). Unaligned
        // LDR is allowed on Armv7E-M and Armv8-M Mainline for normal
        // memory. Only the named registers are written; the pointers are
        // dead after the block.
        unsafe {
            if after {
                block_asm!("", ", ror #8", "smlabb", "smlabt", pin, pw, end, off1, s, RS);
            } else {
                block_asm!(", ror #8", "", "smlatb", "smlatt", pin, pw, end, off1, s, RS);
            }
        }
        Ok(s)
    }
}
