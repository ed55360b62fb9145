//! gemmlowp / TFLite fixed-point requantization.

/// gemmlowp `SaturatingRoundingDoublingHighMul`: `round(a·b / 2³¹)`, the one
/// overflowing case (`i32::MIN²`) saturated.
///
/// gemmlowp nudges by `2³⁰` or `1 − 2³⁰` by sign and truncates toward
/// zero; both halves of that round ties toward +∞, which is one floor:
/// `(a·b + 2³⁰) >> 31` for every product. On a Cortex-M4 that is `SMULL`
/// and four ALU instructions, against a dozen for the two-sided form.
#[inline(always)]
pub fn saturating_rounding_doubling_high_mul(a: i32, b: i32) -> i32 {
    if a == i32::MIN && b == i32::MIN {
        return i32::MAX;
    }
    // |a·b| ≤ 2⁶², so the sum does not overflow and the quotient fits
    // in i32 (the one case that would not returned above).
    ((i64::from(a) * i64::from(b) + (1 << 30)) >> 31) as i32
}

/// gemmlowp `RoundingDivideByPOT`: `x / 2^exponent` rounded half away from
/// zero; `exponent` in `0..=31` (larger exponents are treated as 31).
///
/// All in 32 bits (`mask < 2³²`, `threshold ≤ 2³⁰ + 1`): the i64 form this
/// replaced computed the same values with 64-bit shifts, some 15
/// instructions more per output on a Cortex-M4, on every requantization.
#[inline(always)]
pub fn rounding_divide_by_pot(x: i32, exponent: i32) -> i32 {
    let e = exponent.clamp(0, 31) as u32;
    divide_by_pot_masked(x, e, (1u32 << e).wrapping_sub(1))
}

/// [`rounding_divide_by_pot`] by `e` (`0..=31`) with its `mask`,
/// `(1 << e) − 1`, given: the remainder is compared with half the mask,
/// plus one below zero.
#[inline(always)]
fn divide_by_pot_masked(x: i32, e: u32, mask: u32) -> i32 {
    let remainder = (x as u32) & mask;
    let threshold = (mask >> 1) + u32::from(x < 0);
    (x >> e) + i32::from(remainder > threshold)
}

/// TFLite `MultiplyByQuantizedMultiplier`: `x·m·2^(shift−31)`, rounded; the
/// left part of the shift wraps in 32 bits (the blob validator keeps shifts
/// in [−31, 30]).
#[inline(always)]
pub fn multiply_by_quantized_multiplier(x: i32, multiplier: i32, shift: i32) -> i32 {
    let left = shift.clamp(0, 30);
    let right = (-shift).clamp(0, 31);
    rounding_divide_by_pot(
        saturating_rounding_doubling_high_mul(x.wrapping_mul(1 << left), multiplier),
        right,
    )
}

/// `sum / count` rounded half away from zero (TFLite's average pool);
/// 0 for `count <= 0`.
#[inline(always)]
pub fn rounded_mean(sum: i32, count: i32) -> i32 {
    if count <= 0 {
        return 0;
    }
    let half = count / 2;
    let biased = if sum > 0 {
        sum.wrapping_add(half)
    } else {
        sum.wrapping_sub(half)
    };
    biased / count
}

/// Requantizes an accumulator: `clamp(MBQM(acc) + output_offset)`.
#[inline(always)]
pub(super) fn requantize(
    acc: i32,
    multiplier: i32,
    shift: i32,
    offset: i32,
    min: i32,
    max: i32,
) -> i8 {
    clamp_s8(
        multiply_by_quantized_multiplier(acc, multiplier, shift).wrapping_add(offset),
        min,
        max,
    )
}

/// Clamps into `[min, max]` (a sub-range of i8) and narrows.
#[inline(always)]
pub(super) fn clamp_s8(v: i32, min: i32, max: i32) -> i8 {
    v.max(min).min(max).clamp(-128, 127) as i8
}

/// Largest accumulator magnitude, times `2^left`, for which
/// [`ChannelRequant`]'s short form is exact: `2^29` keeps `2·x` and the
/// rounding sum below `2³¹`.
const SHORT_FORM_LIMIT: i64 = 1 << 29;

