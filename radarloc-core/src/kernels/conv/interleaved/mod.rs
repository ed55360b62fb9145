//! The interleaved schedule: 1 × 1 and 3 × 3 (stride 1, padding 1)
//! convolutions whose input channels come in quads (`cin % 4 == 0`: every
//! such layer of MICRO but the 1-channel first node).
//!
//! The input is staged once per output row (3 × 3) or per 16 pixels
//! (1 × 1) in a *strip* of sign-extended halfword pairs: per channel quad
//! `(c, c+1, c+2, c+3)` and position, the words `a = (x_c, x_{c+2})` and
//! `b = (x_{c+1}, x_{c+3})`. That is exactly what `SXTB16` makes of a
//! filter word holding the four channels' weights of one tap (bytes 0 and
//! 2, and rotated by 8 bytes 1 and 3), so a tap of one output channel at
//! one pixel is two `SMLAD`s (four MACs) with no unpacking of the input in
//! the loop: CMSIS-NN widens its im2col columns to `q15` once in the same
//! spirit, but here a staged value serves all nine taps it meets and every
//! output channel.
//!
//! Filters are split into those halfword pairs once per call, on the
//! stack, so a tap's weights are one `LDRD`. Blocks, with the `dsp`
//! feature in assembly (`asm`, `spatial_asm`), with SSE2 `PMADDWD` on
//! x86-64 (`sse2`), else in portable Rust, all the same sums:
//!
//! - 1 × 1: one output channel at four pixels, per quad the filter pair,
//!   four strip pairs and eight `SMLAD`s (13 instructions per 16 MACs, 11
//!   registers). The strip is `[quad][pixel][a, b]` for 16 pixels; the
//!   filter rows become `[co][quad][we, wo]`, in output-channel groups
//!   that fit the buffer.
//! - 3 × 3: two output channels at two pixels, per tap both channels'
//!   filter pairs, two strip pairs and eight `SMLAD`s (12 per 16 MACs, all
//!   12 registers). The strip is a ring of three input rows
//!   (`[quad][position][slot][a, b]`, input row `iy` in slot `(iy + 1) %
//!   3`, positions `−1 ..= w` with the zero point at both ends), so each
//!   output row stages one new input row; the block reads kernel row `r`
//!   from slot `(y + r) % 3`. The blob's `[co][ci][ky][kx]` filter becomes
//!   `[pair][quad][ky][kx][channel][we, wo]`.
//!
//! The offset is folded out as in the other schedules (`Σ w·x + off·Σ w`;
//! a padding cell holds `x = −off`, so it adds nothing). Control flow
//! depends on the shapes only.

#[cfg(all(feature = "dsp", target_arch = "arm"))]
mod asm;
#[cfg(all(feature = "dsp", target_arch = "arm"))]
mod spatial_asm;
#[cfg(target_arch = "x86_64")]
mod sse2;

use super::outputs::{Outputs, MAX_COUT};
use super::Conv;
use crate::error::Error;

/// Strip words (`u32`): a 3 × 3 ring takes `cin/4 · (w + 2) · 6` (MICRO's
/// largest: 16 channels of 64 columns, 1 584), a 1 × 1 chunk `cin/4 · 32`
/// (148 channels: 1 184). 6.4 KiB of stack.
const STRIP_WORDS: usize = 1600;

/// Reordered 3 × 3 filter bytes (`cout · cin · 9`; MICRO's largest, 12 × 48
/// × 9, is 5 184), held as pre-split halfword pairs: twice as many bytes,
/// 10.1 KiB of stack.
const FILTER_BYTES: usize = 5184;

/// Pixels a 1 × 1 strip stages at a time (the plane must be a multiple).
const CHUNK: usize = 16;

/// Widths a 3 × 3 runs (its strip stride is a compile-time constant).
const WIDTHS: [usize; 5] = [4, 8, 16, 32, 64];

/// Whether the interleaved schedule runs this convolution.
pub(super) fn applies(conv: &Conv<'_, '_>) -> bool {
    let Some(shape) = Shape::of(conv) else {
        return false;
    };
    (1..=MAX_COUT).contains(&conv.out.c)
        && shape.quads >= 1
        && shape.strip_words() <= STRIP_WORDS
        && {
            match shape.k {
                1 => true,
                _ => {
                    conv.out.c.div_ceil(2) * 2 * conv.taps <= FILTER_BYTES
                        && conv.pad_value().is_some()
                }
            }
        }
}

