//! Streaming conversion: push azimuth rows as the radar delivers them.
//!
//! A pixel between rows `k−1` and `k` is final as soon as row `k` has
//! arrived, so the converter keeps only the previous row (and, with
//! crossover, row 0, needed again at the end of the turn) besides the output
//! image. The table is ordered so that, for each of the eight symmetry
//! images, the rows entries need never decrease: one cursor per image walks
//! it once per turn. The table's few exceptions (the centre pixel of an odd
//! grid, float32 corner cases) are skipped by the walk and written when
//! their own second row arrives.

use super::lut::{LutEntry, PolarLut, Sample, IMAGES};
use super::report::TurnReport;
use super::rows::AzimuthRow;
use super::sample::{bilinear, tap_rows};
use crate::error::Error;
use crate::geometry::ScanGeometry;

/// Bytes of row storage a [`StreamingConverter`] needs: two rows of power.
pub const fn stream_row_buffer_len(geometry: &ScanGeometry) -> usize {
    2 * geometry.range_bins as usize
}

/// What [`StreamingConverter::push`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// The turn needs more rows; `received` so far.
    Pending {
        /// Rows received in this turn.
        received: u16,
    },
    /// The row completed the turn; the image and
    /// [`StreamingConverter::report`] are final until the next push.
    Complete,
}

/// Polar→Cartesian conversion one azimuth row at a time, into caller-owned
/// memory.
///
/// ```
/// use radarloc_core::polar::{builtin, stream_row_buffer_len, AzimuthRow, Progress, StreamingConverter};
/// use radarloc_core::ScanGeometry;
/// let lut = builtin::GRID_256_0_5;
/// let mut rows = [0u8; stream_row_buffer_len(&ScanGeometry::CTS350X)];
/// let mut image = [0u8; 256 * 256];
/// let mut conv = StreamingConverter::new(lut, true, &mut rows, &mut image)?;
/// let power = [0u8; 3768];
/// for k in 0..400u16 {
///     let row = AzimuthRow { timestamp_us: i64::from(k), encoder: 13 + 14 * k, valid: true, power: &power };
///     if conv.push(row)? == Progress::Complete {
///         assert!(conv.report().is_nominal());
///     }
/// }
/// assert_eq!(conv.image().len(), 256 * 256);
/// # Ok::<(), radarloc_core::Error>(())
/// ```
#[derive(Debug)]
pub struct StreamingConverter<'l, 'b> {
    lut: PolarLut<'l>,
    crossover: bool,
    /// `[previous row | row 0]`.
    rows: &'b mut [u8],
    out: &'b mut [u8],
    received: u16,
    cursor: [usize; 8],
    /// Per image, the entries between row −1 and row 0, kept for the end of
    /// the turn when crossover wraps them onto (last row, row 0).
    deferred: [usize; 8],
    report: TurnReport,
    /// Bins of a row the table reads ([`PolarLut::bins_read`]): only these
    /// are kept, so a push copies 1.6 KB of a 3.8 KB Navtech row (the
    /// copies were half the conversion's instructions on a Cortex-M4).
    bins_read: usize,
}

impl<'l, 'b> StreamingConverter<'l, 'b> {
    /// A converter writing into `out` (`grid.pixels()` bytes) and keeping
    /// rows in `rows` ([`stream_row_buffer_len`] bytes).
    pub fn new(
        lut: PolarLut<'l>,
        crossover: bool,
        rows: &'b mut [u8],
        out: &'b mut [u8],
    ) -> Result<Self, Error> {
        super::convert::check_image_len(&lut, out)?;
        let expected = stream_row_buffer_len(lut.geometry());
        if rows.len() != expected {
            return Err(Error::BufferLength {
                expected,
                actual: rows.len(),
            });
        }
        let bins_read = lut.bins_read();
        let mut conv = Self {
            lut,
            crossover,
            rows,
            out,
            received: 0,
            cursor: [0; 8],
            deferred: [0; 8],
            report: TurnReport::default(),
            bins_read,
        };
        conv.reset();
        Ok(conv)
    }

    /// Drops the turn in progress; the next push is row 0.
    pub fn reset(&mut self) {
        self.out.fill(0);
        self.received = 0;
        self.cursor = [0; 8];
        self.deferred = [0; 8];
        self.report = TurnReport::default();
    }

