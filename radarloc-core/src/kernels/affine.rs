//! Per-channel affine (a folded BatchNorm, DenseNet's pre-activation),
//! CMSIS-NN's depthwise 1×1 in effect.

use super::params::{Dims, LeI32s, OffsetParams, PerChannelQuant};
use super::requant::{ChannelRequant, OutputRange};
use crate::error::Error;

/// Per-channel affine (folded BatchNorm) + optional ReLU:
/// `y = clamp(MBQM(bias[c] + w[c]·(x + input_offset), m[c], s[c]) + output_offset)`.
pub fn affine_s8(
    input: &[i8],
    dims: Dims,
    params: OffsetParams,
    weights: &[i8],
    bias: LeI32s<'_>,
    quant: PerChannelQuant<'_>,
    out: &mut [i8],
) -> Result<(), Error> {
    let plane = dims.plane();
    if input.len() != dims.elems()
        || out.len() != dims.elems()
        || weights.len() != dims.c
        || bias.len() != dims.c
        || quant.len() != dims.c
        || plane == 0
    {
        return Err(Error::OperandShape);
    }
    let range = OutputRange::new(
        params.output_offset,
        params.activation.min,
        params.activation.max,
    );
    for (c, ((x, y), &w8)) in input
        .chunks_exact(plane)
        .zip(out.chunks_exact_mut(plane))
        .zip(weights)
        .enumerate()
    {
        let b = bias.get(c).ok_or(Error::OperandShape)?;
        let mq = quant.get(c).ok_or(Error::OperandShape)?;
        let w = i32::from(w8);
        // `b + w·(v + off)` as base `b + w·off` plus `w·v`, |w·v| ≤ 2¹⁴.
        let q = ChannelRequant::new(
            b.wrapping_add(w.wrapping_mul(params.input_offset)),
            mq,
            1 << 14,
        );
        if q.is_short() {
            // With `dsp`, the assembly loop takes what it can (four at a
            // time, the offset folded), the portable pairs the rest.
            let done = q.requantize_scaled(&range, w8, x, y);
            let (x, y) = (
                x.get(done..).unwrap_or_default(),
                y.get_mut(done..).unwrap_or_default(),
            );
            channel::<true>(&q, w, x, y, &range);
        } else {
            channel::<false>(&q, w, x, y, &range);
        }
    }
    Ok(())
}

/// One channel's plane, two outputs at a time, in the form `SHORT` chooses
/// ([`ChannelRequant::pair_as`]).
#[inline(always)]
fn channel<const SHORT: bool>(
    q: &ChannelRequant,
    w: i32,
    x: &[i8],
    y: &mut [i8],
    range: &OutputRange,
) {
    let (xs, xt) = x.as_chunks::<2>();
    let (ys, yt) = y.as_chunks_mut::<2>();
    for (o, &[a, b]) in ys.iter_mut().zip(xs) {
        *o = q.pair_as::<SHORT>(w * i32::from(a), w * i32::from(b), range);
    }
    for (o, &a) in yt.iter_mut().zip(xt) {
        let [v, _] = q.pair_as::<SHORT>(w * i32::from(a), 0, range);
        *o = v;
    }
}
