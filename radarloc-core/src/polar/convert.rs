//! Whole-scan conversion: every row is in memory, visit the table once.

use super::lut::{PolarLut, IMAGES};
use super::report::TurnReport;
use super::rows::PolarScan;
use super::sample::{bilinear, tap_rows};
use crate::error::Error;

/// Resamples a whole polar scan onto `lut`'s Cartesian grid.
///
/// `out` must hold `grid.pixels()` bytes (row-major, row 0 = most forward).
/// Gives the same bits as feeding the rows one by one to a
/// [`StreamingConverter`](super::StreamingConverter).
pub fn polar_to_cartesian(
    lut: &PolarLut<'_>,
    scan: &PolarScan<'_>,
    crossover: bool,
    out: &mut [u8],
) -> Result<TurnReport, Error> {
    check_compatible(lut, scan)?;
    check_image_len(lut, out)?;
    out.fill(0);
    let azimuths = lut.geometry().azimuths;
    for &e in lut.entries() {
        let distinct = lut.distinct(e);
        for i in (0..IMAGES.len()).filter(|i| distinct & (1 << i) != 0) {
            let Some(s) = lut.sample(e, i, crossover) else {
                continue;
            };
            let (lo, hi) = tap_rows(s.row, azimuths, crossover);
            let value = bilinear(
                lo.and_then(|k| scan.power(k)),
                hi.and_then(|k| scan.power(k)),
                &s,
            );
            if let Some(px) = out.get_mut(s.index) {
                *px = value;
            }
        }
    }
    let mut report = TurnReport::default();
    for (k, row) in (0u16..).zip(scan.rows()) {
        report.record(k, k == 0, &row, lut.geometry());
    }
    Ok(report)
}

/// The scan must have the table's azimuth count and range bins.
fn check_compatible(lut: &PolarLut<'_>, scan: &PolarScan<'_>) -> Result<(), Error> {
    let (a, b) = (lut.geometry(), scan.geometry());
    if a.azimuths != b.azimuths || a.range_bins != b.range_bins {
        return Err(Error::GeometryMismatch);
    }
    Ok(())
}

/// `out` must be exactly one Cartesian image.
pub(crate) fn check_image_len(lut: &PolarLut<'_>, out: &[u8]) -> Result<(), Error> {
    let expected = lut.grid().pixels();
    if out.len() != expected {
        return Err(Error::BufferLength {
            expected,
            actual: out.len(),
        });
    }
    Ok(())
}
