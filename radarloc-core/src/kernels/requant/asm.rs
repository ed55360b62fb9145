//! The requantization loops in Armv7E-M assembly (feature `dsp`): the
//! short form of [`ChannelRequant`] on two accumulators at a time, the
//! lane-wise clamp, one channel's output row, and the im2col schedule's
//! two-pixel output loop ([`pairs`]). Without `dsp` the same names exist
//! and do nothing, so the kernels' portable loops requantize every output.
//! The portable arithmetic they must equal bit for bit is in [`super`].

use super::{ChannelRequant, OutputRange};

/// The short form on two accumulators `{x}`, `{y}` of one channel with
/// the output offset folded into `{rnd}` (registers `{base}` = the base,
/// `{mult}` = M0, `{right}` = the right shift, `{h}` scratch):
/// `h = SMMULR(2·(base + a), M0)`, `q = (h + round' − [h < 0]) >> right`,
/// saturated to `i8`, then both bytes in one halfword of `{x}`.
#[cfg(all(feature = "dsp", target_arch = "arm"))]
macro_rules! short_pair {
    () => {
        concat!(
            "add {x}, {base}, {x}, lsl #1\n",
            "smmulr {h}, {x}, {mult}\n",
            "add {x}, {h}, {rnd}\n",
            "add {x}, {x}, {h}, asr #31\n",
            "asr {x}, {x}, {right}\n",
            "ssat {x}, #8, {x}\n",
            "add {y}, {base}, {y}, lsl #1\n",
            "smmulr {h}, {y}, {mult}\n",
            "add {y}, {h}, {rnd}\n",
            "add {y}, {y}, {h}, asr #31\n",
            "asr {y}, {y}, {right}\n",
            "ssat {y}, #8, {y}\n",
            "bfi {x}, {y}, #8, #8\n",
        )
    };
}

/// One value of the affine loop ([`ChannelRequant::requantize_scaled`]):
/// `$op` (`smlatb` or `smlatt`: the weight in `{wr}`'s top half times
/// `$lane`'s bottom or top halfword, plus `{base}`) into `$v`, then the
/// short form as in [`short_pair`]: `SMMULR`, rounding and sign terms,
/// `ASR` by `{wr}`'s low byte, `SSAT` to `i8`; `{h}` scratch.
#[cfg(all(feature = "dsp", target_arch = "arm"))]
macro_rules! scaled_value {
    ($op:literal, $v:literal, $lane:literal) => {
        concat!(
            $op,
            " ",
            $v,
            ", {wr}, ",
            $lane,
            ", {base}\n",
            "smmulr {h}, ",
            $v,
            ", {mult}\n",
            "add ",
            $v,
            ", {h}, {rnd}\n",
            "add ",
            $v,
            ", ",
            $v,
            ", {h}, asr #31\n",
            "asr ",
            $v,
            ", ",
            $v,
            ", {wr}\n",
            "ssat ",
            $v,
            ", #8, ",
            $v,
            "\n",
        )
    };
}

/// Both bytes of `{x}` clamped lane-wise to `[min, max]` (registers holding
/// the limit in bytes 0 and 1): the max, then the min, `{h}` scratch.
#[cfg(all(feature = "dsp", target_arch = "arm"))]
macro_rules! clamp_pair {
    ($min:literal, $max:literal) => {
        concat!(
            "ssub8 {h}, {x}, ",
            $min,
            "\n",
            "sel {x}, {x}, ",
            $min,
            "\n",
            "ssub8 {h}, {x}, ",
            $max,
            "\n",
            "sel {x}, ",
            $max,
            ", {x}\n",
        )
    };
}

/// The two-pixel output loop of the im2col schedule in assembly: every
/// channel's pair of accumulators requantized in the short form and stored
/// as one halfword (13.5 instructions an output on a Cortex-M4, against
/// ~30 for the compiled loop, which spilled the layer's constants).
#[cfg(all(feature = "dsp", target_arch = "arm"))]
#[allow(unsafe_code)] // one loop of loads, DSP arithmetic and halfword stores
pub(in crate::kernels) mod pairs {
    use super::super::{ChannelRequant, OutputRange};
    use core::arch::asm;

