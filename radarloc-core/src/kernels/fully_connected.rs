//! Fully connected layers: int8 → int8 with per-output requantization, and
//! the last layer of a head, int8 → f32 (`acc · dequant[o]`).

use super::params::{LeF32s, LeI32s, OffsetParams, PerChannelQuant};
use crate::error::Error;

/// The wrapping int32 accumulator of output `o`.
#[inline(always)]
fn dot(input: &[i8], input_offset: i32, weights: &[i8], bias: i32) -> i32 {
    input.iter().zip(weights).fold(bias, |acc, (&x, &w)| {
        acc.wrapping_add(i32::from(w) * (i32::from(x) + input_offset))
    })
}

/// Visits every output with its accumulator after checking the operands.
fn for_each_output<T>(
    input: &[i8],
    input_offset: i32,
    filter: &[i8],
    bias: LeI32s<'_>,
    out: &mut [T],
    extra_len: usize,
    mut f: impl FnMut(usize, i32) -> Result<T, Error>,
) -> Result<(), Error> {
    if filter.len() != out.len() * input.len()
        || bias.len() != out.len()
        || extra_len != out.len()
        || input.is_empty()
    {
        return Err(Error::OperandShape);
    }
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    {
        // Two sizes of prepared input: clearing a stack array costs about
        // an instruction a word, so the heads' 32-value inputs do not pay
        // for the 256-value one (MICRO's widest FC input is 160).
        if let Some(x) = dsp::Input::<8>::new(input, input_offset) {
            return dsp::each_output(&x, input.len(), filter, bias, out, f);
        }
        if let Some(x) = dsp::Input::<64>::new(input, input_offset) {
            return dsp::each_output(&x, input.len(), filter, bias, out, f);
        }
    }
    for (o, (y, w)) in out
        .iter_mut()
        .zip(filter.chunks_exact(input.len().max(1)))
        .enumerate()
    {
        let b = bias.get(o).ok_or(Error::OperandShape)?;
        *y = f(o, dot(input, input_offset, w, b))?;
    }
    Ok(())
}

/// `out[o] = clamp(MBQM(bias[o] + Σ w[o][i]·(x[i] + input_offset)) + output_offset)`;
/// `filter` is `[out][in]`.
pub fn fully_connected_s8(
    input: &[i8],
    params: OffsetParams,
    filter: &[i8],
    bias: LeI32s<'_>,
    quant: PerChannelQuant<'_>,
    out: &mut [i8],
) -> Result<(), Error> {
    for_each_output(
        input,
        params.input_offset,
        filter,
        bias,
        out,
        quant.len(),
        |o, acc| Ok(params.requantize(acc, quant.get(o).ok_or(Error::OperandShape)?)),
    )
}

/// The last layer: `out[o] = (bias[o] + Σ w·(x + input_offset)) as f32 · dequant[o]`.
pub fn fully_connected_f32_out(
    input: &[i8],
    input_offset: i32,
    filter: &[i8],
    bias: LeI32s<'_>,
    dequant: LeF32s<'_>,
    out: &mut [f32],
) -> Result<(), Error> {
    for_each_output(
        input,
        input_offset,
        filter,
        bias,
        out,
        dequant.len(),
        |o, acc| Ok(acc as f32 * dequant.get(o).ok_or(Error::OperandShape)?),
    )
}

#[cfg(all(feature = "dsp", target_arch = "arm"))]
mod dsp {
    use super::super::dsp::{halves, sadd16, smlad, word};
    use super::LeI32s;
    use crate::error::Error;

