//! The im2col schedule: the patches of two output pixels are copied once
//! into two `i8` columns in the filter's (ci, ky, kx) order, a padding tap
//! holding the input zero point; each pair of output channels is then a
//! 2 × 2 block of dot products whose four accumulators stay in registers.
//! Every input value is loaded once per two channels and every weight once
//! per two pixels, instead of an accumulator load and store per MAC.
//!
//! The input offset is folded out of the inner loop, as CMSIS-NN does:
//! `Σ w·(x + off) = Σ w·x + off·Σ w`, with `off·Σ w` computed once per
//! channel. A padding tap holds `x = −off`, so it still contributes
//! `w·(−off + off) = 0`, exactly as the reference's skipped tap.
//!
//! This is the layout of CMSIS-NN's `arm_convolve_s8` (im2col columns,
//! `arm_nn_mat_mult_kernel_s8_s16`); the dot products are [`super::dot`].

use super::super::params::{Activation, OffsetParams, Window};
use super::super::requant::{pairs, ChannelRequant, OutputRange};
use super::dot::{dot_2x2, pairs_2x2, Columns, MAX_TAPS};
use super::Conv;
use crate::error::Error;

/// Output channels whose decoded requantization fits the stack table
/// (12 B each: 768 B). MICRO's widest convolution has 64 (transition 2);
/// a wider one runs tiled. 128 took the firmware's stack to 7.6 KiB, too
/// near its 8 KiB budget.
pub(super) const MAX_COUT: usize = 64;

/// Fewest output channels, and fewest taps, for which gathering the
/// columns pays; below them the tiled schedule was cheaper on the
/// Cortex-M4 (`scripts/firmware.sh` per-op costs). MICRO's 1-channel
/// attention output (1×1 over 4 channels) and its first node (3×3 over one
/// channel: 2.13 M against 2.66 M instructions) stay tiled; its 4-channel
/// node X^{0,2} takes 9.2 M here against 18.1 M tiled, a dense 3×3 layer
/// 3.6 M against 13.0 M (im2col figures with the `dsp` feature).
pub(super) const MIN_COUT: usize = 4;
/// See [`MIN_COUT`].
pub(super) const MIN_TAPS: usize = 16;

/// Whether the im2col schedule can run: the patch fits a column, the
/// channels fit the offset table, and the padding value `−off` is an `i8`.
pub(super) fn applies(conv: &Conv<'_, '_>) -> bool {
    conv.taps <= MAX_TAPS && conv.out.c <= MAX_COUT && conv.pad_value().is_some()
}

/// Whether the im2col schedule can run and pays ([`MIN_COUT`], [`MIN_TAPS`]).
pub(super) fn pays(conv: &Conv<'_, '_>) -> bool {
    applies(conv) && conv.out.c >= MIN_COUT && conv.taps >= MIN_TAPS
}

/// Runs the im2col schedule on checked operands. Not inlined: its columns
/// (2.5 KiB) are a frame of its own, not added to the direct schedule's.
#[inline(never)]
pub(super) fn convolve(conv: &Conv<'_, '_>, out: &mut [i8]) -> Result<(), Error> {
    let cout = conv.out.c;
    let zero = conv.pad_value().ok_or(Error::OperandShape)?;
    // Per channel: bias + off·Σ w and the requantization, decoded once.
    let mut channels = [ChannelRequant::default(); MAX_COUT];
    let channels = channels.get_mut(..cout).ok_or(Error::OperandShape)?;
    for (co, c) in channels.iter_mut().enumerate() {
        *c = ChannelRequant::new(
            conv.folded_bias(co)?,
            conv.channel(co)?.quant,
            conv.sum_bound(),
        );
    }
    let OffsetParams {
        output_offset,
        activation: Activation { min, max },
        ..
    } = conv.params;
    let range = OutputRange::new(output_offset, min, max);
    // One loop per requantization form, chosen once for the layer (a
    // branch per output cost ~8 instructions); with the `dsp` feature the
    // pixel pairs' outputs in assembly where every channel allows it.
    if !channels.iter().all(ChannelRequant::is_short) {
        return pixels::<false>(conv, channels, None, zero, &range, out);
    }
    if let Some(table) = pairs::PairTable::new(channels, &range) {
        return pixels::<true>(
            conv,
            table.channels(),
            Some(&table),
            zero,
            &table.rest_range(),
            out,
        );
    }
    pixels::<true>(conv, channels, None, zero, &range, out)
}

