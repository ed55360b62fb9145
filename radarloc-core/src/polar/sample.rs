//! The one interpolation kernel both conversion modes share.
//!
//! OpenCV's `remap` with `INTER_LINEAR` on u8 data (what the Oxford SDK
//! calls): sample coordinates on a 1/32 grid, bilinear weights
//! `(32 − f)·(32 − g)` … summing to 1024, taps outside the data read 0,
//! result `(Σ w·p + 512) >> 10`. (OpenCV scales the same weights by 32 to
//! 15 bits and rounds with `+2¹⁴ >> 15`: the same integer.)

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

/// Bilinear value of `sample` between azimuth rows `lo` (at `sample.row`)
/// and `hi` (the next row); `None` rows read as zero.
#[inline]
pub(crate) fn bilinear(lo: Option<&[u8]>, hi: Option<&[u8]>, sample: &Sample) -> u8 {
    let bin = (sample.range_q5 >> 5) as usize;
    let fx = sample.range_q5 & 31;
    let fy = sample.row_frac;
    let along_range = |row: Option<&[u8]>| -> u32 {
        row.map_or(0, |r| {
            let p0 = u32::from(r.get(bin).copied().unwrap_or(0));
            let p1 = u32::from(r.get(bin + 1).copied().unwrap_or(0));
            (32 - fx) * p0 + fx * p1
        })
    };
    let acc = (32 - fy) * along_range(lo) + fy * along_range(hi);
    ((acc + 512) >> 10) as u8
}
