//! The Helium schedule: 1 × 1 and 3 × 3 (stride 1, padding 1)
//! convolutions as byte dot products, for the Cortex-M55's M-profile
//! vector extension (feature `mve`).
//!
//! MVE's `VMLADAVA.S8` adds the 16 products of two 16-byte vectors to a
//! scalar: 16 MACs an instruction on int8 as it lies, no widening. It needs
//! the reduction to be contiguous, and the activations are CHW (a pixel's
//! channels a plane apart), so the input is staged channel-last once:
//!
//! - 3 × 3: a ring of three padded input rows `[slot][position][channel]`
//!   (positions `−1 ..= w`, the zero point at both ends; input row `iy` in
//!   slot `(iy + 1) % 3`), so each output row stages one new row. Output
//!   pixel `x` meets, in kernel row `r`, the `3·cin` contiguous bytes at
//!   position `x − 1` of slot `(y + r) % 3`; the filter is reordered once
//!   per call from `[co][ci][ky][kx]` to `[co][ky][kx][ci]` on the stack,
//!   so its kernel row is contiguous too: three dot products per output.
//! - 1 × 1: `[pixel][channel]` for 32 pixels (16 where 32 do not fit); the
//!   filter rows are already contiguous: one dot product per output.
//!
//! A block is two output channels at two adjacent pixels: per 16 bytes
//! four vector loads and four `VMLADAVA`s, 64 MACs in 8 instructions, in a
//! tail-predicated low-overhead loop (`DLSTP`/`LETP`: the last, partial
//! vector only adds its active lanes), so any channel count runs. Portable
//! Rust computes the same sums from the same staging (the tests, other
//! targets).
//!
//! The offset is folded out as in the other schedules (`Σ w·x + off·Σ w`;
//! a padding cell holds `x = −off`, so it adds nothing). Control flow
//! depends on the shapes only.

#[cfg(all(feature = "mve", target_arch = "arm"))]
mod asm;
mod patches;

use super::outputs::{Outputs, MAX_COUT};
use super::Conv;
use crate::error::Error;

/// Staged input bytes: a 3 × 3 ring takes `3·(w + 2)·cin` (MICRO's
/// largest: 16 channels of 64 columns, 3 168), a 1 × 1 chunk `32·cin` or
/// `16·cin` (148 channels: 2 368). 4.7 KiB of stack.
pub(super) const STAGE_BYTES: usize = 4800;

/// Reordered 3 × 3 filter bytes (`cout · cin · 9`; MICRO's largest, 12 ×
/// 48 × 9, is 5 184). 5.1 KiB of stack.
const FILTER_BYTES: usize = 5184;

/// Pixels a 1 × 1 chunk stages at a time, where they fit (else half).
const CHUNK: usize = 32;

/// Input channels below which a 3 × 3 stays with the other schedules: a
/// kernel row of `3·cin < 24` bytes is mostly loop overhead (MICRO's
/// 1- and 4-channel first nodes: 987 k and 542 k instructions here against
/// 590 k and 468 k).
const MIN_CIN_3X3: usize = 8;

/// Columns a 3 × 3 row holds at most (its accumulator rows).
pub(super) const MAX_W: usize = 64;

/// Whether the Helium schedule runs this convolution.
pub(super) fn applies(conv: &Conv<'_, '_>) -> bool {
    Shape::of(conv).is_some() || patches::applies(conv)
}

/// The geometry both kernels share.
#[derive(Clone, Copy, Debug)]
struct Shape {
    /// Kernel size, 1 or 3.
    k: usize,
    /// Input channels.
    cin: usize,
    /// Rows, columns.
    h: usize,
    w: usize,
    /// 1 × 1: pixels a chunk stages.
    chunk: usize,
}