/// The geometry both kernels share.
#[derive(Clone, Copy, Debug)]
struct Shape {
    /// Kernel size, 1 or 3.
    k: usize,
    /// Input channel quads.
    quads: usize,
    /// Rows, columns.
    h: usize,
    w: usize,
}

impl Shape {
    fn of(conv: &Conv<'_, '_>) -> Option<Self> {
        let win = conv.window;
        let (h, w) = (conv.input.h, conv.input.w);
        let k = win.k;
        let cin = conv.taps / (k * k).max(1);
        let fits = match k {
            1 => win.stride == 1 && win.pad == 0 && (h * w).is_multiple_of(CHUNK),
            3 => win.stride == 1 && win.pad == 1 && WIDTHS.contains(&w),
            _ => false,
        };
        (fits && cin.is_multiple_of(4) && conv.out.h == h && conv.out.w == w).then_some(Self {
            k,
            quads: cin / 4,
            h,
            w,
        })
    }

    /// Strip words the shape stages.
    fn strip_words(&self) -> usize {
        match self.k {
            1 => self.quads * CHUNK * 2,
            _ => self.quads * (self.w + 2) * 6,
        }
    }
}

/// Runs the schedule on checked operands ([`applies`] holds).
pub(super) fn convolve(conv: &Conv<'_, '_>, out: &mut [i8]) -> Result<(), Error> {
    let shape = Shape::of(conv).ok_or(Error::OperandShape)?;
    match (shape.k, shape.w) {
        (1, _) => pointwise(conv, shape, out),
        (_, 4) => spatial::<6>(conv, shape, out),
        (_, 8) => spatial::<10>(conv, shape, out),
        (_, 16) => spatial::<18>(conv, shape, out),
        (_, 32) => spatial::<34>(conv, shape, out),
        (_, 64) => spatial::<66>(conv, shape, out),
        _ => Err(Error::OperandShape),
    }
}

/// The two staged words of channels `c..c + 4` at one position.
#[inline(always)]
fn pair_words(x0: i8, x1: i8, x2: i8, x3: i8) -> [u32; 2] {
    let h = |v: i8| u32::from(v as i16 as u16);
    [h(x0) | h(x2) << 16, h(x1) | h(x3) << 16]
}

/// [`pair_words`] of four adjacent positions at once: `planes` holds
/// channels `c..c + 4`'s words of positions `x..x + 4` (little-endian, one
/// per channel); the result is those positions' `[a, b]` pairs. Per four
/// positions two `SXTB16`s a channel (bytes 0, 2 and 1, 3 as halfwords)
/// and one `PKHBT`/`PKHTB` a staged word, which the optimizer makes of the
/// masks below: 1.5 instructions a staged value on the M4F against about
/// five a value for [`pair_words`] one position at a time.
#[inline(always)]
fn pair_words_x4(planes: [u32; 4]) -> [[u32; 2]; 4] {
    let [(e0, o0), (e1, o1), (e2, o2), (e3, o3)] = planes.map(halves);
    let low = |x: u32, y: u32| (x & 0xffff) | (y << 16);
    let high = |x: u32, y: u32| (x >> 16) | (y & 0xffff_0000);
    [
        [low(e0, e2), low(e1, e3)],
        [low(o0, o2), low(o1, o3)],
        [high(e0, e2), high(e1, e3)],
        [high(o0, o2), high(o1, o3)],
    ]
}

/// Bytes 0 and 2, and bytes 1 and 3, of `x` sign-extended into halfwords:
/// `SXTB16` and `SXTB16 ror 8`.
#[inline(always)]
fn halves(x: u32) -> (u32, u32) {
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    {
        super::super::dsp::halves(x)
    }
    #[cfg(not(all(feature = "dsp", target_arch = "arm")))]
    {
        let h = |v: u32| u32::from(v as u8 as i8 as i16 as u16);
        (h(x) | h(x >> 16) << 16, h(x >> 8) | h(x >> 24) << 16)
    }
}

