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

/// Widest input row a pool takes (the widest Cartesian grid).
const MAX_ROW: usize = crate::MAX_GRID_WIDTH as usize;

/// How a pool folds cells: the empty value, a cell into a column
/// accumulator, two accumulators together, the result of `count` cells.
/// A trait, not function pointers: each pool's loops are compiled with its
/// operations inlined (through pointers they were calls, ~130 instructions
/// an output on the M4).
trait Fold {
    type Acc: Copy;
    const SEED: Self::Acc;
    fn add(acc: Self::Acc, v: i8) -> Self::Acc;
    fn merge(a: Self::Acc, b: Self::Acc) -> Self::Acc;
    fn finish(acc: Self::Acc, count: usize) -> i8;
    /// Folds a whole input row into the column accumulator.
    #[inline(always)]
    fn add_row(column: &mut [Self::Acc], row: &[i8]) {
        for (c, &v) in column.iter_mut().zip(row) {
            *c = Self::add(*c, v);
        }
    }
}

/// Max pool cells.
struct Max;

impl Fold for Max {
    type Acc = i8;
    const SEED: i8 = i8::MIN;
    #[inline(always)]
    fn add(acc: i8, v: i8) -> i8 {
        acc.max(v)
    }
    #[inline(always)]
    fn merge(a: i8, b: i8) -> i8 {
        a.max(b)
    }
    #[inline(always)]
    fn finish(acc: i8, _: usize) -> i8 {
        acc
    }
    /// With the `dsp` feature, four lanes a step (SSUB8/SEL).
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    #[inline(always)]
    fn add_row(column: &mut [i8], row: &[i8]) {
        use super::dsp::{max_s8x4, word};
        let (quads, tail) = column.as_chunks_mut::<4>();
        let (row_quads, row_tail) = row.as_chunks::<4>();
        for (c, r) in quads.iter_mut().zip(row_quads) {
            *c = max_s8x4(word(c), word(r)).to_le_bytes().map(|b| b as i8);
        }
        for (c, &v) in tail.iter_mut().zip(row_tail) {
            *c = (*c).max(v);
        }
    }
}

/// Average pool cells, summed in i16 (a window of up to 15 × 15 cells of
/// ±128 fits).
struct Sum16;

impl Fold for Sum16 {
    type Acc = i16;
    const SEED: i16 = 0;
    #[inline(always)]
    fn add(acc: i16, v: i8) -> i16 {
        acc.wrapping_add(i16::from(v))
    }
    #[inline(always)]
    fn merge(a: i16, b: i16) -> i16 {
        a.wrapping_add(b)
    }
    #[inline(always)]
    fn finish(acc: i16, count: usize) -> i8 {
        mean(i32::from(acc), count)
    }
}

/// Average pool cells of larger windows, summed in i32.
struct Sum32;

impl Fold for Sum32 {
    type Acc = i32;
    const SEED: i32 = 0;
    #[inline(always)]
    fn add(acc: i32, v: i8) -> i32 {
        acc.wrapping_add(i32::from(v))
    }
    #[inline(always)]
    fn merge(a: i32, b: i32) -> i32 {
        a.wrapping_add(b)
    }
    #[inline(always)]
    fn finish(acc: i32, count: usize) -> i8 {
        mean(acc, count)
    }
}

/// The rounded mean of `count` cells summing to `sum`.
#[inline(always)]
fn mean(sum: i32, count: usize) -> i8 {
    clamp_s8(rounded_mean(sum, count as i32), -128, 127)
}

/// A pool as two passes per output row, as CMSIS-NN's `arm_max_pool_s8`
/// does: the window's input rows are folded into one column accumulator
/// (`add`, a tight loop over whole rows: no per-tap bounds), then each
/// output takes its columns' span of it (`merge`, `finish` with the cell
/// count). Max and sum are order-free, so the bits are the plain loop's.
fn pool_s8<F: Fold>(
    input: &[i8],
    in_dims: Dims,
    window: Window,
    out: &mut [i8],
    out_dims: Dims,
) -> Result<(), Error> {
    check(input, in_dims, window, out, out_dims)?;
    let (iw, ow) = (in_dims.w, out_dims.w);
    if in_dims.plane() == 0 || out_dims.plane() == 0 {
        return Ok(());
    }
    let mut column = [F::SEED; MAX_ROW];
    let column = column.get_mut(..iw).ok_or(Error::OperandShape)?;
    // `max(1)`: the sizes are non-zero (checked above), but a zero chunk
    // size would be a panic path the no-panic link check finds.
    for (plane, out_plane) in input
        .chunks_exact(in_dims.plane().max(1))
        .zip(out.chunks_exact_mut(out_dims.plane().max(1)))
    {
        for (oy, out_row) in out_plane.chunks_exact_mut(ow.max(1)).enumerate() {
            let (y0, y1) = window.span(oy, in_dims.h);
            let mut rows = plane.chunks_exact(iw.max(1)).take(y1).skip(y0);
            // The first row initializes the column (no separate fill).
            if let Some(first) = rows.next() {
                for (c, &v) in column.iter_mut().zip(first) {
                    *c = F::add(F::SEED, v);
                }
            }
            for row in rows {
                F::add_row(column, row);
            }
            let rows = y1.saturating_sub(y0);
            // Non-overlapping windows inside the row (2 × 2 / 2: the
            // attention and transition pools): one chunk per output.
            if window.pad == 0 && window.stride == window.k && ow * window.k <= iw {
                if window.k == 2 && rows == 2 {
                    // 2 × 2 / 2: pairs, and a count of 4 the optimizer
                    // divides by with shifts.
                    for (o, &[a, b]) in out_row.iter_mut().zip(column.as_chunks::<2>().0) {
                        *o = F::finish(F::merge(a, b), 4);
                    }
                    continue;
                }
                for (o, cells) in out_row.iter_mut().zip(column.chunks_exact(window.k.max(1))) {
                    let acc = cells.iter().fold(F::SEED, |a, &c| F::merge(a, c));
                    *o = F::finish(acc, rows * window.k);
                }
                continue;
            }
            for (ox, o) in out_row.iter_mut().enumerate() {
                let (x0, x1) = window.span(ox, iw);
                let cells = column.get(x0..x1).unwrap_or(&[]);
                // A whole 3-wide window (all but the edges of the stem's
                // 3 × 3 pool): three cells in registers, no loop.
                let acc = match cells.first_chunk::<3>() {
                    Some(&[a, b, c]) if cells.len() == 3 => F::merge(F::merge(a, b), c),
                    _ => cells.iter().fold(F::SEED, |a, &c| F::merge(a, c)),
                };
                *o = F::finish(acc, rows * cells.len());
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
    pool_s8::<Max>(input, in_dims, window, out, out_dims)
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
    if window.k <= 15 {
        pool_s8::<Sum16>(input, in_dims, window, out, out_dims)
    } else {
        pool_s8::<Sum32>(input, in_dims, window, out, out_dims)
    }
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