/// One output channel's requantization, decoded once per layer: the
/// accumulator's base (bias and any folded offset term), the Q31
/// multiplier and the two parts of the shift, and whether the short form
/// applies (it does for every MICRO layer).
///
/// The short form: when the accumulator `x` (base included) is known to
/// satisfy `|x|·2^left < 2²⁹`, no step of TFLite's arithmetic can wrap, and
///
/// - `SaturatingRoundingDoublingHighMul(x·2^left, M0)` is
///   `⌊(2·x·2^left·M0 + 2³¹) / 2³²⌋`, one `SMMULR` (the saturating case
///   needs `M0 = i32::MIN`, and multipliers are validated non-negative);
/// - `RoundingDivideByPOT(h, e)` for `e ≥ 1` is `(h + 2^(e−1) − [h < 0]) >> e`:
///   with `h = q·2^e + r`, both add one to `q` exactly when
///   `r ≥ 2^(e−1) + [h < 0]`, and `|h| < 2²⁹` keeps the sum in range.
///
/// About 10 instructions an output on a Cortex-M4 before the clamp,
/// against 25 for the general form ([`ChannelRequant::apply`] takes it when
/// the bound does not hold, e.g. a blob with huge biases).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C)] // field offsets read by `pairs::requantize` (0, 4, 8, 13)
pub(super) struct ChannelRequant {
    /// Added to the accumulator first (wrapping).
    pub base: i32,
    multiplier: i32,
    /// Short form: `2^(right − 1)`, or 0 for `right = 0`.
    pub(super) round: i32,
    /// The left part of the shift (`0..=30`).
    left: u8,
    /// The right part of the shift (`0..=31`).
    pub(super) right: u8,
    /// Short form: `0xff` (as `i8`, −1: keep the sign correction) for
    /// `right ≥ 1`, 0 for `right = 0`.
    sign_mask: u8,
    /// Whether the short form is exact for this channel.
    short: bool,
}

impl ChannelRequant {
    /// The channel with accumulator base `base` and (multiplier, shift),
    /// for accumulators `base + Σ` with `|Σ| ≤ sum_bound` (what the
    /// kernel's operand ranges allow).
    pub(super) fn new(base: i32, (multiplier, shift): (i32, i32), sum_bound: u32) -> Self {
        let left = shift.clamp(0, 30) as u8;
        let right = (-shift).clamp(0, 31) as u8;
        let bound = (i64::from(base).abs() + i64::from(sum_bound)) << left;
        Self {
            base,
            multiplier,
            round: if right == 0 { 0 } else { 1 << (right - 1) },
            left,
            right,
            sign_mask: if right == 0 { 0 } else { 0xff },
            short: multiplier >= 0 && bound < SHORT_FORM_LIMIT,
        }
    }

    /// Folds the layer's output `offset` into the rounding term of the
    /// short form (`(h + round + offset·2^right) >> right` is
    /// `((h + round) >> right) + offset` exactly), for
    /// [`pairs::PairTable`]; `false` (unchanged) unless the channel allows
    /// that table's form: short, no left shift, a right shift, and the
    /// folded sum within `i32` for every `|h| < 2²⁹`.
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    fn fold_offset(&mut self, offset: i32) -> bool {
        match self.folded_round(offset) {
            Some(round) => {
                self.round = round;
                true
            }
            None => false,
        }
    }

    /// The rounding term [`ChannelRequant::fold_offset`] would store.
    #[cfg_attr(not(all(feature = "dsp", target_arch = "arm")), allow(dead_code))] // and tests
    pub(super) fn folded_round(&self, offset: i32) -> Option<i32> {
        let folded = i64::from(self.round) + (i64::from(offset) << self.right);
        let fits = folded.abs() + SHORT_FORM_LIMIT + 1 < 1 << 31;
        (self.short && self.left == 0 && self.right >= 1 && fits).then_some(folded as i32)
    }

    /// The short form's terms with the output offset folded into the
    /// rounding term, for a loop over accumulators that keeps `x` itself:
    /// `q = (SMMULR(x, M0) + round − [h < 0]·sign) >> right + offset` is
    /// `(SMMULR(x, M0) + folded.round − [h < 0]·sign) >> right` for
    /// `x = (base + acc)·2^(left + 1)`. `None` unless the channel is short
    /// and the folded sum stays within `i32` for every `|h| < 2²⁹`.
    #[cfg_attr(not(all(feature = "dsp", target_arch = "arm")), allow(dead_code))]
    pub(super) fn folded_terms(&self, offset: i32) -> Option<FoldedTerms> {
        let folded = i64::from(self.round) + (i64::from(offset) << self.right);
        let fits = folded.abs() + SHORT_FORM_LIMIT + 1 < 1 << 31;
        (self.short && fits).then_some(FoldedTerms {
            base: self.base,
            x_shift: u32::from(self.left) + 1,
            multiplier: self.multiplier,
            round: folded as i32,
            right: u32::from(self.right),
            sign: self.sign_mask != 0,
        })
    }