/// The pixel loop of [`convolve`], requantizing in the short form if
/// `SHORT` (every channel allows it). Not inlined: one frame for either
/// form, beside the caller's channel table.
#[inline(never)]
fn pixels<const SHORT: bool>(
    conv: &Conv<'_, '_>,
    channels: &[ChannelRequant],
    table: Option<&pairs::PairTable<'_>>,
    zero: i8,
    range: &OutputRange,
    out: &mut [i8],
) -> Result<(), Error> {
    let taps = conv.taps;
    let plane = conv.out.plane();
    let cout = conv.out.c;
    let filter = conv.filter.get(..cout * taps).ok_or(Error::OperandShape)?;
    // Blocks of one pixel pair (four accumulators per channel pair).
    let mut acc = [[0i32; 4]; MAX_COUT / 2];
    // Each pixel's patch is gathered here, then laid out for the dot
    // product (`Columns::load`).
    let mut staging = [0i8; MAX_TAPS];
    let staging = staging.get_mut(..taps).ok_or(Error::OperandShape)?;
    let mut columns = Columns::new(taps);
    for p in (0..plane).step_by(2) {
        // An odd last pixel computes its column twice and stores it once.
        let pair = p + 1 < plane;
        gather(conv, p, zero, staging)?;
        columns.load(0, staging)?;
        gather(conv, if pair { p + 1 } else { p }, zero, staging)?;
        columns.load(1, staging)?;
        // Every full channel pair's block, then the requantizations.
        let pairs = cout / 2;
        let blocks = acc.get_mut(..pairs).ok_or(Error::OperandShape)?;
        pairs_2x2(filter, taps, &columns, blocks);
        // Each channel's two outputs are adjacent bytes: one bounds check
        // a channel, its blocks' lanes in channel order.
        let lanes = blocks.as_flattened().as_chunks::<2>().0;
        let in_asm = pair && table.is_some_and(|t| pairs::requantize(t, lanes, out, p, plane));
        let mut rows = out.chunks_mut(plane.max(1));
        if in_asm {
            rows.by_ref().take(lanes.len()).for_each(drop);
        } else {
            // `lanes` first: zip stops there without taking another row.
            for ((&[a, b], q), row) in lanes.iter().zip(channels).zip(rows.by_ref()) {
                put::<SHORT>(row, p, pair, q, a, b, range);
            }
        }
        if let (Some(q), Some(row)) = (channels.get(2 * pairs), rows.next()) {
            // An odd last channel runs as a pair with itself.
            let w = filter.get(2 * pairs * taps..).ok_or(Error::OperandShape)?;
            let [s00, s01, ..] = dot_2x2(w, w, &columns);
            put::<SHORT>(row, p, pair, q, s00, s01, range);
        }
    }
    Ok(())
}

/// Pixels `p` and (if `pair`) `p + 1` of one channel's output plane `row`
/// from accumulators `a`, `b`.
#[inline(always)]
fn put<const SHORT: bool>(
    row: &mut [i8],
    p: usize,
    pair: bool,
    q: &ChannelRequant,
    a: i32,
    b: i32,
    range: &OutputRange,
) {
    let [a, b] = q.pair_as::<SHORT>(a, b, range);
    if pair {
        if let Some(o) = row.get_mut(p..).and_then(|o| o.first_chunk_mut::<2>()) {
            *o = [a, b];
        }
    } else if let Some(o) = row.get_mut(p) {
        *o = a;
    }
}

