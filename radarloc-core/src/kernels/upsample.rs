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
    // `v as u8 ^ 0x80` is `v + 128`: below 256, so the check folds away.
    let lookup = |v: i8| table.get(usize::from(v as u8 ^ 0x80)).copied().unwrap_or(0);
    let (iw, ow) = (in_dims.w, out_dims.w);
    for (x, y) in input
        .chunks_exact(ip.max(1))
        .zip(out.chunks_exact_mut(op.max(1)))
    {
        // Output rows 2i and 2i + 1 both repeat input row i: the first is
        // written from the table (each value twice, one halfword store),
        // the second copied from it.
        // `saturating_mul`: a wrapped product could be 0, a panic path.
        for (iy, rows) in y.chunks_mut(ow.max(1).saturating_mul(2)).enumerate() {
            let Some(in_row) = x.get(iy * iw..iy * iw + iw) else {
                return Err(Error::OperandShape);
            };
            let (first, second) = rows.split_at_mut(ow.min(rows.len()));
            let (pairs, odd) = first.as_chunks_mut::<2>();
            for (pair, &v) in pairs.iter_mut().zip(in_row) {
                let t = lookup(v);
                *pair = [t, t];
            }
            if let (Some(o), Some(&v)) = (odd.first_mut(), in_row.get(pairs.len())) {
                *o = lookup(v);
            }
            if let Some(src) = first.get(..second.len()) {
                second.copy_from_slice(src);
            }
        }
    }
    Ok(())
}
