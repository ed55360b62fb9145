//! Fully connected layers: int8 → int8 with per-output requantization, and
//! the last layer of a head, int8 → f32 (`acc · dequant[o]`).

use super::params::{Activation, LeF32s, LeI32s, PerChannelQuant};
use super::requant::requantize;
use crate::error::Error;

/// The wrapping int32 accumulator of output `o`.
#[inline(always)]
fn dot(input: &[i8], input_offset: i32, weights: &[i8], bias: i32) -> i32 {
    input.iter().zip(weights).fold(bias, |acc, (&x, &w)| {
        acc.wrapping_add(i32::from(w) * (i32::from(x) + input_offset))
    })
}

fn check(input: &[i8], filter: &[i8], bias: LeI32s<'_>, outputs: usize) -> Result<(), Error> {
    if filter.len() != outputs * input.len() || bias.len() != outputs || input.is_empty() {
        return Err(Error::OperandShape);
    }
    Ok(())
}

/// `out[o] = clamp(MBQM(bias[o] + Σ w[o][i]·(x[i] + input_offset)) + output_offset)`;
/// `filter` is `[out][in]`.
#[allow(clippy::too_many_arguments)]
pub fn fully_connected_s8(
    input: &[i8],
    input_offset: i32,
    filter: &[i8],
    bias: LeI32s<'_>,
    quant: PerChannelQuant<'_>,
    output_offset: i32,
    act: Activation,
    out: &mut [i8],
) -> Result<(), Error> {
    check(input, filter, bias, out.len())?;
    if quant.len() != out.len() {
        return Err(Error::OperandShape);
    }
    for (o, (y, w)) in out
        .iter_mut()
        .zip(filter.chunks_exact(input.len()))
        .enumerate()
    {
        let b = bias.get(o).ok_or(Error::OperandShape)?;
        let (m, s) = quant.get(o).ok_or(Error::OperandShape)?;
        *y = requantize(
            dot(input, input_offset, w, b),
            m,
            s,
            output_offset,
            act.min,
            act.max,
        );
    }
    Ok(())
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
    check(input, filter, bias, out.len())?;
    if dequant.len() != out.len() {
        return Err(Error::OperandShape);
    }
    for (o, (y, w)) in out
        .iter_mut()
        .zip(filter.chunks_exact(input.len()))
        .enumerate()
    {
        let b = bias.get(o).ok_or(Error::OperandShape)?;
        let d = dequant.get(o).ok_or(Error::OperandShape)?;
        *y = dot(input, input_offset, w, b) as f32 * d;
    }
    Ok(())
}