    /// The input with its offset added, pre-split into halfword pairs
    /// (`x + input_offset` is in [−255, 255]: it fits), so each filter quad
    /// takes two `SXTB16`s and two `SMLAD`s per output. `Q` quads (4·Q
    /// inputs) on the stack at most.
    pub(super) struct Input<'a, const Q: usize> {
        quads: [[u32; 2]; Q],
        n: usize,
        tail: &'a [i8],
        offset: i32,
    }

    impl<'a, const Q: usize> Input<'a, Q> {
        /// `None` if `input` has more than `4·Q + 3` values.
        pub(super) fn new(input: &'a [i8], offset: i32) -> Option<Self> {
            let (q, tail) = input.as_chunks::<4>();
            if q.len() > Q || !(-128..=128).contains(&offset) {
                return None;
            }
            let off = (offset as u32 & 0xffff) * 0x1_0001;
            let mut quads = [[0; 2]; Q];
            for (d, x) in quads.iter_mut().zip(q) {
                let (e, o) = halves(word(x));
                *d = [sadd16(e, off), sadd16(o, off)];
            }
            Some(Self {
                quads,
                n: q.len(),
                tail,
                offset,
            })
        }

        /// `(Σ w0·(x + off), Σ w1·(x + off))`, wrapping.
        #[inline(always)]
        fn dot_2(&self, w0: &[i8], w1: &[i8]) -> (i32, i32) {
            let (w0q, w0t) = w0.as_chunks::<4>();
            let (w1q, w1t) = w1.as_chunks::<4>();
            let (mut s0, mut s1) = (0i32, 0i32);
            let quads = self.quads.get(..self.n).unwrap_or(&[]);
            if let Some(s) = quad_pairs(w0q, w1q, quads) {
                (s0, s1) = s;
            } else {
                for ((a, b), &[xe, xo]) in w0q.iter().zip(w1q).zip(quads) {
                    let (a0, a1) = halves(word(a));
                    let (b0, b1) = halves(word(b));
                    s0 = smlad(a1, xo, smlad(a0, xe, s0));
                    s1 = smlad(b1, xo, smlad(b0, xe, s1));
                }
            }
            for ((&a, &b), &x) in w0t.iter().zip(w1t).zip(self.tail) {
                let x = i32::from(x) + self.offset;
                s0 = s0.wrapping_add(i32::from(a) * x);
                s1 = s1.wrapping_add(i32::from(b) * x);
            }
            (s0, s1)
        }
    }

    /// One quad of both rows: the filter words loaded and split, the
    /// prepared input pair, four `SMLAD`s.
    macro_rules! quad {
        () => {
            concat!(
                "ldr {a}, [{p0}], #4\n",
                "ldr {b}, [{p1}], #4\n",
                "ldrd {xe}, {xo}, [{px}], #8\n",
                "sxtb16 {t}, {a}\n",
                "sxtb16 {a}, {a}, ror #8\n",
                "smlad {s0}, {t}, {xe}, {s0}\n",
                "smlad {s0}, {a}, {xo}, {s0}\n",
                "sxtb16 {t}, {b}\n",
                "sxtb16 {b}, {b}, ror #8\n",
                "smlad {s1}, {t}, {xe}, {s1}\n",
                "smlad {s1}, {b}, {xo}, {s1}\n",
            )
        };
    }

    /// Both rows' dot products with the prepared quads, in assembly two
    /// quads (16 MACs) a pass: 24 instructions, against ~32 for the
    /// compiled loop. `None` unless the three lengths are one even,
    /// non-zero count.
    #[allow(unsafe_code)] // one loop of loads and DSP multiply-accumulates
    fn quad_pairs(w0: &[[i8; 4]], w1: &[[i8; 4]], quads: &[[u32; 2]]) -> Option<(i32, i32)> {
        let n = quads.len();
        if n == 0 || !n.is_multiple_of(2) || w0.len() != n || w1.len() != n {
            return None;
        }
        let (mut s0, mut s1) = (0i32, 0i32);
        // SAFETY: reads `n` words from each filter row (LDR, unaligned
        // allowed on Armv7E-M / Armv8-M Mainline) and `n` quads (8 bytes,
        // word-aligned: LDRD) from `quads`: `n` is every slice's length,
        // even and non-zero, so the do-while's passes of two end exactly
        // at `end`. Registers only besides those loads; flags from CMP.
        unsafe {
            core::arch::asm!(
                "2:",
                quad!(),
                quad!(),
                "cmp {px}, {end}",
                "bne 2b",
                p0 = inout(reg) w0.as_ptr() => _,
                p1 = inout(reg) w1.as_ptr() => _,
                px = inout(reg) quads.as_ptr() => _,
                end = in(reg) quads.as_ptr().wrapping_add(n),
                s0 = inout(reg) s0,
                s1 = inout(reg) s1,
                a = out(reg) _,
                b = out(reg) _,
                t = out(reg) _,
                xe = out(reg) _,
                xo = out(reg) _,
                options(nostack, readonly)
            );
        }
        Some((s0, s1))
    }

    /// [`super::for_each_output`] over the prepared input, two outputs at
    /// a time as CMSIS-NN's `arm_nn_vec_mat_mult_t_s8` (operands checked).
    pub(super) fn each_output<T, const Q: usize>(
        x: &Input<'_, Q>,
        n: usize,
        filter: &[i8],
        bias: LeI32s<'_>,
        out: &mut [T],
        mut f: impl FnMut(usize, i32) -> Result<T, Error>,
    ) -> Result<(), Error> {
        let rows = filter.chunks_exact(2 * n.max(1));
        let tail = rows.remainder();
        let mut outs = out.chunks_exact_mut(2);
        let mut o = 0;
        for (w, y) in rows.zip(&mut outs) {
            let (w0, w1) = w.split_at(n.min(w.len()));
            let (a0, a1) = x.dot_2(w0, w1);
            for (k, (y, acc)) in y.iter_mut().zip([a0, a1]).enumerate() {
                let b = bias.get(o + k).ok_or(Error::OperandShape)?;
                *y = f(o + k, b.wrapping_add(acc))?;
            }
            o += 2;
        }
        if let Some(y) = outs.into_remainder().first_mut() {
            let (acc, _) = x.dot_2(tail, tail);
            *y = f(o, bias.get(o).ok_or(Error::OperandShape)?.wrapping_add(acc))?;
        }
        Ok(())
    }
}