/// Four bytes as the word a little-endian load gives.
#[inline(always)]
fn le_word(&[b0, b1, b2, b3]: &[i8; 4]) -> u32 {
    u32::from_le_bytes([b0 as u8, b1 as u8, b2 as u8, b3 as u8])
}

/// `acc + lo(a)·lo(b) + hi(a)·hi(b)`, wrapping: `SMLAD` in Rust.
#[inline(always)]
fn smlad(a: u32, b: u32, acc: i32) -> i32 {
    let lo = |v: u32| i32::from(v as u16 as i16);
    let hi = |v: u32| i32::from((v >> 16) as u16 as i16);
    acc.wrapping_add(lo(a) * lo(b)).wrapping_add(hi(a) * hi(b))
}

/// One tap of a block in Rust: the filter word's halfword pairs `[we,
/// wo]` (as [`pair_words`] splits it) against four positions' word pairs
/// (`strip[at + i·step ..]`).
#[inline(always)]
fn tap4_split(s: &mut [i32; 4], [we, wo]: [u32; 2], strip: &[u32], at: usize, step: usize) {
    for (i, acc) in s.iter_mut().enumerate() {
        let p = at + i * step;
        if let (Some(&a), Some(&b)) = (strip.get(p), strip.get(p + 1)) {
            *acc = smlad(wo, b, smlad(we, a, *acc));
        }
    }
}

/// The 1 × 1 kernel: per group of output channels whose pre-split filters
/// fit the stack buffer (all 48 of a MICRO bottleneck up to 108 input
/// channels), the filters split once, then per 16 pixels a strip and per
/// output channel four blocks. Not inlined: its strip is a frame of its
/// own, not one the 3 × 3 kernel's frame sits on top of.
#[inline(never)]
fn pointwise(conv: &Conv<'_, '_>, shape: Shape, out: &mut [i8]) -> Result<(), Error> {
    let (quads, cout, plane) = (shape.quads, conv.out.c, shape.h * shape.w);
    let cin = quads * 4;
    let outputs = Outputs::new(conv)?;
    let mut strip = Strip::new(quads * CHUNK * 2);
    let filter = conv.filter.get(..cout * cin).ok_or(Error::OperandShape)?;
    let group = (FILTER_BYTES / cin.max(1)).clamp(1, cout.max(1));
    let mut split = [0u32; FILTER_BYTES / 2];
    let mut acc = [0i32; CHUNK];
    let mut staged = None;
    for (g, rows) in filter.chunks((group * cin).max(1)).enumerate() {
        let split = split_1x1(rows, &mut split)?;
        for chunk in (0..plane).step_by(CHUNK) {
            // One chunk (a 4 × 4 plane) is staged once for every group.
            if staged != Some(chunk) {
                strip.stage_pointwise(conv, chunk)?;
                staged = Some(chunk);
            }
            for (c, row) in split.chunks_exact((quads * 2).max(1)).enumerate() {
                let co = g * group + c;
                row_pointwise(row, strip.words(), &mut acc);
                let at = co * plane + chunk;
                let y = out.get_mut(at..at + CHUNK).ok_or(Error::OperandShape)?;
                outputs.put(co, &acc, y)?;
            }
        }
    }
    Ok(())
}

/// 1 × 1 filter rows (`[co][ci]`, `ci` in quads) as `[co][quad][we, wo]`
/// in `buf`: each quad's four weights split once into the halfword pairs
/// the block loop takes with one `LDRD` (as [`reorder_3x3`] does), not
/// with a load and two `SXTB16`s in every block.
fn split_1x1<'f>(rows: &[i8], buf: &'f mut [u32; FILTER_BYTES / 2]) -> Result<&'f [u32], Error> {
    let dst = buf.get_mut(..rows.len() / 2).ok_or(Error::OperandShape)?;
    let pairs = dst.as_chunks_mut::<2>().0.iter_mut();
    for (pair, &[w0, w1, w2, w3]) in pairs.zip(rows.as_chunks::<4>().0) {
        *pair = pair_words(w0, w1, w2, w3);
    }
    Ok(dst)
}

