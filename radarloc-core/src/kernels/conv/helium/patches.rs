//! The Helium schedule's im2col form for the large kernels its
//! channel-last kernels do not take (MICRO's 7 × 7 / stride 2 stem), as
//! one dot product per output. Small ones with few channels in (MICRO's
//! 1- and 4-channel first 3 × 3 nodes) stay on the DSP schedule: their
//! patch rows cost more to stage than the dot products save (1.22 M and
//! 1.12 M instructions here against 0.59 M and 0.47 M).
//!
//! Per output row, every output pixel's patch is staged in the filter's own
//! `[ci][ky][kx]` order (the zero point where the window leaves the
//! image), so the blob's filter rows are the other operand as they lie;
//! then the 2 × 2 blocks of [`super::vector_blocks`] run over `cin·k²` bytes. A
//! window row inside the image is one copy of `k` bytes.

use super::super::im2col::copy_short;
use super::super::outputs::Outputs;
use super::super::Conv;
use super::{vector_blocks, MAX_W, STAGE_BYTES};
use crate::error::Error;

/// The smallest kernel the patch form takes.
const MIN_K: usize = 5;

/// Whether the patch form runs this convolution: a kernel of 5 × 5 or
/// more, an even output width of at most [`MAX_W`] whose row of patches
/// fits the stage, an even channel count out, and a zero point that is an
/// `i8` where there is padding.
pub(super) fn applies(conv: &Conv<'_, '_>) -> bool {
    let (ow, cout) = (conv.out.w, conv.out.c);
    conv.window.k >= MIN_K
        && ow >= 2
        && ow.is_multiple_of(2)
        && ow <= MAX_W
        && cout >= 2
        && cout.is_multiple_of(2)
        && cout <= super::super::outputs::MAX_COUT
        && ow.saturating_mul(conv.taps) <= STAGE_BYTES
        && (conv.window.pad == 0 || conv.pad_value().is_some())
}

/// Runs the patch form on checked operands ([`applies`] holds).
#[inline(never)]
pub(super) fn convolve(conv: &Conv<'_, '_>, out: &mut [i8]) -> Result<(), Error> {
    let (oh, ow, taps) = (conv.out.h, conv.out.w, conv.taps);
    let outputs = Outputs::new(conv)?;
    let mut stage = [0i8; STAGE_BYTES];
    let stage = stage.get_mut(..ow * taps).ok_or(Error::OperandShape)?;
    let filter = conv
        .filter
        .get(..conv.out.c * taps)
        .ok_or(Error::OperandShape)?;
    let plane = oh * ow;
    for oy in 0..oh {
        stage_patches(conv, oy, stage)?;
        vector_blocks(&outputs, filter, stage, taps, plane, oy * ow, out)?;
    }
    Ok(())
}

/// Output row `oy`'s patches into `stage`, `[x][ci][ky][kx]`.
fn stage_patches(conv: &Conv<'_, '_>, oy: usize, stage: &mut [i8]) -> Result<(), Error> {
    let win = conv.window;
    let (k, stride, pad) = (win.k, win.stride, win.pad);
    let (h, w) = (conv.input.h, conv.input.w);
    let taps = conv.taps.max(1);
    let kk = (k * k).max(1);
    let zero = conv.pad_value().unwrap_or(0);
    for (ci, plane) in conv.input.planes().enumerate() {
        for ky in 0..k {
            // The input row this window row reads, if inside the image.
            let row = (oy * stride + ky)
                .checked_sub(pad)
                .filter(|&iy| iy < h)
                .and_then(|iy| plane.get(iy * w..iy * w + w));
            let at = ci * kk + ky * k;
            for (x, patch) in stage.chunks_exact_mut(taps).enumerate() {
                let dst = patch.get_mut(at..at + k).ok_or(Error::OperandShape)?;
                let start = (x * stride).checked_sub(pad);
                match (row, start) {
                    (Some(row), Some(ix)) if ix + k <= w => {
                        // A byte loop, not a `memcpy` call (6 322 a MICRO
                        // scan, 0.3 M instructions for their 7 bytes each).
                        copy_short(dst, row.get(ix..ix + k).ok_or(Error::OperandShape)?);
                    }
                    (Some(row), _) => {
                        for (kx, cell) in dst.iter_mut().enumerate() {
                            let ix = (x * stride + kx).checked_sub(pad);
                            *cell = ix.and_then(|ix| row.get(ix)).copied().unwrap_or(zero);
                        }
                    }
                    (None, _) => dst.fill(zero),
                }
            }
        }
    }
    Ok(())
}