/// Writes output pixel `p`'s patch into `column` (`taps` entries in
/// (ci, ky, kx) order): the input inside the image, `zero` in padding.
fn gather(conv: &Conv<'_, '_>, p: usize, zero: i8, column: &mut [i8]) -> Result<(), Error> {
    let Window { k, stride, pad } = conv.window;
    let (ih, iw) = (conv.input.h, conv.input.w);
    let plane_len = (ih * iw).max(1);
    let ow = conv.out.w.max(1);
    // Top-left of the patch in padded coordinates.
    let (y0, x0) = ((p / ow) * stride, (p % ow) * stride);
    if k == 1 && pad == 0 {
        // Pointwise: one input value per channel.
        let at = y0 * iw + x0;
        let mut taps = column.iter_mut();
        for part in conv.input.parts {
            for x in part.iter().skip(at).step_by(plane_len) {
                let t = taps.next().ok_or(Error::OperandShape)?;
                *t = *x;
            }
        }
        return Ok(());
    }
    // Patch rows [ky_lo, ky_hi) and columns [lo, hi) inside the image: the
    // rest is padding.
    let (ky_lo, ky_hi) = inside(y0, k, pad, ih);
    let (lo, hi) = inside(x0, k, pad, iw);
    let n = hi - lo;
    // Start of patch row ky_lo, column lo in a plane.
    let first = (y0 + ky_lo).saturating_sub(pad) * iw + (x0 + lo).saturating_sub(pad);
    if n == k && ky_hi - ky_lo == k {
        // The whole patch is inside (most pixels): rows are array copies.
        match k {
            3 => return gather_inside::<3>(conv, first, column),
            7 => return gather_inside::<7>(conv, first, column),
            _ => {}
        }
    }
    let inside_rows = ky_lo..ky_hi;
    let inside_cols = lo..hi;
    match k {
        3 => return gather_border::<3>(conv, first, inside_rows, inside_cols, zero, column),
        7 => return gather_border::<7>(conv, first, inside_rows, inside_cols, zero, column),
        _ => {}
    }
    let mut rows = column.chunks_exact_mut(k.max(1));
    for part in conv.input.parts {
        for plane in part.chunks_exact(plane_len) {
            let mut at = first;
            for ky in 0..k {
                let row = rows.next().ok_or(Error::OperandShape)?;
                if ky < ky_lo || ky >= ky_hi {
                    row.fill(zero);
                    continue;
                }
                let (Some(dst), Some(src)) = (row.get_mut(lo..hi), plane.get(at..at + n)) else {
                    return Err(Error::OperandShape);
                };
                copy_short(dst, src);
                if n < k {
                    for (kx, t) in row.iter_mut().enumerate() {
                        if kx < lo || kx >= hi {
                            *t = zero;
                        }
                    }
                }
                at += iw;
            }
        }
    }
    Ok(())
}

/// [`gather`] for a `K × K` patch that overlaps the padding: patch rows
/// `rows` and columns `cols` are inside the image, starting at `first` in
/// every plane. Every loop has the constant trip count `K`, so the rows are
/// built in registers (the general loops' variable-length fills became
/// `memset` calls, ~20 instructions each for 3 bytes).
fn gather_border<const K: usize>(
    conv: &Conv<'_, '_>,
    first: usize,
    rows: core::ops::Range<usize>,
    cols: core::ops::Range<usize>,
    zero: i8,
    column: &mut [i8],
) -> Result<(), Error> {
    let iw = conv.input.w;
    let plane_len = (conv.input.h * iw).max(1);
    let mut out = column.as_chunks_mut::<K>().0.iter_mut();
    for part in conv.input.parts {
        for plane in part.chunks_exact(plane_len) {
            let mut at = first;
            for ky in 0..K {
                let row = out.next().ok_or(Error::OperandShape)?;
                let mut r = [zero; K];
                if rows.contains(&ky) {
                    for (kx, t) in r.iter_mut().enumerate() {
                        if cols.contains(&kx) {
                            let src = (at + kx).checked_sub(cols.start);
                            *t = src.and_then(|i| plane.get(i)).copied().unwrap_or(zero);
                        }
                    }
                    at += iw;
                }
                *row = r;
            }
        }
    }
    Ok(())
}

/// [`gather`] for a patch of `K × K` that lies inside the image, starting
/// at `first` in every plane.
fn gather_inside<const K: usize>(
    conv: &Conv<'_, '_>,
    first: usize,
    column: &mut [i8],
) -> Result<(), Error> {
    let iw = conv.input.w;
    let plane_len = (conv.input.h * iw).max(1);
    let mut rows = column.as_chunks_mut::<K>().0.iter_mut();
    for part in conv.input.parts {
        for plane in part.chunks_exact(plane_len) {
            let mut at = first;
            for _ in 0..K {
                let src = plane.get(at..).and_then(|s| s.first_chunk::<K>());
                let (Some(row), Some(src)) = (rows.next(), src) else {
                    return Err(Error::OperandShape);
                };
                *row = *src;
                at += iw;
            }
        }
    }
    Ok(())
}

/// `dst.copy_from_slice(src)` for the few bytes of a patch row, as a loop
/// the optimizer keeps inline (a `memcpy` call costs more than 3 bytes).
#[inline(always)]
pub(super) fn copy_short(dst: &mut [i8], src: &[i8]) {
    for i in 0..dst.len() {
        if let (Some(d), Some(&s)) = (dst.get_mut(i), src.get(i)) {
            *d = s;
        }
    }
}

/// Window positions `[lo, hi)` of a window of `k` starting at padded
/// coordinate `start` that fall inside `[0, size)` after removing `pad`.
#[inline(always)]
fn inside(start: usize, k: usize, pad: usize, size: usize) -> (usize, usize) {
    let lo = pad.saturating_sub(start).min(k);
    let hi = (size + pad).saturating_sub(start).min(k).max(lo);
    (lo, hi)
}
