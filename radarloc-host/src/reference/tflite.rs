//! TFLite's fixed-point arithmetic, written from the TFLite reference
//! kernels (gemmlowp's `SaturatingRoundingDoublingHighMul`,
//! `RoundingDivideByPOT`, `QuantizeMultiplier`). This is the host's own
//! copy, independent of the core's kernels, so that conformance tests
//! compare two implementations.

/// Q31 multiplier and shift (positive = left) with `m·2^(shift−31) ≈ real`.
pub fn quantize_multiplier(real: f64) -> (i32, i32) {
    if real == 0.0 || !real.is_finite() {
        return (0, 0);
    }
    let (q, mut shift) = libm::frexp(real);
    let mut q_fixed = (q * f64::from(1u32 << 31)).round() as i64;
    if q_fixed == 1i64 << 31 {
        q_fixed /= 2;
        shift += 1;
    }
    if shift < -31 {
        return (0, 0);
    }
    (q_fixed as i32, shift)
}

/// gemmlowp `SaturatingRoundingDoublingHighMul`.
pub fn saturating_rounding_doubling_high_mul(a: i32, b: i32) -> i32 {
    if a == i32::MIN && b == i32::MIN {
        return i32::MAX;
    }
    let ab = i64::from(a) * i64::from(b);
    let nudge: i64 = if ab >= 0 { 1 << 30 } else { 1 - (1 << 30) };
    ((ab + nudge) / (1i64 << 31)) as i32
}

/// gemmlowp `RoundingDivideByPOT` (round half away from zero), exponent 0..=31.
pub fn rounding_divide_by_pot(x: i32, exponent: i32) -> i32 {
    let mask = (1i64 << exponent) - 1;
    let remainder = i64::from(x) & mask;
    let threshold = (mask >> 1) + i64::from(x < 0);
    (x >> exponent) + i32::from(remainder > threshold)
}

/// TFLite `MultiplyByQuantizedMultiplier`: `x·2^left` wraps (as in C on
/// two's-complement targets; the blob validator bounds shifts).
pub fn multiply_by_quantized_multiplier(x: i32, multiplier: i32, shift: i32) -> i32 {
    let left = shift.max(0);
    let right = (-shift).max(0);
    rounding_divide_by_pot(
        saturating_rounding_doubling_high_mul(x.wrapping_mul(1 << left), multiplier),
        right,
    )
}

/// TFLite average-pool rounding: `sum / count`, half away from zero.
pub fn rounded_mean(sum: i32, count: i32) -> i32 {
    if sum > 0 {
        (sum + count / 2) / count
    } else {
        (sum - count / 2) / count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn multipliers_round_trip() {
        for real in [0.5, 0.75, 1.0, 1.5, 0.0003, 123.4] {
            let (m, s) = quantize_multiplier(real);
            let back = f64::from(m) * 2f64.powi(s - 31);
            assert!((back - real).abs() <= real * 1e-9, "{real}: {m} {s}");
        }
        // ×1.0 is exact on every input.
        let (m, s) = quantize_multiplier(1.0);
        for x in [-255, -1, 0, 1, 77, 255] {
            assert_eq!(multiply_by_quantized_multiplier(x, m, s), x);
        }
    }

    #[test]
    fn rounding_divide_rounds_half_away() {
        assert_eq!(rounding_divide_by_pot(5, 1), 3);
        assert_eq!(rounding_divide_by_pot(-5, 1), -3);
        assert_eq!(rounding_divide_by_pot(4, 1), 2);
        assert_eq!(rounding_divide_by_pot(-7, 2), -2);
        assert_eq!(rounded_mean(-6, 4), -2);
        assert_eq!(rounded_mean(6, 4), 2);
        assert_eq!(rounded_mean(5, 4), 1);
    }
}
