//! `convolve_s8`: 2-D convolution over the channel concatenation of up to
//! two CHW inputs, per-channel requantization.
//!
//! Four schedules compute the same bits (wrapping sums in any order, see
//! the [kernels](super) docs); [`convolve_s8`] validates the operands once
//! and picks one:
//!
//! - [`interleaved`] (with the `dsp` feature on Arm) takes the 1 × 1 and
//!   the 3 × 3 / stride 1 / padding 1 layers whose input channels come in
//!   quads (every convolution of MICRO but its first node and its 7 × 7
//!   stem): the input staged once as sign-extended halfword pairs that
//!   `SMLAD` takes as they are, blocks of one output channel at four
//!   pixels.
//! - [`direct`] takes the 3 × 3 / stride 1 / padding 1 layers (every 3 × 3
//!   of MICRO but its 1-channel first node): per output row a padded strip
//!   of the three input rows, and 2 × 2 blocks (two channels, two pixels)
//!   whose taps are word loads from the strip: no per-pixel gather.
//! - [`im2col`] gathers the patches of two output pixels into two columns
//!   and takes 2 × 2 blocks of dot products with register accumulators, as
//!   CMSIS-NN's `arm_nn_mat_mult_kernel_s8_s16` lays them out. Used where
//!   a patch fits its columns (`cin·k² ≤` [`im2col::MAX_TAPS`]) and the
//!   layer is large enough for the gathering to pay ([`im2col::MIN_COUT`],
//!   [`im2col::MIN_TAPS`]): MICRO's 1 × 1 convolutions and its 7 × 7 stem.
//! - [`tiled`] accumulates blocks of output pixels in memory, one tap at a
//!   time over contiguous input. No size limit.
//!
//! Each runs in a stack frame of its own (not inlined here), so the
//! deepest is the largest of them, not their sum.
//!
//! Padding taps contribute nothing, as the reference defines. Control flow
//! depends on the shapes only, never on the data.

mod direct;
mod dot;
mod filter_sum;
mod helium;
mod im2col;
mod interleaved;
mod outputs;
mod tiled;

use super::params::{Dims, LeI32s, OffsetParams, PerChannelQuant, Window};
use crate::error::Error;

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

/// A convolution's operands, once [`Conv::checked`] has checked them
/// against each other: what both schedules read.
struct Conv<'a, 'b> {
    input: &'b ConvInput<'a>,
    params: OffsetParams,
    window: Window,
    filter: &'b [i8],
    bias: LeI32s<'b>,
    quant: PerChannelQuant<'b>,
    /// Filter taps per output channel: `cin·k·k` (set by `checked`).
    taps: usize,
    /// Output dims.
    out: Dims,
}

impl<'b> Conv<'_, 'b> {
    /// `self` with `taps` set, if the operands agree with each other and
    /// with an output of `out_len` elements.
    fn checked(mut self, out_len: usize) -> Result<Self, Error> {
        let cin = self.input.channels().ok_or(Error::OperandShape)?;
        let Window { k, stride, pad } = self.window;
        let out = self.out;
        self.taps = cin * k * k;
        if k == 0
            || stride == 0
            || pad >= k
            || self.window.out_size(self.input.h) != out.h
            || self.window.out_size(self.input.w) != out.w
            || self.filter.len() != out.c * self.taps
            || self.bias.len() != out.c
            || self.quant.len() != out.c
            || out_len != out.elems()
        {
            return Err(Error::OperandShape);
        }
        Ok(self)
    }

    /// The input value that contributes nothing, the zero point, if it is
    /// an `i8`: what the direct and im2col schedules pad with once the
    /// input offset is folded out ([`Conv::folded_bias`]).
    fn pad_value(&self) -> Option<i8> {
        i8::try_from(self.params.input_offset.checked_neg()?).ok()
    }

    /// Output channel `co`'s accumulator base with the input offset folded
    /// out, as CMSIS-NN does: `Σ w·(x + off) = Σ w·x + off·Σ w`, so the base
    /// is `bias + off·Σ w` and a padding tap holding `x = −off` adds exactly
    /// nothing.
    fn folded_bias(&self, co: usize) -> Result<i32, Error> {
        let c = self.channel(co)?;
        let sum = filter_sum::filter_sum(c.filter);
        Ok(c.bias
            .wrapping_add(sum.wrapping_mul(self.params.input_offset)))
    }

    /// The largest `|Σ w·x|` over a patch of raw `i8` operands (padding
    /// taps hold an `i8` too): `taps·128²`, for
    /// [`super::requant::ChannelRequant::new`].
    fn sum_bound(&self) -> u32 {
        u32::try_from(self.taps).map_or(u32::MAX, |t| t.saturating_mul(1 << 14))
    }

    /// Output channel `co`'s operands.
    #[inline(always)]
    fn channel(&self, co: usize) -> Result<Channel<'b>, Error> {
        Ok(Channel {
            filter: self
                .filter
                .get(co * self.taps..(co + 1) * self.taps)
                .ok_or(Error::OperandShape)?,
            bias: self.bias.get(co).ok_or(Error::OperandShape)?,
            quant: self.quant.get(co).ok_or(Error::OperandShape)?,
        })
    }
}