/// The four blocks of a 1 × 1 chunk: channel `row` (pre-split,
/// `[quad][we, wo]`) at its 16 pixels.
#[inline(always)]
fn row_pointwise(row: &[u32], strip: &[u32], acc: &mut [i32; CHUNK]) {
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    if asm::row_pointwise(row, strip, acc) {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if sse2::row_pointwise(row, strip, acc) {
        return;
    }
    portable_pointwise(row, strip, acc);
}

/// [`row_pointwise`] in portable Rust.
fn portable_pointwise(row: &[u32], strip: &[u32], acc: &mut [i32; CHUNK]) {
    for (x, block) in acc.as_chunks_mut::<4>().0.iter_mut().enumerate() {
        let mut s = [0; 4];
        for (q, w) in row.as_chunks::<2>().0.iter().enumerate() {
            tap4_split(&mut s, *w, strip, q * CHUNK * 2 + 8 * x, 2);
        }
        *block = s;
    }
}

/// The 3 × 3 kernel for strip rows of `RS = w + 2` positions.
#[inline(never)]
fn spatial<const RS: usize>(
    conv: &Conv<'_, '_>,
    shape: Shape,
    out: &mut [i8],
) -> Result<(), Error> {
    let (quads, h, w) = (shape.quads, shape.h, shape.w);
    if RS != w + 2 || w > 64 {
        return Err(Error::OperandShape);
    }
    let zero = conv.pad_value().ok_or(Error::OperandShape)?;
    let outputs = Outputs::new(conv)?;
    let mut filter = [0u32; FILTER_BYTES / 2];
    let filter = reorder_3x3(conv, &mut filter)?;
    let mut strip = Strip::new(quads * RS * 6);
    strip.fill(zero);
    strip.stage_row::<RS>(conv, 0)?;
    // Two channels' rows: channel 2p at 0, channel 2p + 1 at 64.
    let mut acc = [0i32; 128];
    let (plane, blocks) = (h * w, w / 2);
    for y in 0..h {
        // Rows y − 1 and y are staged; row y + 1 (the zero point below the
        // image) goes where row y − 2 was.
        strip.stage_row::<RS>(conv, y + 1)?;
        for (pair, row) in filter.chunks_exact((quads * 36).max(1)).enumerate() {
            match y % 3 {
                0 => row_spatial::<RS, 0>(row, strip.words(), &mut acc, blocks),
                1 => row_spatial::<RS, 1>(row, strip.words(), &mut acc, blocks),
                _ => row_spatial::<RS, 2>(row, strip.words(), &mut acc, blocks),
            }
            for (lane, sums) in acc.chunks_exact(64).enumerate() {
                let co = 2 * pair + lane;
                if co < conv.out.c {
                    let at = co * plane + y * w;
                    let y = out.get_mut(at..at + w).ok_or(Error::OperandShape)?;
                    outputs.put(co, sums.get(..w).unwrap_or_default(), y)?;
                }
            }
        }
    }
    Ok(())
}

/// The blocks of a 3 × 3 output row (pixel pairs `0 .. blocks`) of two
/// channels' reordered filter `row` (`[quad][ky][kx][channel][we, wo]`),
/// kernel row 0 in ring slot `ROT`: channel 0's sums into `acc[..2
/// blocks]`, channel 1's into `acc[64..]`.
#[inline(always)]
fn row_spatial<const RS: usize, const ROT: usize>(
    row: &[u32],
    strip: &[u32],
    acc: &mut [i32; 128],
    blocks: usize,
) {
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    if spatial_asm::row_spatial::<RS, ROT>(row, strip, acc, blocks) {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if sse2::row_spatial::<RS, ROT>(row, strip, acc, blocks) {
        return;
    }
    portable_spatial::<RS, ROT>(row, strip, acc, blocks);
}

/// [`row_spatial`] in portable Rust.
fn portable_spatial<const RS: usize, const ROT: usize>(
    row: &[u32],
    strip: &[u32],
    acc: &mut [i32; 128],
    blocks: usize,
) {
    let (ch0, ch1) = acc.split_at_mut(64);
    let pairs = ch0
        .as_chunks_mut::<2>()
        .0
        .iter_mut()
        .zip(ch1.as_chunks_mut::<2>().0);
    for (j, (s0, s1)) in pairs.take(blocks).enumerate() {
        let (mut c0, mut c1) = ([0i32; 2], [0i32; 2]);
        for (q, taps) in row.as_chunks::<4>().0.chunks_exact(9).enumerate() {
            for (tap, &[we0, wo0, we1, wo1]) in taps.iter().enumerate() {
                let (r, t) = (tap / 3, tap % 3);
                let slot = (r + ROT) % 3;
                for (p, (a0, a1)) in c0.iter_mut().zip(c1.iter_mut()).enumerate() {
                    let at = q * RS * 6 + ((2 * j + p + t) * 3 + slot) * 2;
                    if let (Some(&a), Some(&b)) = (strip.get(at), strip.get(at + 1)) {
                        *a0 = smlad(wo0, b, smlad(we0, a, *a0));
                        *a1 = smlad(wo1, b, smlad(we1, a, *a1));
                    }
                }
            }
        }
        (*s0, *s1) = (c0, c1);
    }
}

/// `conv`'s `[co][ci][ky][kx]` filter as `[pair][quad][ky][kx][channel]
/// [we, wo]` in `buf`: output channels in pairs (an odd last one with zero
/// weights beside it), each tap's four input channels' weights already
/// split into the halfword pairs `SXTB16` would make of them
/// ([`pair_words`]), so a block loads a tap of both its channels with two
/// `LDRD`s. Done once per call, on the stack.
fn reorder_3x3<'f>(
    conv: &Conv<'_, '_>,
    buf: &'f mut [u32; FILTER_BYTES / 2],
) -> Result<&'f [u32], Error> {
    let taps = conv.taps.max(1);
    let quads = taps / 36;
    let dst = buf
        .get_mut(..conv.out.c.div_ceil(2) * 2 * taps / 2)
        .ok_or(Error::OperandShape)?;
    let src = conv
        .filter
        .get(..conv.out.c * taps)
        .ok_or(Error::OperandShape)?;
    let pair_rows = dst.chunks_exact_mut((quads * 36).max(1));
    for (d, s) in pair_rows.zip(src.chunks((2 * taps).max(1))) {
        // d = [quad][tap][channel][we, wo], s = [channel][4·quad + lane][tap].
        for (lane, s) in s.chunks_exact(taps).enumerate() {
            for (dq, sq) in d.chunks_exact_mut(36).zip(s.chunks_exact(36)) {
                let (c0, c1, c2, c3) = (
                    sq.iter(),
                    sq.iter().skip(9),
                    sq.iter().skip(18),
                    sq.iter().skip(27),
                );
                let taps = c0.zip(c1).zip(c2).zip(c3);
                for (cell, (((&a, &b), &c), &e)) in dq.as_chunks_mut::<4>().0.iter_mut().zip(taps) {
                    if let Some(pair) = cell.get_mut(2 * lane..2 * lane + 2) {
                        pair.copy_from_slice(&pair_words(a, b, c, e));
                    }
                }
            }
        }
    }
    Ok(dst)
}

