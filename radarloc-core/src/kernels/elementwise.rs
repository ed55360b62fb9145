//! Elementwise and per-channel kernels: quantize, affine (BatchNorm),
//! ×2 nearest upsample, mean of groups, sigmoid table, mul, add.

use super::params::{Dims, LeI32s, OffsetParams, PerChannelQuant};
use super::requant::{multiply_by_quantized_multiplier, requantize};
use crate::blob::format::ADD_LEFT_SHIFT;
use crate::error::Error;

/// u8 image → int8 input tensor: `q = pixel − 128` (scale 1/255).
pub fn quantize_u8(image: &[u8], out: &mut [i8]) -> Result<(), Error> {
    if image.len() != out.len() {
        return Err(Error::OperandShape);
    }
    for (o, &p) in out.iter_mut().zip(image) {
        *o = (p ^ 0x80) as i8;
    }
    Ok(())
}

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

/// Nearest-neighbour upsample of every plane onto `out_dims` (at most twice
/// the input size), requantized: `y = clamp(MBQM(x + input_offset) + output_offset)`.
pub fn upsample2x_s8(
    input: &[i8],
    in_dims: Dims,
    input_offset: i32,
    (m, s): (i32, i32),
    output_offset: i32,
    out: &mut [i8],
    out_dims: Dims,
) -> Result<(), Error> {
    let (ip, op) = (in_dims.plane(), out_dims.plane());
    if input.len() != in_dims.elems()
        || out.len() != out_dims.elems()
        || in_dims.c != out_dims.c
        || out_dims.h > 2 * in_dims.h
        || out_dims.w > 2 * in_dims.w
        || ip == 0
        || op == 0
    {
        return Err(Error::OperandShape);
    }
    // The 256 possible results, computed once.
    let mut table = [0i8; 256];
    for (q, t) in (-128i32..).zip(table.iter_mut()) {
        *t = requantize(q + input_offset, m, s, output_offset, -128, 127);
    }
    let lookup = |v: i8| {
        table
            .get((i32::from(v) + 128) as usize)
            .copied()
            .unwrap_or(0)
    };
    for (x, y) in input
        .chunks_exact(ip.max(1))
        .zip(out.chunks_exact_mut(op.max(1)))
    {
        for (oy, out_row) in y.chunks_exact_mut(out_dims.w.max(1)).enumerate() {
            let row = (oy / 2) * in_dims.w;
            let Some(in_row) = x.get(row..row + in_dims.w) else {
                return Err(Error::OperandShape);
            };
            for (pair, &v) in out_row.chunks_mut(2).zip(in_row) {
                pair.fill(lookup(v));
            }
        }
    }
    Ok(())
}

/// Mean of `groups` equal consecutive channel groups:
/// `y = clamp(MBQM(Σ_g (x_g + input_offset)) + output_offset)`; `out` is one group.
pub fn mean_s8(
    input: &[i8],
    groups: usize,
    input_offset: i32,
    (m, s): (i32, i32),
    output_offset: i32,
    out: &mut [i8],
) -> Result<(), Error> {
    let n = out.len();
    if groups == 0 || input.len() != groups * n {
        return Err(Error::OperandShape);
    }
    for (i, y) in out.iter_mut().enumerate() {
        let acc = input
            .iter()
            .skip(i)
            .step_by(n.max(1))
            .fold(0i32, |a, &v| a.wrapping_add(i32::from(v) + input_offset));
        *y = requantize(acc, m, s, output_offset, -128, 127);
    }
    Ok(())
}

/// Table lookup: `y = table[x + 128]` (the blob's 256-entry sigmoid).
pub fn sigmoid_s8(input: &[i8], table: &[i8], out: &mut [i8]) -> Result<(), Error> {
    let table: &[i8; 256] = table.try_into().map_err(|_| Error::OperandShape)?;
    if input.len() != out.len() {
        return Err(Error::OperandShape);
    }
    for (o, &v) in out.iter_mut().zip(input) {
        *o = table
            .get(usize::from((v as u8) ^ 0x80))
            .copied()
            .unwrap_or(0);
    }
    Ok(())
}

/// Elementwise product: `y = clamp(MBQM((a + a_offset)(b + b_offset)) + output_offset)`.
pub fn elementwise_mul_s8(
    a: &[i8],
    a_offset: i32,
    b: &[i8],
    b_offset: i32,
    (m, s): (i32, i32),
    output_offset: i32,
    out: &mut [i8],
) -> Result<(), Error> {
    if a.len() != out.len() || b.len() != out.len() {
        return Err(Error::OperandShape);
    }
    for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
        let acc = (i32::from(x) + a_offset) * (i32::from(y) + b_offset);
        *o = requantize(acc, m, s, output_offset, -128, 127);
    }
    Ok(())
}

/// TFLite `ADD`: both inputs shifted left by 2²⁰, rescaled to a common
/// scale (`quant` entries 0 and 1), summed and requantized (entry 2).
/// `params.input_offset` applies to `a`.
pub fn elementwise_add_s8(
    a: &[i8],
    b: &[i8],
    b_offset: i32,
    params: OffsetParams,
    quant: PerChannelQuant<'_>,
    out: &mut [i8],
) -> Result<(), Error> {
    let a_offset = params.input_offset;
    let (Some((m1, s1)), Some((m2, s2)), Some((m3, s3))) =
        (quant.get(0), quant.get(1), quant.get(2))
    else {
        return Err(Error::OperandShape);
    };
    if a.len() != out.len() || b.len() != out.len() {
        return Err(Error::OperandShape);
    }
    for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
        let x =
            multiply_by_quantized_multiplier((i32::from(x) + a_offset) << ADD_LEFT_SHIFT, m1, s1);
        let y =
            multiply_by_quantized_multiplier((i32::from(y) + b_offset) << ADD_LEFT_SHIFT, m2, s2);
        *o = params.requantize(x.wrapping_add(y), (m3, s3));
    }
    Ok(())
}