impl Shape {
    fn of(conv: &Conv<'_, '_>) -> Option<Self> {
        let win = conv.window;
        let (h, w) = (conv.input.h, conv.input.w);
        let k = win.k;
        let cin = conv.taps / (k * k).max(1);
        let cout = conv.out.c;
        let same = conv.out.h == h && conv.out.w == w && win.stride == 1;
        if !same || cin == 0 || cout == 0 || !cout.is_multiple_of(2) || cout > MAX_COUT {
            return None;
        }
        let plane = h * w;
        match (k, win.pad) {
            (1, 0) => {
                let chunk = [CHUNK, CHUNK / 2]
                    .into_iter()
                    .find(|&c| plane.is_multiple_of(c) && c * cin <= STAGE_BYTES)?;
                Some(Self {
                    k,
                    cin,
                    h,
                    w,
                    chunk,
                })
            }
            (3, 1) => (w.is_multiple_of(2)
                && cin >= MIN_CIN_3X3
                && w <= MAX_W
                && 3 * (w + 2) * cin <= STAGE_BYTES
                && cout * conv.taps <= FILTER_BYTES
                && conv.pad_value().is_some())
            .then_some(Self {
                k,
                cin,
                h,
                w,
                chunk: 0,
            }),
            _ => None,
        }
    }
}

/// Runs the schedule on checked operands ([`applies`] holds).
pub(super) fn convolve(conv: &Conv<'_, '_>, out: &mut [i8]) -> Result<(), Error> {
    match Shape::of(conv) {
        Some(shape) if shape.k == 1 => pointwise(conv, shape, out),
        Some(shape) => spatial(conv, shape, out),
        None if patches::applies(conv) => patches::convolve(conv, out),
        None => Err(Error::OperandShape),
    }
}

/// The sums of a 2 × 2 block over `n` bytes: `xa`, `xb` the two pixels'
/// inputs, `wa`, `wb` the two channels' weights, into `s = [a·A, b·A, a·B,
/// b·B]` (channel-major). The 1 × 1 kernel's block: one call a block is
/// cheaper there than [`row_pairs`]' row loop, whose state lives in memory.
#[inline(always)]
fn dot2x2(xa: &[i8], xb: &[i8], wa: &[i8], wb: &[i8], n: usize, s: &mut [i32; 4]) {
    #[cfg(all(feature = "mve", target_arch = "arm"))]
    if asm::dot2x2(xa, xb, wa, wb, n, s) {
        return;
    }
    let (xa, xb) = (xa.iter().take(n), xb.iter().take(n));
    for (((&a, &b), &wa), &wb) in xa.zip(xb).zip(wa).zip(wb) {
        let (a, b, wa, wb) = (i32::from(a), i32::from(b), i32::from(wa), i32::from(wb));
        s[0] = s[0].wrapping_add(a * wa);
        s[1] = s[1].wrapping_add(b * wa);
        s[2] = s[2].wrapping_add(a * wb);
        s[3] = s[3].wrapping_add(b * wb);
    }
}

/// The sums of one 3 × 3 output row of a channel pair: `acc[c][x] = Σ_r
/// rows[r][x·cin ..][.. n] · weights[c][r·n ..][.. n]` over the three
/// kernel rows, in 2 × 2 blocks.
#[inline(always)]
fn row_pairs(rows: [&[i8]; 3], weights: [&[i8]; 2], cin: usize, n: usize, acc: [&mut [i32]; 2]) {
    #[cfg(all(feature = "mve", target_arch = "arm"))]
    let acc = {
        let [a0, a1] = acc;
        if asm::row_pairs(rows, weights, cin, n, [&mut *a0, &mut *a1]) {
            return;
        }
        [a0, a1]
    };
    let [acc0, acc1] = acc;
    for (x, (a0, a1)) in acc0.iter_mut().zip(acc1.iter_mut()).enumerate() {
        let (mut s0, mut s1) = (0i32, 0i32);
        for (r, input) in rows.iter().enumerate() {
            let xs = input.iter().skip(x * cin).take(n);
            let wa = weights[0].iter().skip(r * n).take(n);
            let wb = weights[1].iter().skip(r * n).take(n);
            for ((&v, &a), &b) in xs.zip(wa).zip(wb) {
                s0 = s0.wrapping_add(i32::from(v) * i32::from(a));
                s1 = s1.wrapping_add(i32::from(v) * i32::from(b));
            }
        }
        *a0 = s0;
        *a1 = s1;
    }
}

