//! Binary elementwise kernels (CMSIS-NN's `arm_elementwise_{mul,add}_s8`):
//! the attention mask × image, the ResNet shortcut sum.

use super::params::{OffsetParams, PerChannelQuant, PerTensorQuant};
use super::requant::multiply_by_quantized_multiplier;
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
    for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
        let acc = (i32::from(x) + params.input_offset) * (i32::from(y) + b_offset);
        *o = params.requantize(acc, quant.pair());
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