    /// A layer's channels with the output offset folded in
    /// ([`ChannelRequant::fold_offset`]): only [`requantize`] and the
    /// short form with a zero offset ([`PairTable::rest_range`]) may use
    /// them.
    pub(in crate::kernels) struct PairTable<'a> {
        channels: &'a [ChannelRequant],
        min2: u32,
        max2: u32,
    }

    impl<'a> PairTable<'a> {
        /// Folds `range`'s offset into every channel; `None` (nothing
        /// changed) if one does not allow it.
        pub(in crate::kernels) fn new(
            channels: &'a mut [ChannelRequant],
            range: &OutputRange,
        ) -> Option<Self> {
            if !channels
                .iter()
                .all(|c| c.folded_round(range.offset).is_some())
            {
                return None;
            }
            for c in channels.iter_mut() {
                c.fold_offset(range.offset);
            }
            Some(Self {
                channels,
                min2: range.min2,
                max2: range.max2,
            })
        }

        /// The channels, for the outputs [`requantize`] does not take.
        pub(in crate::kernels) fn channels(&self) -> &[ChannelRequant] {
            self.channels
        }

        /// The range those outputs requantize with: the offset is folded.
        pub(in crate::kernels) fn rest_range(&self) -> OutputRange {
            OutputRange {
                offset: 0,
                min: self.min2 as u8 as i8 as i32,
                max: self.max2 as u8 as i8 as i32,
                min2: self.min2,
                max2: self.max2,
            }
        }
    }

    /// Channel `c < lanes.len()` (and `< table` channels): its two
    /// accumulators `lanes[c]` into `out[c·plane + p]` and the byte after
    /// it. `false` (nothing written) if an operand is short.
    pub(in crate::kernels) fn requantize(
        table: &PairTable<'_>,
        lanes: &[[i32; 2]],
        out: &mut [i8],
        p: usize,
        plane: usize,
    ) -> bool {
        let n = lanes.len();
        let fits = n
            .checked_sub(1)
            .and_then(|last| last.checked_mul(plane))
            .and_then(|at| at.checked_add(p + 2))
            .is_some_and(|end| end <= out.len());
        if n == 0 || n > table.channels.len() || !fits {
            return false;
        }
        let ch = table.channels.as_ptr();
        // SAFETY: reads `n` channel records (16 bytes each, `repr(C)`:
        // base at 0, multiplier 4, round 8, right 13) and `n` lane pairs
        // (8 bytes, word-aligned), all inside their slices (`n` checked
        // against both); writes the halfword at `c·plane + p` for
        // `c < n`, inside `out` (the last one ends at
        // `(n − 1)·plane + p + 2 ≤ out.len()`, checked). STRH may be
        // unaligned on Armv7E-M / Armv8-M Mainline. The two limit words
        // are kept in 8 bytes of stack the block allocates and frees (no
        // calls in between). Flags are clobbered (SSUB8 sets GE).
        unsafe {
            asm!(
                "sub sp, sp, #8",
                "strd {x}, {y}, [sp]",
                "2:",
                "ldrd {base}, {mult}, [{ch}], #16",
                "ldr {rnd}, [{ch}, #-8]",
                "ldrb {right}, [{ch}, #-3]",
                "lsl {base}, {base}, #1",
                "ldrd {x}, {y}, [{acc}], #8",
                short_pair!(),
                "ldrd {base}, {mult}, [sp]",
                clamp_pair!("{base}", "{mult}"),
                "strh {x}, [{out}]",
                "add {out}, {out}, {plane}",
                "cmp {ch}, {end}",
                "bne 2b",
                "add sp, sp, #8",
                ch = inout(reg) ch => _,
                end = in(reg) ch.wrapping_add(n),
                acc = inout(reg) lanes.as_ptr() => _,
                out = inout(reg) out.as_mut_ptr().wrapping_add(p) => _,
                plane = in(reg) plane,
                base = out(reg) _,
                mult = out(reg) _,
                rnd = out(reg) _,
                right = out(reg) _,
                x = inout(reg) table.min2 => _,
                y = inout(reg) table.max2 => _,
                h = out(reg) _,
            );
        }
        true
    }
}

#[cfg(all(feature = "dsp", target_arch = "arm"))]
#[allow(unsafe_code)] // one loop of loads, DSP arithmetic and halfword stores
impl ChannelRequant {
    /// One channel's output row in the short form: lanes `lane`,
    /// `lane + 1` of each block (two adjacent pixels) into two bytes of
    /// `out`, for `min(out.len() / 2, blocks.len())` blocks. `false`
    /// (nothing written) unless the channel allows the folded form
    /// ([`ChannelRequant::folded_round`]) and `lane ≤ 2`.
    #[inline(always)]
    pub(in crate::kernels) fn requantize_row(
        &self,
        range: &OutputRange,
        blocks: &[[i32; 4]],
        lane: usize,
        out: &mut [i8],
    ) -> bool {
        let n = (out.len() / 2).min(blocks.len());
        let Some(round) = self.folded_round(range.offset) else {
            return false;
        };
        if n == 0 || lane > 2 {
            return n == 0;
        }
        let acc = blocks.as_ptr().cast::<i32>().wrapping_add(lane);
        // SAFETY: lanes `lane`, `lane + 1` (≤ 3, checked) of the first
        // `n ≤ blocks.len()` blocks are `n` word-aligned pairs 16 bytes
        // apart, and `out` has `2·n` bytes.
        unsafe { self.pairs_short::<16>(round, range, acc, n, out.as_mut_ptr()) };
        true
    }