/// `dst[i·stride] = src[i]`: a channel's row into a channel-last stage.
#[inline(always)]
fn scatter(src: &[i8], dst: &mut [i8], stride: usize) {
    #[cfg(all(feature = "mve", target_arch = "arm"))]
    if asm::scatter(src, dst, stride) {
        return;
    }
    for (&v, d) in src.iter().zip(dst.iter_mut().step_by(stride.max(1))) {
        *d = v;
    }
}

/// Every channel pair's outputs over a stage of consecutive `n`-byte
/// vectors, one a pixel (the 1 × 1 chunk, a row of patches): the 2 × 2
/// blocks of [`dot2x2`] against the filter rows (`n` bytes each), each
/// channel's sums requantized into its plane (`plane` bytes) from `first`.
pub(super) fn vector_blocks(
    outputs: &Outputs,
    filter: &[i8],
    stage: &[i8],
    n: usize,
    plane: usize,
    first: usize,
    out: &mut [i8],
) -> Result<(), Error> {
    let px = stage.len() / n.max(1);
    let mut acc = [[0i32; MAX_W]; 2];
    for (pair, w) in filter.chunks_exact((2 * n).max(1)).enumerate() {
        let (wa, wb) = w.split_at_checked(n).ok_or(Error::OperandShape)?;
        let [acc0, acc1] = &mut acc;
        let acc0 = acc0.get_mut(..px).ok_or(Error::OperandShape)?;
        let acc1 = acc1.get_mut(..px).ok_or(Error::OperandShape)?;
        let pixels = stage.chunks_exact((2 * n).max(1));
        let sums = acc0.as_chunks_mut::<2>().0.iter_mut();
        let sums = sums.zip(acc1.as_chunks_mut::<2>().0.iter_mut());
        for (x, (a0, a1)) in pixels.zip(sums) {
            let (xa, xb) = x.split_at_checked(n).ok_or(Error::OperandShape)?;
            let mut s = [0; 4];
            dot2x2(xa, xb, wa, wb, n, &mut s);
            *a0 = [s[0], s[1]];
            *a1 = [s[2], s[3]];
        }
        let co = 2 * pair;
        let at = [co * plane + first, (co + 1) * plane + first];
        put_pair(outputs, co, [acc0, acc1], out, at)?;
    }
    Ok(())
}

/// Two accumulator rows (channels `co`, `co + 1`) into their outputs.
fn put_pair(
    outputs: &Outputs,
    co: usize,
    acc: [&[i32]; 2],
    out: &mut [i8],
    at: [usize; 2],
) -> Result<(), Error> {
    for (c, (acc, at)) in acc.into_iter().zip(at).enumerate() {
        let y = out.get_mut(at..at + acc.len()).ok_or(Error::OperandShape)?;
        outputs.put(co + c, acc, y)?;
    }
    Ok(())
}

/// The 1 × 1 kernel: per chunk of pixels a channel-last stage, then per
/// pair of output channels the 2 × 2 blocks. Not inlined: its stage is a
/// frame of its own.
#[inline(never)]
fn pointwise(conv: &Conv<'_, '_>, shape: Shape, out: &mut [i8]) -> Result<(), Error> {
    let (cin, cout, plane, chunk) = (shape.cin, conv.out.c, shape.h * shape.w, shape.chunk);
    let outputs = Outputs::new(conv)?;
    let mut stage = [0i8; STAGE_BYTES];
    let stage = stage.get_mut(..chunk * cin).ok_or(Error::OperandShape)?;
    let filter = conv.filter.get(..cout * cin).ok_or(Error::OperandShape)?;
    for start in (0..plane).step_by(chunk.max(1)) {
        stage_columns(conv, start, chunk, stage)?;
        vector_blocks(&outputs, filter, stage, cin, plane, start, out)?;
    }
    Ok(())
}