/// One output channel's operands.
#[derive(Clone, Copy, Debug)]
struct Channel<'b> {
    /// `taps` weights in (ci, ky, kx) order.
    filter: &'b [i8],
    /// Bias.
    bias: i32,
    /// (multiplier, shift).
    quant: (i32, i32),
}

/// Which loop nest computes the convolution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Schedule {
    /// [`interleaved`] where it runs (with the `dsp` feature on Arm, and
    /// on x86-64),
    /// else [`direct`] where it runs, else [`im2col`] where it pays, else
    /// [`tiled`].
    Auto,
    /// [`helium`] wherever it can run, else as `Auto` (tests compare the
    /// schedules).
    #[cfg_attr(not(test), allow(dead_code))]
    Helium,
    /// [`interleaved`] wherever it can run, else as `Auto` (tests compare
    /// the schedules).
    #[cfg_attr(not(test), allow(dead_code))]
    Interleaved,
    /// [`direct`] wherever it can run, else [`im2col`] where it pays,
    /// else [`tiled`] (tests compare the schedules).
    #[cfg_attr(not(test), allow(dead_code))]
    Direct,
    /// [`im2col`] wherever it can run (tests compare the schedules).
    #[cfg_attr(not(test), allow(dead_code))]
    Im2col,
    /// Always [`tiled`].
    #[cfg_attr(not(test), allow(dead_code))]
    Tiled,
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
    convolve_s8_with(
        Schedule::Auto,
        input,
        params,
        window,
        filter,
        bias,
        quant,
        out,
        out_dims,
    )
}

/// [`convolve_s8`] with a chosen schedule.
#[allow(clippy::too_many_arguments)]
pub(crate) fn convolve_s8_with(
    schedule: Schedule,
    input: &ConvInput<'_>,
    params: OffsetParams,
    window: Window,
    filter: &[i8],
    bias: LeI32s<'_>,
    quant: PerChannelQuant<'_>,
    out: &mut [i8],
    out_dims: Dims,
) -> Result<(), Error> {
    let conv = Conv {
        input,
        params,
        window,
        filter,
        bias,
        quant,
        taps: 0,
        out: out_dims,
    }
    .checked(out.len())?;
    // Auto takes the interleaved schedule where `SMLAD` runs it, or
    // `PMADDWD` (SSE2, every x86-64 host): its portable form (the same
    // sums, for the tests and other targets) costs more than the direct
    // and im2col schedules without such instructions (the Cortex-M33
    // without DSP: 171 M instructions a MICRO scan against 99.5 M).
    // Auto takes the Helium schedule where MVE runs it (feature `mve` on
    // Arm: the Cortex-M55), ahead of the interleaved one.
    let helium = schedule == Schedule::Helium
        || (schedule == Schedule::Auto && cfg!(all(feature = "mve", target_arch = "arm")));
    if helium && helium::applies(&conv) {
        return helium::convolve(&conv, out);
    }
    let interleave = schedule == Schedule::Interleaved
        || (schedule == Schedule::Auto
            && cfg!(any(
                all(feature = "dsp", target_arch = "arm"),
                target_arch = "x86_64"
            )));
    if interleave && interleaved::applies(&conv) {
        return interleaved::convolve(&conv, out);
    }
    if matches!(
        schedule,
        Schedule::Auto | Schedule::Direct | Schedule::Interleaved | Schedule::Helium
    ) && direct::applies(&conv)
    {
        return direct::convolve(&conv, out);
    }
    let use_im2col = match schedule {
        Schedule::Auto | Schedule::Direct | Schedule::Interleaved | Schedule::Helium => {
            im2col::pays(&conv)
        }
        Schedule::Im2col => im2col::applies(&conv),
        Schedule::Tiled => false,
    };
    if use_im2col {
        im2col::convolve(&conv, out)
    } else {
        tiled::convolve(&conv, out)
    }
}
