//! Mean of equal channel groups (UNet++'s mean of its decoder outputs).

use super::params::{OffsetParams, PerTensorQuant};
use crate::error::Error;

/// Mean of `groups` equal consecutive channel groups:
/// `y = clamp(MBQM(Σ_g (x_g + input_offset)) + output_offset)`; `out` is one group.
pub fn mean_s8(
    input: &[i8],
    groups: usize,
    params: OffsetParams,
    quant: PerTensorQuant,
    out: &mut [i8],
) -> Result<(), Error> {
    let n = out.len();
    if groups == 0 || input.len() != groups * n {
        return Err(Error::OperandShape);
    }
    for (i, y) in out.iter_mut().enumerate() {
        let acc = input.iter().skip(i).step_by(n.max(1)).fold(0i32, |a, &v| {
            a.wrapping_add(i32::from(v) + params.input_offset)
        });
        *y = params.requantize(acc, quant.pair());
    }
    Ok(())
}
