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

/// One output channel's requantization, decoded once per layer: the
/// accumulator's base (bias and any folded offset term), the Q31
/// multiplier, the left part of the shift as a factor and the right part
/// as the mask of the bits it drops, as [`multiply_by_quantized_multiplier`]
/// and [`rounding_divide_by_pot`] derive them on every call. A kernel that
/// requantizes many outputs per channel reads these 16 bytes instead
/// (about 30 instructions an output on a Cortex-M4, against 45).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct ChannelRequant {
    /// Added to the accumulator first (wrapping).
    pub base: i32,
    multiplier: i32,
    /// `1 << left`, `left` the left part of the shift (`0..=30`).
    scale: i32,
    /// `(1 << right) − 1`, `right` the right part of the shift (`0..=31`).
    mask: u32,
}

impl ChannelRequant {
    /// The channel with accumulator base `base` and (multiplier, shift).
    pub(super) fn new(base: i32, (multiplier, shift): (i32, i32)) -> Self {
        Self {
            base,
            multiplier,
            scale: 1 << shift.clamp(0, 30),
            mask: (1u32 << (-shift).clamp(0, 31)).wrapping_sub(1),
        }
    }

    /// `clamp(MBQM(base + acc) + output_offset)`: the bits of
    /// [`requantize`] with the same base, multiplier and shift.
    #[inline(always)]
    pub(super) fn apply(&self, acc: i32, offset: i32, min: i32, max: i32) -> i8 {
        let x = self.base.wrapping_add(acc).wrapping_mul(self.scale);
        let high = saturating_rounding_doubling_high_mul(x, self.multiplier);
        // The right shift is the mask's bit count (CLZ).
        let right = 32 - self.mask.leading_zeros();
        let q = divide_by_pot_masked(high, right, self.mask);
        clamp_s8(q.wrapping_add(offset), min, max)
    }
}
