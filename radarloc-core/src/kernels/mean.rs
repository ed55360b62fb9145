//! Mean of equal channel groups (UNet++'s mean of its decoder outputs).

use super::params::{OffsetParams, PerTensorQuant};
use super::requant::{ChannelRequant, OutputRange};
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
    // Σ_g (x_g + off) = Σ_g x_g + groups·off.
    let base = (groups as i32).wrapping_mul(params.input_offset);
    let mut parts = input.chunks_exact(n.max(1));
    if let (3, Some(a), Some(b), Some(c)) = (groups, parts.next(), parts.next(), parts.next()) {
        // UNet++'s mean of its three decoder outputs: three slices in step
        // (the strided loop of the general case was ~85 instructions an
        // output on the M4).
        let q = ChannelRequant::new(base, quant.pair(), 3 * 128);
        if q.is_short() {
            let range = OutputRange::new(
                params.output_offset,
                params.activation.min,
                params.activation.max,
            );
            let sum = |x: i8, y: i8, z: i8| i32::from(x) + i32::from(y) + i32::from(z);
            let (ys, y_tail) = out.as_chunks_mut::<2>();
            let ((a2, at), (b2, bt), (c2, ct)) =
                (a.as_chunks::<2>(), b.as_chunks::<2>(), c.as_chunks::<2>());
            for (y, ((&[a0, a1], &[b0, b1]), &[c0, c1])) in
                ys.iter_mut().zip(a2.iter().zip(b2).zip(c2))
            {
                *y = q.pair_as::<true>(sum(a0, b0, c0), sum(a1, b1, c1), &range);
            }
            for (y, ((&a, &b), &c)) in y_tail.iter_mut().zip(at.iter().zip(bt).zip(ct)) {
                *y = q.pair_as::<true>(i32::from(a) + i32::from(b) + i32::from(c), 0, &range)[0];
            }
            return Ok(());
        }
        for (y, ((&a, &b), &c)) in out.iter_mut().zip(a.iter().zip(b).zip(c)) {
            let acc = base.wrapping_add(i32::from(a) + i32::from(b) + i32::from(c));
            *y = params.requantize(acc, quant.pair());
        }
        return Ok(());
    }
    for (i, y) in out.iter_mut().enumerate() {
        let acc = input
            .iter()
            .skip(i)
            .step_by(n.max(1))
            .fold(base, |a, &v| a.wrapping_add(i32::from(v)));
        *y = params.requantize(acc, quant.pair());
    }
    Ok(())
}
