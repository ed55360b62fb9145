//! Binary elementwise kernels (CMSIS-NN's `arm_elementwise_{mul,add}_s8`):
//! the attention mask × image, the ResNet shortcut sum.

use super::params::{OffsetParams, PerChannelQuant, PerTensorQuant};
use super::requant::{multiply_by_quantized_multiplier, ChannelRequant, OutputRange};
use crate::blob::format::ADD_LEFT_SHIFT;
use crate::error::Error;

/// Elementwise product (TFLite `MUL`):
/// `y = clamp(MBQM((a + input_offset)(b + b_offset)) + output_offset)`.
pub fn elementwise_mul_s8(
    a: &[i8],
    b: &[i8],
    b_offset: i32,
    params: OffsetParams,
    quant: PerTensorQuant,
    out: &mut [i8],
) -> Result<(), Error> {
    if a.len() != out.len() || b.len() != out.len() {
        return Err(Error::OperandShape);
    }
    let (a_off, b_off) = (params.input_offset, b_offset);
    let product = |x: i8, y: i8| (i32::from(x) + a_off).wrapping_mul(i32::from(y) + b_off);
    // |(x + a_off)(y + b_off)| ≤ 256² for offsets in the validated range:
    // one decoded requantization, short form when the bound allows it.
    let bound = ((a_off.unsigned_abs() + 128) * (b_off.unsigned_abs() + 128)).min(u32::MAX >> 1);
    let q = ChannelRequant::new(0, quant.pair(), bound);
    if !q.is_short() || a_off.unsigned_abs() > 256 || b_off.unsigned_abs() > 256 {
        for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
            *o = params.requantize(product(x, y), quant.pair());
        }
        return Ok(());
    }
    let range = OutputRange::new(
        params.output_offset,
        params.activation.min,
        params.activation.max,
    );
    let (outs, out_tail) = out.as_chunks_mut::<2>();
    let (xs, x_tail) = a.as_chunks::<2>();
    let (ys, y_tail) = b.as_chunks::<2>();
    for ((o, &[x0, x1]), &[y0, y1]) in outs.iter_mut().zip(xs).zip(ys) {
        *o = q.pair_as::<true>(product(x0, y0), product(x1, y1), &range);
    }
    for ((o, &x), &y) in out_tail.iter_mut().zip(x_tail).zip(y_tail) {
        *o = q.pair_as::<true>(product(x, y), 0, &range)[0];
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