    /// The short-form loop of both rows: `n ≥ 1` accumulator pairs, each
    /// `STEP` bytes after the previous one, into `2·n` bytes at `dst` (10.5
    /// instructions an output on a Cortex-M4, the channel's constants in
    /// registers), `round` the channel's rounding term with the output
    /// offset folded in.
    ///
    /// # Safety
    ///
    /// `n ≥ 1` (the loop tests at its end); `acc` points at `n` readable,
    /// word-aligned pairs of `i32`s `STEP` bytes apart; `dst` at `2·n`
    /// writable bytes.
    #[inline(always)]
    unsafe fn pairs_short<const STEP: usize>(
        &self,
        round: i32,
        range: &OutputRange,
        acc: *const i32,
        n: usize,
        dst: *mut i8,
    ) {
        // SAFETY: the caller's contract covers every LDRD (word-aligned,
        // post-increment STEP) and every STRH (`2·n` bytes; STRH may be
        // unaligned on Armv7E-M / Armv8-M Mainline). No stack; flags
        // clobbered (SSUB8 sets GE).
        unsafe {
            core::arch::asm!(
                "2:",
                "ldrd {x}, {y}, [{acc}], #{step}",
                short_pair!(),
                clamp_pair!("{min2}", "{max2}"),
                "strh {x}, [{out}], #2",
                "cmp {out}, {end}",
                "bne 2b",
                acc = inout(reg) acc => _,
                out = inout(reg) dst => _,
                end = in(reg) dst.wrapping_add(2 * n),
                base = in(reg) self.base.wrapping_shl(1),
                mult = in(reg) self.multiplier,
                rnd = in(reg) round,
                right = in(reg) u32::from(self.right),
                min2 = in(reg) range.min2,
                max2 = in(reg) range.max2,
                x = out(reg) _,
                y = out(reg) _,
                h = out(reg) _,
                step = const STEP,
                options(nostack)
            );
        }
    }

    /// One channel's output run in the short form: accumulators `acc`
    /// (contiguous, two at a time) into `min(out.len(), acc.len()) / 2`
    /// pairs of bytes of `out`, with `round` the channel's
    /// [`ChannelRequant::folded_round`] for `range`'s offset (the caller
    /// decoded it once): the loop of [`ChannelRequant::requantize_row`]
    /// over a plain row. Always `true` (written) with `dsp`.
    #[inline(always)]
    pub(super) fn requantize_run_dsp(
        &self,
        round: i32,
        range: &OutputRange,
        acc: &[i32],
        out: &mut [i8],
    ) -> bool {
        let n = out.len().min(acc.len()) / 2;
        if n == 0 {
            return true;
        }
        // SAFETY: the first `2·n ≤ acc.len()` accumulators are `n`
        // word-aligned pairs 8 bytes apart, and `out` has `2·n` bytes.
        unsafe { self.pairs_short::<8>(round, range, acc.as_ptr(), n, out.as_mut_ptr()) };
        true
    }
}