    /// Whether [`ChannelRequant::apply`] takes the short form.
    #[inline(always)]
    pub(super) fn is_short(&self) -> bool {
        self.short
    }

    /// `clamp(MBQM(base + acc) + output_offset)`: the bits of
    /// [`requantize`] with the same base, multiplier and shift, in the form
    /// the channel allows.
    #[cfg(test)]
    pub(super) fn apply(&self, acc: i32, offset: i32, min: i32, max: i32) -> i8 {
        let q = if self.short {
            self.scaled_short(acc)
        } else {
            self.scaled_general(acc)
        };
        clamp_s8(q.wrapping_add(offset), min, max)
    }

    /// Two accumulators of this channel, each as [`ChannelRequant::apply`]
    /// gives it: in the short form if `SHORT` (the caller has checked
    /// [`ChannelRequant::is_short`] for every channel of its loop; on one
    /// that does not allow it the result is wrong, though never undefined),
    /// else in the general form.
    #[inline(always)]
    pub(super) fn pair_as<const SHORT: bool>(
        &self,
        a: i32,
        b: i32,
        range: &OutputRange,
    ) -> [i8; 2] {
        if SHORT {
            range.clamp_pair(self.scaled_short(a), self.scaled_short(b))
        } else {
            range.clamp_pair(self.scaled_general(a), self.scaled_general(b))
        }
    }

    /// `MBQM(base + acc)` in the short form.
    #[inline(always)]
    fn scaled_short(&self, acc: i32) -> i32 {
        let x = self
            .base
            .wrapping_add(acc)
            .wrapping_shl(u32::from(self.left) + 1);
        let h = rounding_high_mul(x, self.multiplier);
        let sign = (h >> 31) & i32::from(self.sign_mask as i8);
        h.wrapping_add(self.round).wrapping_add(sign) >> self.right
    }

    /// `MBQM(base + acc)` in the general form.
    #[inline(always)]
    fn scaled_general(&self, acc: i32) -> i32 {
        let x = self
            .base
            .wrapping_add(acc)
            .wrapping_shl(u32::from(self.left));
        let high = saturating_rounding_doubling_high_mul(x, self.multiplier);
        let e = u32::from(self.right);
        divide_by_pot_masked(high, e, (1u32 << e).wrapping_sub(1))
    }
}

/// [`ChannelRequant::folded_terms`].
#[derive(Clone, Copy, Debug)]
#[cfg_attr(not(all(feature = "dsp", target_arch = "arm")), allow(dead_code))]
pub(super) struct FoldedTerms {
    /// The accumulator's base.
    pub base: i32,
    /// `x = (base + acc) << x_shift`.
    pub x_shift: u32,
    /// M0 (non-negative).
    pub multiplier: i32,
    /// `2^(right − 1)` (or 0) plus `offset·2^right`.
    pub round: i32,
    /// The right shift.
    pub right: u32,
    /// Whether negative `h` subtract one (`right ≥ 1`).
    pub sign: bool,
}

/// A layer's output offset and activation range, for requantizing two
/// outputs at once ([`ChannelRequant::pair_as`]): with the `dsp` feature
/// the two clamps are one byte-wise max and min on a packed halfword.
#[derive(Clone, Copy, Debug)]
pub(super) struct OutputRange {
    offset: i32,
    #[cfg_attr(all(feature = "dsp", target_arch = "arm"), allow(dead_code))]
    // the lanes' copies are used
    min: i32,
    #[cfg_attr(all(feature = "dsp", target_arch = "arm"), allow(dead_code))]
    max: i32,
    /// `min` in bytes 0 and 1.
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    min2: u32,
    /// `max` in bytes 0 and 1.
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    max2: u32,
}

impl OutputRange {
    /// The range of `offset` and `[min, max]` (narrowed into `i8`'s).
    pub(super) fn new(offset: i32, min: i32, max: i32) -> Self {
        let (min, max) = (min.clamp(-128, 127), max.clamp(-128, 127));
        Self {
            offset,
            min,
            max,
            #[cfg(all(feature = "dsp", target_arch = "arm"))]
            min2: u32::from(min as u8) * 0x0101,
            #[cfg(all(feature = "dsp", target_arch = "arm"))]
            max2: u32::from(max as u8) * 0x0101,
        }
    }

