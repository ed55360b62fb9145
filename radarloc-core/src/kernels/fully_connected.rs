//! Fully connected layers: int8 → int8 with per-output requantization, and
//! the last layer of a head, int8 → f32 (`acc · dequant[o]`).

use super::params::{LeF32s, LeI32s, OffsetParams, PerChannelQuant};
use crate::error::Error;

/// The wrapping int32 accumulator of output `o`.
#[inline(always)]
fn dot(input: &[i8], input_offset: i32, weights: &[i8], bias: i32) -> i32 {
    input.iter().zip(weights).fold(bias, |acc, (&x, &w)| {
        acc.wrapping_add(i32::from(w) * (i32::from(x) + input_offset))
    })
}

/// Visits every output with its accumulator after checking the operands.
fn for_each_output<T>(
    input: &[i8],
    input_offset: i32,
    filter: &[i8],
    bias: LeI32s<'_>,
    out: &mut [T],
    extra_len: usize,
    mut f: impl FnMut(usize, i32) -> Result<T, Error>,
) -> Result<(), Error> {
    if filter.len() != out.len() * input.len()
        || bias.len() != out.len()
        || extra_len != out.len()
        || input.is_empty()
    {
        return Err(Error::OperandShape);
    }
    for (o, (y, w)) in out
        .iter_mut()
        .zip(filter.chunks_exact(input.len().max(1)))
        .enumerate()
    {
        let b = bias.get(o).ok_or(Error::OperandShape)?;
        *y = f(o, dot(input, input_offset, w, b))?;
    }
    Ok(())
}

/// `out[o] = clamp(MBQM(bias[o] + Σ w[o][i]·(x[i] + input_offset)) + output_offset)`;
/// `filter` is `[out][in]`.
pub fn fully_connected_s8(
    input: &[i8],
    params: OffsetParams,
    filter: &[i8],
    bias: LeI32s<'_>,
    quant: PerChannelQuant<'_>,
    out: &mut [i8],
) -> Result<(), Error> {
    for_each_output(
        input,
        params.input_offset,
        filter,
        bias,
        out,
        quant.len(),
        |o, acc| Ok(params.requantize(acc, quant.get(o).ok_or(Error::OperandShape)?)),
    )
}

/// The last layer: `out[o] = (bias[o] + Σ w·(x + input_offset)) as f32 · dequant[o]`.
pub fn fully_connected_f32_out(
    input: &[i8],
    input_offset: i32,
    filter: &[i8],
    bias: LeI32s<'_>,
    dequant: LeF32s<'_>,
    out: &mut [f32],
) -> Result<(), Error> {
    for_each_output(
        input,
        input_offset,
        filter,
        bias,
        out,
        dequant.len(),
        |o, acc| Ok(acc as f32 * dequant.get(o).ok_or(Error::OperandShape)?),
    )
}