/// Pixels `start .. start + n` of every input channel into `stage` as
/// `[pixel][channel]`.
fn stage_columns(
    conv: &Conv<'_, '_>,
    start: usize,
    n: usize,
    stage: &mut [i8],
) -> Result<(), Error> {
    let cin = stage.len() / n.max(1);
    for (c, plane) in conv.input.planes().enumerate().take(cin) {
        let src = plane.get(start..start + n).ok_or(Error::OperandShape)?;
        scatter(src, stage.get_mut(c..).unwrap_or_default(), cin);
    }
    Ok(())
}

/// The 3 × 3 kernel: per output row one new ring row, then per pair of
/// output channels the 2 × 2 blocks, three kernel rows each.
#[inline(never)]
fn spatial(conv: &Conv<'_, '_>, shape: Shape, out: &mut [i8]) -> Result<(), Error> {
    let (cin, h, w) = (shape.cin, shape.h, shape.w);
    let zero = conv.pad_value().ok_or(Error::OperandShape)?;
    let outputs = Outputs::new(conv)?;
    let mut filter = [0i8; FILTER_BYTES];
    let filter = reorder_3x3(conv, &mut filter)?;
    let slot = (w + 2) * cin;
    let mut ring = [zero; STAGE_BYTES];
    let ring = ring.get_mut(..3 * slot).ok_or(Error::OperandShape)?;
    stage_row(conv, 0, cin, ring)?;
    let mut acc = [[0i32; MAX_W]; 2];
    let (row, plane) = (3 * cin, h * w);
    for y in 0..h {
        // Rows y − 1 and y are staged; row y + 1 (the zero point below the
        // image) goes where row y − 2 was.
        stage_row(conv, y + 1, cin, ring)?;
        let rows: [&[i8]; 3] = core::array::from_fn(|r| {
            let at = (y + r) % 3 * slot;
            ring.get(at..at + slot).unwrap_or_default()
        });
        for (pair, wk) in filter.chunks_exact((2 * conv.taps).max(1)).enumerate() {
            let (wa, wb) = wk.split_at_checked(conv.taps).ok_or(Error::OperandShape)?;
            let [acc0, acc1] = &mut acc;
            let acc0 = acc0.get_mut(..w).ok_or(Error::OperandShape)?;
            let acc1 = acc1.get_mut(..w).ok_or(Error::OperandShape)?;
            row_pairs(rows, [wa, wb], cin, row, [&mut *acc0, &mut *acc1]);
            let co = 2 * pair;
            let at = [co * plane + y * w, (co + 1) * plane + y * w];
            put_pair(&outputs, co, [acc0, acc1], out, at)?;
        }
    }
    Ok(())
}

/// Input row `iy` (`h`: the zero point, below the image) of every channel
/// into ring slot `(iy + 1) % 3`, positions `1 ..= w` (the pads at 0 and
/// `w + 1` stay the zero point).
fn stage_row(conv: &Conv<'_, '_>, iy: usize, cin: usize, ring: &mut [i8]) -> Result<(), Error> {
    let (h, w) = (conv.input.h, conv.input.w);
    let slot = (w + 2) * cin;
    let zero = conv.pad_value().ok_or(Error::OperandShape)?;
    let at = (iy + 1) % 3 * slot;
    let cells = ring
        .get_mut(at + cin..at + slot - cin)
        .ok_or(Error::OperandShape)?;
    if iy >= h {
        cells.fill(zero);
        return Ok(());
    }
    for (c, plane) in conv.input.planes().enumerate().take(cin) {
        let src = plane.get(iy * w..iy * w + w).ok_or(Error::OperandShape)?;
        scatter(src, cells.get_mut(c..).unwrap_or_default(), cin);
    }
    Ok(())
}

