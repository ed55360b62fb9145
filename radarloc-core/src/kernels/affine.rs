//! Per-channel affine (a folded BatchNorm, DenseNet's pre-activation),
//! CMSIS-NN's depthwise 1×1 in effect.

use super::params::{Dims, LeI32s, OffsetParams, PerChannelQuant};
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
    for (c, ((x, y), &w)) in input
        .chunks_exact(plane)
        .zip(out.chunks_exact_mut(plane))
        .zip(weights)
        .enumerate()
    {
        let b = bias.get(c).ok_or(Error::OperandShape)?;
        let mq = quant.get(c).ok_or(Error::OperandShape)?;
        let w = i32::from(w);
        for (o, &v) in y.iter_mut().zip(x) {
            let acc = b.wrapping_add(w * (i32::from(v) + params.input_offset));
            *o = params.requantize(acc, mq);
        }
    }
    Ok(())
}
