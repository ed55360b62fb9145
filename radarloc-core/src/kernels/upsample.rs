//! Nearest-neighbour ×2 upsample with requantization (a 256-entry table
//! per call: each input value has one output).

use super::params::{Dims, OffsetParams, PerTensorQuant};
use crate::error::Error;

/// Nearest-neighbour upsample of every plane onto `out_dims` (at most twice
/// the input size), requantized into the output's group:
/// `y = clamp(MBQM(x + input_offset) + output_offset)`.
pub fn upsample2x_s8(
    input: &[i8],
    in_dims: Dims,
    params: OffsetParams,
    quant: PerTensorQuant,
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
        *t = params.requantize(q + params.input_offset, quant.pair());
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
