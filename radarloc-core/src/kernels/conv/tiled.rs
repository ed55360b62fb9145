//! The tiled schedule: output pixels are computed in blocks of [`BLOCK`]
//! int32 accumulators (a column tile × as many rows as fit); for every tap
//! the span of the tile whose input column is inside the image is found
//! arithmetically, so the inner loop is a branch-free multiply-accumulate
//! over contiguous input (stride one) or strided input.

use super::super::params::Window;
use super::{Conv, ConvInput};
use crate::error::Error;

/// Output pixels accumulated at once (1 KiB of stack).
const BLOCK: usize = 256;

/// `accs[t] += w·(xs[t·stride] + input_offset)`, wrapping.
#[inline(always)]
fn mac_row(accs: &mut [i32], xs: &[i8], stride: usize, w: i32, input_offset: i32) {
    if stride == 1 {
        for (a, &x) in accs.iter_mut().zip(xs) {
            *a = a.wrapping_add(w * (i32::from(x) + input_offset));
        }
    } else {
        for (a, &x) in accs.iter_mut().zip(xs.iter().step_by(stride)) {
            *a = a.wrapping_add(w * (i32::from(x) + input_offset));
        }
    }
}

/// Tile positions `[lo, hi)` of a tile starting at output column `ox0`
/// (`n` pixels) whose input column for tap `kx` lies in `[0, iw)`.
#[inline(always)]
fn valid_span(
    ox0: usize,
    n: usize,
    stride: usize,
    kx: usize,
    pad: usize,
    iw: usize,
) -> (usize, usize) {
    // Input column of tile pixel t: (ox0 + t)·stride + kx − pad.
    let base = ox0 * stride + kx;
    let lo = if base >= pad {
        0
    } else {
        (pad - base).div_ceil(stride)
    };
    // Need base + t·stride < iw + pad.
    let limit = iw + pad;
    let hi = if base >= limit {
        0
    } else {
        (limit - base).div_ceil(stride).min(n)
    };
    (lo, hi.max(lo))
}

/// Runs the tiled schedule on checked operands. Not inlined: its
/// accumulator block is a frame of its own.
#[inline(never)]
pub(super) fn convolve(conv: &Conv<'_, '_>, out: &mut [i8]) -> Result<(), Error> {
    let Conv {
        input,
        params,
        window,
        out: out_dims,
        ..
    } = *conv;
    let input: &ConvInput<'_> = input;
    let input_offset = params.input_offset;
    let Window { k, stride, pad } = window;
    // `Conv::new` checked stride ≥ 1; `max` lets the optimizer see it too
    // (else `valid_span`'s division keeps a divide-by-zero panic).
    let stride = stride.max(1);
    let cout = out_dims.c;
    // A pointwise conv is one long row: longer tiles, fewer spans.
    let pointwise = k == 1 && stride == 1 && pad == 0;
    let (ih, iw, oh, ow) = if pointwise {
        (1, input.h * input.w, 1, out_dims.plane())
    } else {
        (input.h, input.w, out_dims.h, out_dims.w)
    };
    if ow == 0 {
        return Ok(());
    }
    let plane = oh * ow;
    // Column tiles of at most BLOCK pixels, then blocks of rows filling BLOCK
    // accumulators: the valid span of a tap is found once per block and
    // reused for every input channel and row.
    let tile_w = ow.min(BLOCK);
    let rows_per_block = (BLOCK / tile_w).max(1);
    let mut acc = [0i32; BLOCK];
    for co in 0..cout {
        // Ranges, not a zip of chunk iterators: an outlined `Zip::new`
        // keeps a division-by-zero panic the optimizer cannot remove.
        let Some(out_plane) = out.get_mut(co * plane..(co + 1) * plane) else {
            return Err(Error::OperandShape);
        };
        let super::Channel {
            filter: w_co,
            bias: b,
            quant: mq,
        } = conv.channel(co)?;
        for ox0 in (0..ow).step_by(tile_w) {
            let n = tile_w.min(ow - ox0);
            for oy0 in (0..oh).step_by(rows_per_block) {
                let rows = rows_per_block.min(oh - oy0);
                let Some(block) = acc.get_mut(..rows * n) else {
                    return Err(Error::OperandShape);
                };
                block.fill(b);
                for ky in 0..k {
                    for kx in 0..k {
                        let (lo, hi) = valid_span(ox0, n, stride, kx, pad, iw);
                        if lo >= hi {
                            continue;
                        }
                        let ix = (ox0 + lo) * stride + kx - pad;
                        for (ci, plane_in) in input.planes().enumerate() {
                            let Some(&w) = w_co.get((ci * k + ky) * k + kx) else {
                                return Err(Error::OperandShape);
                            };
                            let w = i32::from(w);
                            for r in 0..rows {
                                // Input row (oy0 + r)·stride + ky − pad, if inside.
                                let iy = (oy0 + r) * stride + ky;
                                if iy < pad || iy - pad >= ih {
                                    continue;
                                }
                                let at = (iy - pad) * iw + ix;
                                let (Some(xs), Some(accs)) = (
                                    plane_in.get(at..(iy - pad + 1) * iw),
                                    block.get_mut(r * n + lo..r * n + hi),
                                ) else {
                                    continue;
                                };
                                mac_row(accs, xs, stride, w, input_offset);
                            }
                        }
                    }
                }
                for (r, acc_row) in block.chunks_exact(n.max(1)).enumerate() {
                    let at = (oy0 + r) * ow + ox0;
                    let Some(out_row) = out_plane.get_mut(at..at + n) else {
                        return Err(Error::OperandShape);
                    };
                    for (o, &a) in out_row.iter_mut().zip(acc_row) {
                        *o = params.requantize(a, mq);
                    }
                }
            }
        }
    }
    Ok(())
}