    /// The output offset this range adds before it clamps.
    pub(super) fn offset(&self) -> i32 {
        self.offset
    }

    /// `[clamp(a + offset), clamp(b + offset)]`, as [`clamp_s8`] would.
    #[inline(always)]
    fn clamp_pair(&self, a: i32, b: i32) -> [i8; 2] {
        let a = a.wrapping_add(self.offset);
        let b = b.wrapping_add(self.offset);
        #[cfg(all(feature = "dsp", target_arch = "arm"))]
        {
            // Saturated to i8 first, so a lane's byte is its value.
            let packed =
                u32::from(a.clamp(-128, 127) as u8) | u32::from(b.clamp(-128, 127) as u8) << 8;
            let [lo, hi, ..] =
                super::dsp::min_s8x4(super::dsp::max_s8x4(packed, self.min2), self.max2)
                    .to_le_bytes();
            [lo as i8, hi as i8]
        }
        #[cfg(not(all(feature = "dsp", target_arch = "arm")))]
        {
            [
                clamp_s8(a, self.min, self.max),
                clamp_s8(b, self.min, self.max),
            ]
        }
    }
}

mod asm;
#[cfg(all(feature = "mve", target_arch = "arm"))]
mod mve;
pub(super) use asm::pairs;

impl ChannelRequant {
    /// One channel's accumulators `acc` into `out` in the short form, with
    /// `round` its [`ChannelRequant::folded_round`] for `range`'s offset
    /// (the caller decoded it once): Helium with the `mve` feature, four
    /// outputs a vector, else the `dsp` loop, two at a time
    /// (`min(out.len(), acc.len()) / 2` pairs). `false` (nothing written)
    /// where neither runs: the kernels' portable loops take it.
    #[inline(always)]
    pub(super) fn requantize_run(
        &self,
        round: i32,
        range: &OutputRange,
        acc: &[i32],
        out: &mut [i8],
    ) -> bool {
        #[cfg(all(feature = "mve", target_arch = "arm"))]
        if mve::requantize_run(self, round, range, acc, out) {
            return true;
        }
        self.requantize_run_dsp(round, range, acc, out)
    }

    /// The affine kernel's plane in the short form, `y[i] =
    /// clamp(MBQM(base + w·x[i]) + offset)`: Helium with `mve` (every
    /// value), else the `dsp` loop (four at a time). Returns how many it
    /// wrote, from the start: 0 where neither runs or the channel does not
    /// allow the folded form ([`ChannelRequant::folded_round`]).
    #[inline(always)]
    pub(super) fn requantize_scaled(
        &self,
        range: &OutputRange,
        w: i8,
        x: &[i8],
        y: &mut [i8],
    ) -> usize {
        #[cfg(all(feature = "mve", target_arch = "arm"))]
        if let Some(done) = mve::requantize_scaled(self, range, w, x, y) {
            return done;
        }
        self.requantize_scaled_dsp(range, w, x, y)
    }

    /// The three-group mean in the short form, `out[i] = clamp(MBQM(base +
    /// a[i] + b[i] + c[i]) + offset)`, with Helium (`mve`): how many it
    /// wrote from the start, or `None` where it does not run (the caller's
    /// loops take it).
    #[inline(always)]
    pub(super) fn requantize_sum3(
        &self,
        range: &OutputRange,
        groups: [&[i8]; 3],
        out: &mut [i8],
    ) -> Option<usize> {
        #[cfg(all(feature = "mve", target_arch = "arm"))]
        return mve::requantize_sum3(self, range, groups, out);
        #[cfg(not(all(feature = "mve", target_arch = "arm")))]
        {
            let _ = (range, groups, out);
            None
        }
    }
}

/// `⌊(a·b + 2³¹) / 2³²⌋`: the high word of the product, rounded (`SMMULR`
/// with the core's `dsp` feature on Arm).
#[inline(always)]
fn rounding_high_mul(a: i32, b: i32) -> i32 {
    #[cfg(all(feature = "dsp", target_arch = "arm"))]
    {
        super::dsp::smmulr(a, b)
    }
    #[cfg(not(all(feature = "dsp", target_arch = "arm")))]
    {
        ((i64::from(a) * i64::from(b) + (1 << 31)) >> 32) as i32
    }
}