/// The staged input (word-aligned for `LDRD`).
#[repr(C, align(8))]
struct Strip {
    words: [u32; STRIP_WORDS],
    len: usize,
}

impl Strip {
    /// A strip of `len ≤ STRIP_WORDS` words (more are cut there, and
    /// staging then refuses).
    #[inline(always)]
    fn new(len: usize) -> Self {
        Self {
            words: [0; STRIP_WORDS],
            len: len.min(STRIP_WORDS + 1),
        }
    }

    /// Every word the zero point `zero` in all four lanes' halves.
    fn fill(&mut self, zero: i8) {
        let [a, _] = pair_words(zero, zero, zero, zero);
        self.words.fill(a);
    }

    fn words(&self) -> &[u32] {
        self.words.get(..self.len).unwrap_or_default()
    }

    /// Pixels `chunk .. chunk + 16` of every channel, `[quad][pixel][a, b]`.
    fn stage_pointwise(&mut self, conv: &Conv<'_, '_>, chunk: usize) -> Result<(), Error> {
        let mut planes = conv.input.planes();
        let words = self.words.get_mut(..self.len).ok_or(Error::OperandShape)?;
        for quad in words.chunks_exact_mut(CHUNK * 2) {
            let mut row = || {
                planes
                    .next()
                    .and_then(|p| p.get(chunk..chunk + CHUNK))
                    .ok_or(Error::OperandShape)
            };
            let (c0, c1, c2, c3) = (row()?, row()?, row()?, row()?);
            stage_x4::<8, 2, 0>(quad, [c0, c1, c2, c3]);
        }
        Ok(())
    }