    /// The lookup table.
    pub const fn lut(&self) -> &PolarLut<'l> {
        &self.lut
    }

    /// Rows received in the current turn.
    pub const fn received(&self) -> u16 {
        self.received
    }

    /// The Cartesian image (final after [`Progress::Complete`]).
    pub fn image(&self) -> &[u8] {
        self.out
    }

    /// Findings of the current (or just completed) turn.
    pub const fn report(&self) -> &TurnReport {
        &self.report
    }

    /// Pushes a raw row in the Oxford layout (see [`AzimuthRow::parse`]).
    pub fn push_raw(&mut self, raw: &[u8]) -> Result<Progress, Error> {
        let row = AzimuthRow::parse(raw, self.lut.geometry())?;
        self.push(row)
    }

    /// Pushes the next azimuth row. After a completed turn, the push starts
    /// the next turn (the image is cleared first).
    pub fn push(&mut self, row: AzimuthRow<'_>) -> Result<Progress, Error> {
        let geometry = *self.lut.geometry();
        let bins = usize::from(geometry.range_bins);
        if row.power.len() != bins {
            return Err(Error::RowLength {
                expected: geometry.row_bytes(),
                actual: row.power.len() + crate::geometry::ROW_META_BYTES,
            });
        }
        if self.received == geometry.azimuths {
            self.reset();
        }
        let k = self.received;
        self.report.record(k, &row, &geometry);
        self.emit_ready(k, row.power);

        // `rows` is 2·bins long (checked in `new`) and `power` bins long;
        // bins past `bins_read` are never read, so never kept.
        let used = self.bins_read.min(bins);
        if let (Some(prev), Some(src)) = (self.rows.get_mut(..used), row.power.get(..used)) {
            prev.copy_from_slice(src);
        }
        if k == 0 {
            let first = self.rows.get_mut(bins..bins + used);
            if let (Some(first), Some(src)) = (first, row.power.get(..used)) {
                first.copy_from_slice(src);
            }
        }
        self.received = k + 1;
        Ok(if self.received == geometry.azimuths {
            Progress::Complete
        } else {
            Progress::Pending {
                received: self.received,
            }
        })
    }

    /// Emits every pixel whose taps are final once row `k` (`current`) is here.
    fn emit_ready(&mut self, k: u16, current: &[u8]) {
        let last = self.lut.geometry().azimuths - 1;
        let n = self.lut.len();
        for (i, image) in IMAGES.iter().enumerate() {
            let mut t = self.cursor.get(i).copied().unwrap_or(n);
            if k == 0 {
                // Entries between row −1 and row 0: now (zero below row 0)
                // or, with crossover, at the end of the turn.
                while let Some((e, s)) = self
                    .next(image, i, t)
                    .filter(|(e, s)| s.row < 0 || !self.walks(*e, i))
                {
                    if !self.crossover {
                        self.write(e, i, &s, k, current);
                    }
                    t += 1;
                }
                if let Some(d) = self.deferred.get_mut(i) {
                    *d = t;
                }
            } else {
                while let Some((e, s)) = self
                    .next(image, i, t)
                    .filter(|(e, s)| s.row < i32::from(k) || !self.walks(*e, i))
                {
                    self.write(e, i, &s, k, current);
                    t += 1;
                }
            }
            if k == last {
                // What is left lies between the last row and row 0 / zero.
                while let Some((e, s)) = self.next(image, i, t) {
                    self.write(e, i, &s, k, current);
                    t += 1;
                }
                if self.crossover {
                    for t0 in 0..self.deferred.get(i).copied().unwrap_or(0) {
                        if let Some((e, s)) = self.next(image, i, t0) {
                            self.write(e, i, &s, k, current);
                        }
                    }
                }
            }
            if let Some(c) = self.cursor.get_mut(i) {
                *c = t;
            }
        }
        self.emit_exceptions(k, current);
    }

    /// Whether the walk writes image `i` of `e` (a distinct pixel, not an
    /// exception); the others never hold a cursor back.
    fn walks(&self, e: LutEntry, i: usize) -> bool {
        self.lut.distinct(e) & (1 << i) != 0 && !self.lut.is_exception(e, i, self.crossover)
    }

    /// Writes the exceptions whose second tap row is row `k`.
    fn emit_exceptions(&mut self, k: u16, current: &[u8]) {
        let last = self.lut.geometry().azimuths - 1;
        for x in 0..self.lut.exception_count() {
            let Some(s) = self
                .lut
                .exception(x)
                .filter(|x| x.applies(self.crossover))
                .and_then(|x| self.lut.exception_sample(&x))
            else {
                continue;
            };
            // Between rows r and r + 1: final at r + 1; below row 0 or past the
            // last row: at row 0 without crossover, else at the end of the turn.
            let ready = match u16::try_from(s.row) {
                Ok(r) if r < last => r + 1,
                Ok(_) => last,
                Err(_) if self.crossover => last,
                Err(_) => 0,
            };
            if ready == k {
                self.put(&s, k, current);
            }
        }
    }

    /// Entry `t` of image `i`'s order and where it samples.
    fn next(&self, image: &super::lut::Image, i: usize, t: usize) -> Option<(LutEntry, Sample)> {
        let e = self.lut.entry_in_order(image, t)?;
        Some((e, self.lut.sample(e, i, self.crossover)?))
    }

    /// Writes one pixel if the walk writes image `i` of `e`.
    fn write(&mut self, e: LutEntry, i: usize, s: &Sample, k: u16, current: &[u8]) {
        if self.walks(e, i) {
            self.put(s, k, current);
        }
    }

    /// Writes the pixel of `s`, whose taps are rows `k` (`current`), `k − 1` or 0.
    fn put(&mut self, s: &Sample, k: u16, current: &[u8]) {
        let bins = usize::from(self.lut.geometry().range_bins);
        let (prev, first) = self.rows.split_at_checked(bins).unwrap_or((&[], &[]));
        let row = |idx: u16| -> Option<&[u8]> {
            if idx == k {
                Some(current)
            } else if idx.checked_add(1) == Some(k) {
                Some(prev)
            } else if idx == 0 {
                Some(first)
            } else {
                None // cannot happen: the table order guarantees both taps are here
            }
        };
        let (lo, hi) = tap_rows(s.row, self.lut.geometry().azimuths, self.crossover);
        let value = bilinear(lo.and_then(row), hi.and_then(row), s);
        if let Some(px) = self.out.get_mut(s.index) {
            *px = value;
        }
    }
}
