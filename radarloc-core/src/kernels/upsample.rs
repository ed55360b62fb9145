//! Nearest-neighbour ×2 upsample with requantization (a 256-entry table
//! per call: each input value has one output).

use super::params::{Dims, OffsetParams, PerTensorQuant};
use super::requant::{ChannelRequant, OutputRange};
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
    let q = ChannelRequant::new(params.input_offset, quant.pair(), 128);
    if q.is_short() {
        // Two entries a step in the short form (|x + offset| is small).
        let range = OutputRange::new(
            params.output_offset,
            params.activation.min,
            params.activation.max,
        );
        for (x, t) in (-64i32..).zip(table.as_chunks_mut::<2>().0) {
            *t = q.pair_as::<true>(2 * x, 2 * x + 1, &range);
        }
    } else {
        for (x, t) in (-128i32..).zip(table.iter_mut()) {
            *t = params.requantize(x + params.input_offset, quant.pair());
        }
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
            if second.len() == first.len() && first.len() == 2 * iw {
                // Both rows at once, four input values (16 outputs) a step.
                let (f8, _) = first.as_chunks_mut::<8>();
                let (s8, _) = second.as_chunks_mut::<8>();
                let (quads, _) = in_row.as_chunks::<4>();
                for ((f, s), &[a, b, c, d]) in f8.iter_mut().zip(s8.iter_mut()).zip(quads) {
                    // Each value twice: (a | b << 16)·0x101 is a a b b.
                    let twice = |x: i8, y: i8| {
                        (u32::from(lookup(x) as u8) | u32::from(lookup(y) as u8) << 16) * 0x101
                    };
                    let v = (u64::from(twice(c, d)) << 32 | u64::from(twice(a, b)))
                        .to_le_bytes()
                        .map(|b| b as i8);
                    *f = v;
                    *s = v;
                }
                let done = 4 * quads.len();
                for (k, &v) in in_row.iter().enumerate().skip(done) {
                    let t = lookup(v);
                    if let (Some(f), Some(s)) = (
                        first.get_mut(2 * k..2 * k + 2),
                        second.get_mut(2 * k..2 * k + 2),
                    ) {
                        f.copy_from_slice(&[t, t]);
                        s.copy_from_slice(&[t, t]);
                    }
                }
                continue;
            }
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
