//! `convolve_s8`: 2-D convolution over the channel concatenation of up to
//! two CHW inputs, per-channel requantization.
//!
//! Each output row is computed in tiles of [`TILE`] pixels held in local
//! int32 accumulators; for every (input channel, tap) the span of the tile
//! whose input column is inside the image is found arithmetically, so the
//! inner loop is a branch-free multiply-accumulate over contiguous input
//! (stride one) or strided input. Padding taps contribute nothing, as the
//! reference defines.
//!
//! Control flow depends on the shapes only, never on the data.

use super::params::{Dims, LeI32s, OffsetParams, PerChannelQuant, Window};
use crate::error::Error;

/// Output pixels accumulated at once (128 B of stack).
const TILE: usize = 32;

/// The (concatenated) input of a convolution: two CHW parts of one
/// height × width (the second may be empty).
#[derive(Clone, Copy, Debug)]
pub struct ConvInput<'a> {
    /// Parts, channel-concatenated in order.
    pub parts: [&'a [i8]; 2],
    /// Rows.
    pub h: usize,
    /// Columns.
    pub w: usize,
}

impl ConvInput<'_> {
    /// Total channels (`None` if a part is not a whole number of planes).
    pub fn channels(&self) -> Option<usize> {
        let plane = self.h * self.w;
        if plane == 0 {
            return None;
        }
        let mut c = 0;
        for p in self.parts {
            if p.len() % plane != 0 {
                return None;
            }
            c += p.len() / plane;
        }
        Some(c)
    }

    fn planes(&self) -> impl Iterator<Item = &[i8]> {
        let plane = (self.h * self.w).max(1);
        self.parts
            .into_iter()
            .flat_map(move |p| p.chunks_exact(plane.max(1)))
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

/// Convolution, TFLite `Conv2D` int8 semantics with per-channel
/// quantization: `out[co] = clamp(MBQM(bias[co] + Σ w·(x + input_offset)) +
/// output_offset)`.
///
/// `filter` is `[cout][cin][k][k]`, `bias` and `quant` have `cout` entries,
/// `out` is `cout × oh × ow` with `oh`, `ow` the window's output sizes.
#[allow(clippy::too_many_arguments)] // the operand list of CMSIS-NN's arm_convolve_s8
pub fn convolve_s8(
    input: &ConvInput<'_>,
    params: OffsetParams,
    window: Window,
    filter: &[i8],
    bias: LeI32s<'_>,
    quant: PerChannelQuant<'_>,
    out: &mut [i8],
    out_dims: Dims,
) -> Result<(), Error> {
    let input_offset = params.input_offset;
    let cin = input.channels().ok_or(Error::OperandShape)?;
    let Window { k, stride, pad } = window;
    let cout = out_dims.c;
    let taps = cin * k * k;
    if k == 0
        || stride == 0
        || pad >= k
        || window.out_size(input.h) != out_dims.h
        || window.out_size(input.w) != out_dims.w
        || filter.len() != cout * taps
        || bias.len() != cout
        || quant.len() != cout
        || out.len() != out_dims.elems()
    {
        return Err(Error::OperandShape);
    }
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
    for co in 0..cout {
        // Ranges, not a zip of chunk iterators: an outlined `Zip::new`
        // keeps a division-by-zero panic the optimizer cannot remove.
        let (Some(out_plane), Some(w_co)) = (
            out.get_mut(co * plane..(co + 1) * plane),
            filter.get(co * taps..(co + 1) * taps),
        ) else {
            return Err(Error::OperandShape);
        };
        let b = bias.get(co).ok_or(Error::OperandShape)?;
        let mq = quant.get(co).ok_or(Error::OperandShape)?;
        for (oy, out_row) in out_plane.chunks_exact_mut(ow.max(1)).enumerate() {
            for (tile, out_tile) in out_row.chunks_mut(TILE).enumerate() {
                let ox0 = tile * TILE;
                let n = out_tile.len();
                let mut acc = [b; TILE];
                for (plane, w_ci) in input.planes().zip(w_co.chunks_exact((k * k).max(1))) {
                    for (ky, w_row) in w_ci.chunks_exact(k.max(1)).enumerate() {
                        // Input row oy·stride + ky − pad, if inside the image.
                        let iy = oy * stride + ky;
                        if iy < pad || iy - pad >= ih {
                            continue;
                        }
                        let row_start = (iy - pad) * iw;
                        let Some(row) = plane.get(row_start..row_start + iw) else {
                            return Err(Error::OperandShape);
                        };
                        for (kx, &w) in w_row.iter().enumerate() {
                            let (lo, hi) = valid_span(ox0, n, stride, kx, pad, iw);
                            let ix = (ox0 + lo) * stride + kx - pad;
                            let (Some(xs), Some(accs)) = (row.get(ix..), acc.get_mut(lo..hi))
                            else {
                                continue;
                            };
                            let w = i32::from(w);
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
                    }
                }
                for (o, &a) in out_tile.iter_mut().zip(&acc) {
                    *o = params.requantize(a, mq);
                }
            }
        }
    }
    Ok(())
}