/// `conv`'s `[co][ci][ky][kx]` filter as `[co][ky][kx][ci]` in `buf`.
fn reorder_3x3<'f>(
    conv: &Conv<'_, '_>,
    buf: &'f mut [i8; FILTER_BYTES],
) -> Result<&'f [i8], Error> {
    let taps = conv.taps.max(1);
    let dst = buf
        .get_mut(..conv.out.c * taps)
        .ok_or(Error::OperandShape)?;
    let src = conv.filter.get(..dst.len()).ok_or(Error::OperandShape)?;
    let cin = (taps / 9).max(1);
    for (d, s) in dst.chunks_exact_mut(taps).zip(src.chunks_exact(taps)) {
        for (tap, d) in d.chunks_exact_mut(cin).enumerate() {
            gather9(s.get(tap..).unwrap_or_default(), d);
        }
    }
    Ok(dst)
}

/// `dst[i] = src[i·9]`: one tap of a filter's channels.
#[inline(always)]
fn gather9(src: &[i8], dst: &mut [i8]) {
    #[cfg(all(feature = "mve", target_arch = "arm"))]
    if asm::gather9(src, dst) {
        return;
    }
    for (d, &v) in dst.iter_mut().zip(src.iter().step_by(9)) {
        *d = v;
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::params::{Dims, LeI32s, OffsetParams, PerChannelQuant, Window};
    use super::super::{Conv, ConvInput};
    use super::applies;

    /// Whether the schedule takes a `cin → cout` layer at `h × w`.
    fn takes(k: usize, cin: usize, cout: usize, h: usize, w: usize) -> bool {
        let input = [0i8; 148 * 64 * 64];
        let input = ConvInput {
            parts: [&input[..cin * h * w], &[]],
            h,
            w,
        };
        let filter = [0i8; 64 * 148 * 9];
        let words = [0u8; 4 * 64];
        let v = LeI32s::new(&words[..4 * cout]).unwrap();
        Conv {
            input: &input,
            params: OffsetParams::new(3, 0, true),
            window: Window {
                k,
                stride: 1,
                pad: k / 2,
            },
            filter: &filter[..cout * cin * k * k],
            bias: v,
            quant: PerChannelQuant {
                multiplier: v,
                shift: v,
            },
            taps: 0,
            out: Dims::new(cout, h, w),
        }
        .checked(cout * h * w)
        .is_ok_and(|c| applies(&c))
    }

    #[test]
    fn takes_the_micro_convolutions_it_is_for() {
        // 3 × 3: the attention nodes after the first, the dense layers.
        assert!(takes(3, 12, 4, 64, 64));
        assert!(takes(3, 16, 4, 64, 64));
        assert!(takes(3, 24, 8, 32, 32));
        assert!(takes(3, 48, 12, 16, 16));
        assert!(takes(3, 48, 12, 4, 4));
        // 1 × 1: bottlenecks and transitions, up to 148 input channels.
        assert!(takes(1, 16, 48, 16, 16));
        assert!(takes(1, 148, 48, 4, 4));
        assert!(takes(1, 64, 32, 16, 16));
        // Not: an odd channel count out, a stride, an odd 3 × 3 width.
        assert!(!takes(1, 4, 1, 64, 64));
        assert!(!takes(3, 4, 3, 8, 8));
        assert!(!takes(3, 4, 4, 7, 7));
        // Not the 1- and 4-channel first nodes (the DSP schedule is
        // cheaper there); the patch form takes the 7 × 7 / stride 2 stem,
        // checked in the proptests.
        assert!(!takes(3, 4, 8, 32, 32));
        assert!(!takes(3, 1, 4, 64, 64));
    }
}