#[cfg(all(feature = "dsp", target_arch = "arm"))]
#[allow(unsafe_code)] // one loop of word loads, DSP arithmetic and word stores
impl ChannelRequant {
    /// The affine kernel's plane in the short form: `y[i] =
    /// clamp(MBQM(base + w·x[i]) + offset)` for the first
    /// `min(x.len(), y.len())` rounded down to a multiple of 4 values,
    /// four a turn (9.5 instructions an output on a Cortex-M4). Returns
    /// how many it wrote: 0 unless the channel allows the folded form
    /// ([`ChannelRequant::folded_round`]).
    ///
    /// Per four inputs one `LDR`, two `SXTB16`s (`x0, x2` and `x1, x3`
    /// as halfwords), then per value `SMLATx` (`2·base + 2w·x`, the
    /// short form's `x` with its doubling folded into the weight),
    /// `SMMULR`, the rounding and sign terms, `ASR`, `SSAT`; the four
    /// bytes packed and clamped lane-wise at once. The weight `2w` rides
    /// in the shift register's top half (`ASR` reads only its low byte),
    /// so the loop fits in twelve registers.
    #[inline(always)]
    pub(super) fn requantize_scaled_dsp(
        &self,
        range: &OutputRange,
        w: i8,
        x: &[i8],
        y: &mut [i8],
    ) -> usize {
        let n = x.len().min(y.len()) / 4 * 4;
        let Some(round) = self.folded_round(range.offset) else {
            return 0;
        };
        if n == 0 {
            return 0;
        }
        let weight_right = (u32::from((2 * i16::from(w)) as u16) << 16) | u32::from(self.right);
        let spread = |two: u32| two | two << 16;
        // SAFETY: reads `n` bytes of `x` and writes `n` bytes of `y`
        // (`n ≤ min(x.len(), y.len())`, a multiple of 4, ≥ 4: the loop
        // tests at its end), a word at a time; LDR and STR may be
        // unaligned on Armv7E-M / Armv8-M Mainline. The two limit words
        // are kept in 8 bytes of stack the block allocates and frees (no
        // calls in between). Flags are clobbered (SSUB8 sets GE).
        unsafe {
            core::arch::asm!(
                "sub sp, sp, #8",
                "strd {e}, {o}, [sp]",
                "2:",
                "ldr {b}, [{src}], #4",
                "sxtb16 {e}, {b}",
                "sxtb16 {o}, {b}, ror #8",
                scaled_value!("smlatb", "{a}", "{e}"),
                scaled_value!("smlatb", "{b}", "{o}"),
                "bfi {a}, {b}, #8, #8",
                scaled_value!("smlatt", "{b}", "{e}"),
                "bfi {a}, {b}, #16, #8",
                scaled_value!("smlatt", "{b}", "{o}"),
                "bfi {a}, {b}, #24, #8",
                "ldrd {h}, {b}, [sp]",
                "ssub8 {e}, {a}, {h}",
                "sel {a}, {a}, {h}",
                "ssub8 {e}, {a}, {b}",
                "sel {a}, {b}, {a}",
                "str {a}, [{dst}], #4",
                "cmp {dst}, {end}",
                "bne 2b",
                "add sp, sp, #8",
                src = inout(reg) x.as_ptr() => _,
                dst = inout(reg) y.as_mut_ptr() => _,
                end = in(reg) y.as_mut_ptr().wrapping_add(n),
                base = in(reg) self.base.wrapping_shl(1),
                mult = in(reg) self.multiplier,
                rnd = in(reg) round,
                wr = in(reg) weight_right,
                e = inout(reg) spread(range.min2) => _,
                o = inout(reg) spread(range.max2) => _,
                a = out(reg) _,
                b = out(reg) _,
                h = out(reg) _,
            );
        }
        n
    }
}

#[cfg(not(all(feature = "dsp", target_arch = "arm")))]
impl ChannelRequant {
    /// No assembly without the `dsp` feature: 0, nothing written.
    #[inline(always)]
    pub(super) fn requantize_scaled_dsp(
        &self,
        _: &OutputRange,
        _: i8,
        _: &[i8],
        _: &mut [i8],
    ) -> usize {
        0
    }

    /// No assembly without the `dsp` feature: `false`, nothing written.
    #[inline(always)]
    pub(in crate::kernels) fn requantize_row(
        &self,
        _: &OutputRange,
        _: &[[i32; 4]],
        _: usize,
        _: &mut [i8],
    ) -> bool {
        false
    }

    /// No assembly without the `dsp` feature: `false`, nothing written.
    #[inline(always)]
    pub(super) fn requantize_run_dsp(
        &self,
        _: i32,
        _: &OutputRange,
        _: &[i32],
        _: &mut [i8],
    ) -> bool {
        false
    }
}

/// Without the `dsp` feature there is no assembly loop: a table is never
/// built, and the kernels' portable loops requantize every output.
#[cfg(not(all(feature = "dsp", target_arch = "arm")))]
pub(in crate::kernels) mod pairs {
    use super::super::{ChannelRequant, OutputRange};

    /// Never constructed (uninhabited) without the `dsp` feature.
    pub(in crate::kernels) enum PairTable<'a> {
        #[allow(dead_code)] // uninhabited: the lifetime's only carrier
        Never(core::convert::Infallible, &'a ()),
    }

    impl<'a> PairTable<'a> {
        /// Always `None`.
        pub(in crate::kernels) fn new(
            _: &'a mut [ChannelRequant],
            _: &OutputRange,
        ) -> Option<Self> {
            None
        }

        pub(in crate::kernels) fn channels(&self) -> &[ChannelRequant] {
            match *self {
                Self::Never(never, _) => match never {},
            }
        }

        pub(in crate::kernels) fn rest_range(&self) -> OutputRange {
            match *self {
                Self::Never(never, _) => match never {},
            }
        }
    }

    pub(in crate::kernels) fn requantize(
        table: &PairTable<'_>,
        _: &[[i32; 2]],
        _: &mut [i8],
        _: usize,
        _: usize,
    ) -> bool {
        match *table {
            PairTable::Never(never, _) => match never {},
        }
    }
}