    /// Input row `iy` (`h`: the zero point, below the image) of every
    /// channel into its slot `(iy + 1) % 3` of the ring, positions
    /// `1 ..= w` (the pads at 0 and `w + 1` stay the zero point).
    fn stage_row<const RS: usize>(&mut self, conv: &Conv<'_, '_>, iy: usize) -> Result<(), Error> {
        match (iy + 1) % 3 {
            0 => self.stage_slot::<RS, 0>(conv, iy),
            1 => self.stage_slot::<RS, 1>(conv, iy),
            _ => self.stage_slot::<RS, 2>(conv, iy),
        }
    }

    /// [`Strip::stage_row`] into slot `SLOT`: a position is six words
    /// (three slots' pairs), so the slot's pair is at a constant index.
    fn stage_slot<const RS: usize, const SLOT: usize>(
        &mut self,
        conv: &Conv<'_, '_>,
        iy: usize,
    ) -> Result<(), Error> {
        let (h, w) = (conv.input.h, conv.input.w);
        let zero = conv.pad_value().ok_or(Error::OperandShape)?;
        let mut planes = conv.input.planes();
        let words = self.words.get_mut(..self.len).ok_or(Error::OperandShape)?;
        for quad in words.chunks_exact_mut(RS * 6) {
            let mut row = || {
                let p = planes.next().ok_or(Error::OperandShape)?;
                Ok::<_, Error>(if iy < h {
                    p.get(iy * w..iy * w + w)
                } else {
                    None
                })
            };
            let (c0, c1, c2, c3) = (row()?, row()?, row()?, row()?);
            let cells = quad.get_mut(6..6 + 6 * w).ok_or(Error::OperandShape)?;
            let put = |cell: &mut [u32; 6], pair: [u32; 2]| {
                if let Some(dst) = cell.get_mut(2 * SLOT..2 * SLOT + 2) {
                    dst.copy_from_slice(&pair);
                }
            };
            match (c0, c1, c2, c3) {
                (Some(c0), Some(c1), Some(c2), Some(c3)) => match SLOT {
                    0 => stage_x4::<24, 6, 0>(cells, [c0, c1, c2, c3]),
                    1 => stage_x4::<24, 6, 2>(cells, [c0, c1, c2, c3]),
                    _ => stage_x4::<24, 6, 4>(cells, [c0, c1, c2, c3]),
                },
                _ => {
                    let pad = pair_words(zero, zero, zero, zero);
                    for cell in cells.as_chunks_mut::<6>().0 {
                        put(cell, pad);
                    }
                }
            }
        }
        Ok(())
    }
}

/// Stages the four channel rows `rows` (equal lengths, a multiple of 4:
/// the kernels' widths and chunks are) into `dst`, position `p`'s `[a, b]`
/// at words `p·STRIDE + AT`, four positions (`N = 4·STRIDE` words) a turn
/// ([`pair_words_x4`]).
#[inline(always)]
fn stage_x4<const N: usize, const STRIDE: usize, const AT: usize>(
    dst: &mut [u32],
    rows: [&[i8]; 4],
) {
    let [c0, c1, c2, c3] = rows.map(|r| r.as_chunks::<4>().0);
    let blocks = dst.as_chunks_mut::<N>().0.iter_mut();
    for ((((block, w0), w1), w2), w3) in blocks.zip(c0).zip(c1).zip(c2).zip(c3) {
        let staged = pair_words_x4([w0, w1, w2, w3].map(le_word));
        for (i, [a, b]) in staged.into_iter().enumerate() {
            let at = i * STRIDE + AT;
            if let Some([da, db]) = block.get_mut(at..at + 2) {
                (*da, *db) = (a, b);
            }
        }
    }
}
