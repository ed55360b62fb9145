//! The one interpolation kernel both conversion modes share.
//!
//! OpenCV's `remap` with `INTER_LINEAR` on the SDK's float data (power /
//! 255): sample coordinates on a 1/32 grid, weights `(1 − f/32)·(1 − g/32)`
//! … (exact in float32), taps outside the data read 0, and the float sum
//! `((s₀w₀ + s₁w₁) + s₂w₂) + s₃w₃` in OpenCV's order; the SDK returns that
//! float and the u8 pixel is `rint(255·x)`. The exact sum is a multiple of
//! 1/1024, so an integer kernel would agree except at its ties — about 0.9 %
//! of a real scan's pixels (weights of 16/32 and 8/32 are common) — where
//! the float's rounding error decides; so the kernel computes the float,
//! operation for operation, and its result is the SDK's bit for bit. It is
//! branch-free (the rounding is the 1.5·2²³ trick, exact for 0 ≤ x < 2²²),
//! so its cost does not depend on the data.

use super::lut::Sample;

/// Maps the azimuth row below a sample (`row`, possibly −1 or `azimuths − 1`)
/// to the data rows of its two taps. With `crossover`, row −1 is the last
/// row and row `azimuths` is the first (the SDK's wrap); without, they are
/// outside the data and read as zero.
#[inline]
pub(crate) fn tap_rows(row: i32, azimuths: u16, crossover: bool) -> (Option<u16>, Option<u16>) {
    let n = i32::from(azimuths);
    let map = |k: i32| -> Option<u16> {
        if (0..n).contains(&k) {
            u16::try_from(k).ok()
        } else if crossover && k == -1 {
            Some(azimuths - 1)
        } else if crossover && k == n {
            Some(0)
        } else {
            None
        }
    };
    (map(row), map(row + 1))
}

/// `p / 255` in float32 for every power value (the SDK's `data / 255.`).
#[allow(clippy::indexing_slicing)] // const evaluation over 0..256: cannot fail at run time
static POWER: [f32; 256] = {
    let mut t = [0.0f32; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = i as f32 / 255.0;
        i += 1;
    }
    t
};

/// Round to nearest, ties to even, for `0 ≤ x < 2²²` (float32, branch-free).
#[inline]
fn rint_small(x: f32) -> f32 {
    const SHIFT: f32 = 12_582_912.0; // 1.5·2²³: its ulp is 1
    (x + SHIFT) - SHIFT
}

/// Bilinear value of `sample` between azimuth rows `lo` (at `sample.row`)
/// and `hi` (the next row); `None` rows read as zero.
#[inline]
pub(crate) fn bilinear(lo: Option<&[u8]>, hi: Option<&[u8]>, sample: &Sample) -> u8 {
    let bin = (sample.range_q5 >> 5) as usize;
    let fx = (sample.range_q5 & 31) as f32;
    let fy = sample.row_frac as f32;
    let tap = |row: Option<&[u8]>, k: usize| -> f32 {
        let p = row.and_then(|r| r.get(k)).copied().unwrap_or(0);
        // A u8 indexes 256 entries: in bounds.
        POWER.get(usize::from(p)).copied().unwrap_or(0.0)
    };
    let (bx, by) = (fx * (1.0 / 32.0), fy * (1.0 / 32.0));
    let (ax, ay) = (1.0 - bx, 1.0 - by);
    let t = tap(lo, bin) * (ay * ax) + tap(lo, bin + 1) * (ay * bx);
    let t = t + tap(hi, bin) * (by * ax);
    let t = t + tap(hi, bin + 1) * (by * bx);
    // `as` saturates; 255·t ≤ 255 anyway.
    rint_small(255.0 * t) as u8
}
