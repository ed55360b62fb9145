//! Pooling: max (padding ignored), average (rounded half away from zero)
//! and global average. Pools keep their input's quantization.

use super::params::{Dims, Window};
use super::requant::{clamp_s8, rounded_mean};
use crate::error::Error;

fn check(
    input: &[i8],
    in_dims: Dims,
    window: Window,
    out: &[i8],
    out_dims: Dims,
) -> Result<(), Error> {
    if window.k == 0
        || window.stride == 0
        || window.pad >= window.k
        || in_dims.c != out_dims.c
        || input.len() != in_dims.elems()
        || out.len() != out_dims.elems()
        || window.out_size(in_dims.h) != out_dims.h
        || window.out_size(in_dims.w) != out_dims.w
    {
        return Err(Error::OperandShape);
    }
    Ok(())
}

/// Visits every output pixel with the input rows and column span of its
/// window (padding excluded): `f(rows, lo, hi)` → output value.
fn pool_s8(
    input: &[i8],
    in_dims: Dims,
    window: Window,
    out: &mut [i8],
    out_dims: Dims,
    f: impl Fn(&mut dyn Iterator<Item = &[i8]>, usize) -> i8,
) -> Result<(), Error> {
    check(input, in_dims, window, out, out_dims)?;
    let (iw, ow) = (in_dims.w, out_dims.w);
    if in_dims.plane() == 0 || out_dims.plane() == 0 {
        return Ok(());
    }
    for (plane, out_plane) in input
        .chunks_exact(in_dims.plane().max(1))
        .zip(out.chunks_exact_mut(out_dims.plane().max(1)))
    {
        for (oy, out_row) in out_plane.chunks_exact_mut(ow.max(1)).enumerate() {
            let (y0, y1) = window.span(oy, in_dims.h);
            for (ox, o) in out_row.iter_mut().enumerate() {
                let (x0, x1) = window.span(ox, iw);
                let count = y1.saturating_sub(y0) * x1.saturating_sub(x0);
                let mut rows = (y0..y1).filter_map(|y| plane.get(y * iw + x0..y * iw + x1.max(x0)));
                *o = f(&mut rows, count);
            }
        }
    }
    Ok(())
}

/// Max pool over `window` (padding cells are ignored, as in TFLite).
pub fn max_pool_s8(
    input: &[i8],
    in_dims: Dims,
    window: Window,
    out: &mut [i8],
    out_dims: Dims,
) -> Result<(), Error> {
    pool_s8(input, in_dims, window, out, out_dims, |rows, _| {
        rows.flat_map(|r| r.iter().copied()).fold(i8::MIN, i8::max)
    })
}

/// Average pool over `window`: the sum over the cells inside the input
/// divided by their count, rounded half away from zero.
pub fn avgpool_s8(
    input: &[i8],
    in_dims: Dims,
    window: Window,
    out: &mut [i8],
    out_dims: Dims,
) -> Result<(), Error> {
    pool_s8(input, in_dims, window, out, out_dims, |rows, count| {
        let sum = rows
            .flat_map(|r| r.iter())
            .fold(0i32, |s, &v| s.wrapping_add(i32::from(v)));
        clamp_s8(rounded_mean(sum, count as i32), -128, 127)
    })
}

/// Global average pool: one value per channel, the rounded mean of its plane.
pub fn global_avgpool_s8(input: &[i8], in_dims: Dims, out: &mut [i8]) -> Result<(), Error> {
    let plane = in_dims.plane();
    if input.len() != in_dims.elems() || out.len() != in_dims.c || plane == 0 {
        return Err(Error::OperandShape);
    }
    for (o, channel) in out.iter_mut().zip(input.chunks_exact(plane.max(1))) {
        let sum = channel
            .iter()
            .fold(0i32, |s, &v| s.wrapping_add(i32::from(v)));
        *o = clamp_s8(rounded_mean(sum, plane as i32), -128, 127);
    }
    Ok(())
}
