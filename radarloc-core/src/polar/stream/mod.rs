//! Streaming conversion: push azimuth rows as the radar delivers them,
//! placed by their encoder angle, into one of two Cartesian images.
//!
//! **Placement.** A row's slot is the one its encoder angle names
//! ([`slot_of`](super::placement::slot_of)); a turn ends when the encoder
//! wraps or its last slot arrives, never after a count of pushes. Missing
//! slots are filled by a rule (below), duplicates and late rows are dropped,
//! angles between slots are dropped; each is counted in the turn's
//! [`TurnReport`]. A fault stays in the turn it happened in.
//!
//! **Fill rule.** A missing slot takes the power of the last row placed
//! before it in the same turn ("hold last"); missing slots at the start of a
//! turn take the first row placed ("hold next"). A run of more than
//! [`MAX_FILL`] missing slots tears the turn: it is dropped, never
//! published, and counted in [`IngestCounters::turns_torn`]. The turn in
//! progress at start-up (or after a reset) usually opens mid-turn, so it is
//! torn too.
//!
//! **Double buffering.** Rows are written into the back image while the
//! front image holds the last complete turn. Completing a turn swaps them
//! (a turn still unread in the front is then dropped and counted in
//! [`IngestCounters::turns_dropped`]); [`StreamingConverter::take_turn`]
//! copies the front image out exactly once. A reader therefore never sees a
//! torn image: with an interrupt pushing rows and a task taking turns, the
//! task's take (one image copy) is the only part that must not be
//! interrupted by a push (a critical section), and the network runs on the
//! copy with interrupts on.
//!
//! **Cost.** A pixel between rows `k−1` and `k` is final as soon as row `k`
//! has arrived, so the converter keeps only the previous row (and, with
//! crossover, row 0, needed again at the end of the turn). The table is
//! ordered so that, for each of the eight symmetry images, the rows entries
//! need never decrease: one cursor per image walks it once per turn. The
//! table's few exceptions (the centre pixel of an odd grid, float32 corner
//! cases) are skipped by the walk and written when their own second row
//! arrives. A push converts at most `2·MAX_FILL + 1` slots and clears at
//! most one image, whatever the rows hold.

use super::lut::{PolarLut, IMAGES};

mod walk;

use super::placement::MAX_FILL;
use super::placement::{place, slot_of, Placement};
use super::report::TurnReport;
use super::rows::AzimuthRow;
use crate::error::Error;
use crate::geometry::{CartesianGrid, ScanGeometry};

/// Bytes of row storage a [`StreamingConverter`] needs: two rows of power.
pub const fn stream_row_buffer_len(geometry: &ScanGeometry) -> usize {
    2 * geometry.range_bins as usize
}

/// Bytes of image storage a [`StreamingConverter`] needs: two Cartesian
/// images (the one being written and the last complete one).
pub const fn stream_image_buffer_len(grid: &CartesianGrid) -> usize {
    2 * grid.pixels()
}

/// What [`StreamingConverter::push`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// No turn completed in this push; `received` rows placed in the turn
    /// in progress (filled slots not counted).
    Pending {
        /// Rows placed in the turn in progress.
        received: u16,
    },
    /// This push completed a turn: it is in [`StreamingConverter::image`]
    /// and [`StreamingConverter::report`], ready for
    /// [`StreamingConverter::take_turn`].
    Complete,
}

/// Whether a turn through `lut` writes every pixel of the image: each
/// pixel's distinct images all sample somewhere (the walk writes them, or
/// their exception does), and together they are all the pixels.
fn covers_every_pixel(lut: &PolarLut<'_>, crossover: bool) -> bool {
    let mut written = 0usize;
    for &e in lut.entries() {
        let distinct = lut.distinct(e);
        for i in (0..IMAGES.len()).filter(|i| distinct & (1 << i) != 0) {
            if lut.sample(e, i, crossover).is_none() {
                return false;
            }
            written += 1;
        }
    }
    written == lut.grid().pixels()
}

/// Counts over the converter's life (since [`StreamingConverter::new`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IngestCounters {
    /// Rows pushed (every call that got past the length check).
    pub rows: u32,
    /// Turns completed and published.
    pub turns_published: u32,
    /// Published turns taken by [`StreamingConverter::take_turn`].
    pub turns_taken: u32,
    /// Published turns never taken: replaced by a newer one, or discarded
    /// by [`StreamingConverter::reset`].
    pub turns_dropped: u32,
    /// Turns dropped for a run of more than [`MAX_FILL`] missing slots.
    pub turns_torn: u32,
    /// Missing slots filled by the fill rule.
    pub slots_filled: u32,
    /// Rows dropped as duplicates or late.
    pub rows_dropped: u32,
    /// Rows whose encoder angle matched no slot.
    pub rows_unmatched: u32,
}

/// Polar→Cartesian conversion one azimuth row at a time, into caller-owned
/// memory, with rows placed by encoder angle and turns double-buffered.
///
/// ```
/// use radarloc_core::polar::{builtin, stream_image_buffer_len, stream_row_buffer_len, AzimuthRow, Progress, StreamingConverter};
/// use radarloc_core::ScanGeometry;
/// const LUT: radarloc_core::polar::PolarLut<'static> = builtin::GRID_256_0_5;
/// let lut = LUT;
/// let mut rows = [0u8; stream_row_buffer_len(&ScanGeometry::CTS350X)];
/// let mut images = [0u8; stream_image_buffer_len(LUT.grid())];
/// let mut conv = StreamingConverter::new(lut, true, &mut rows, &mut images)?;
/// let power = [0u8; 3768];
/// for k in 0..400u16 {
///     if k == 17 { continue } // a lost packet: filled from row 16, reported
///     let row = AzimuthRow { timestamp_us: i64::from(k), encoder: 13 + 14 * k, valid: true, power: &power };
///     if conv.push(row)? == Progress::Complete {
///         assert_eq!(conv.report().filled.iter().collect::<Vec<_>>(), [17]);
///     }
/// }
/// let mut input = [0u8; 256 * 256]; // e.g. the network's input buffer
/// assert!(conv.take_turn(&mut input)?.is_some());
/// assert!(conv.take_turn(&mut input)?.is_none()); // each turn once
/// # Ok::<(), radarloc_core::Error>(())
/// ```
#[derive(Debug)]
pub struct StreamingConverter<'l, 'b> {
    lut: PolarLut<'l>,
    crossover: bool,
    /// `[previous row | row 0]`.
    rows: &'b mut [u8],
    /// Two images of `pixels` bytes.
    images: &'b mut [u8],
    pixels: usize,
    /// The image rows are written into (0 or 1); the other is the front.
    back: usize,
    /// The front image holds a published turn nobody took yet.
    unread: bool,
    /// The last slot placed (or filled) in the turn in progress.
    last: Option<u16>,
    /// The turn in progress ended (its last slot is in): the next row that
    /// is not a duplicate or late opens a new turn.
    ended: bool,
    /// The turn in progress lost too many rows: nothing more is converted.
    torn: bool,
    cursor: [usize; 8],
    /// Per image, the entries between row −1 and row 0, kept for the end of
    /// the turn when crossover wraps them onto (last row, row 0).
    deferred: [usize; 8],
    /// The turn in progress.
    building: TurnReport,
    /// Rows with unmatched angles since the last row placed.
    unmatched_pending: u16,
    /// The turn in the front image.
    front: TurnReport,
    counters: IngestCounters,
    /// Bins of a row the table reads ([`PolarLut::bins_read`]): only these
    /// are kept, so a push copies 1.6 KB of a 3.8 KB Navtech row (the
    /// copies were half the conversion's instructions on a Cortex-M4).
    bins_read: usize,
    /// Every turn writes every pixel (the table reaches all of them), so a
    /// new turn need not clear its image: the clear was a sixth of the
    /// first row's cost on a Cortex-M4. A torn turn is never published,
    /// and the next turn overwrites all it left.
    covers_every_pixel: bool,
}

impl<'l, 'b> StreamingConverter<'l, 'b> {
    /// A converter writing into `images` ([`stream_image_buffer_len`]
    /// bytes: two images) and keeping rows in `rows`
    /// ([`stream_row_buffer_len`] bytes).
    pub fn new(
        lut: PolarLut<'l>,
        crossover: bool,
        rows: &'b mut [u8],
        images: &'b mut [u8],
    ) -> Result<Self, Error> {
        let pixels = lut.grid().pixels();
        let expected = stream_image_buffer_len(lut.grid());
        if images.len() != expected {
            return Err(Error::BufferLength {
                expected,
                actual: images.len(),
            });
        }
        let expected = stream_row_buffer_len(lut.geometry());
        if rows.len() != expected {
            return Err(Error::BufferLength {
                expected,
                actual: rows.len(),
            });
        }
        let bins_read = lut.bins_read();
        let covers_every_pixel = covers_every_pixel(&lut, crossover);
        images.fill(0);
        Ok(Self {
            lut,
            crossover,
            rows,
            images,
            pixels,
            back: 0,
            unread: false,
            last: None,
            ended: false,
            torn: false,
            cursor: [0; 8],
            deferred: [0; 8],
            building: TurnReport::default(),
            unmatched_pending: 0,
            front: TurnReport::default(),
            counters: IngestCounters::default(),
            bins_read,
            covers_every_pixel,
        })
    }

    /// Drops the turn in progress and any unread turn; the next row opens a
    /// turn at its slot. The counters are kept.
    pub fn reset(&mut self) {
        if self.unread {
            self.counters.turns_dropped = self.counters.turns_dropped.wrapping_add(1);
        }
        self.unread = false;
        self.open_turn();
        self.last = None;
    }

    /// The lookup table.
    pub const fn lut(&self) -> &PolarLut<'l> {
        &self.lut
    }

    /// Rows placed in the turn in progress.
    pub const fn received(&self) -> u16 {
        self.building.rows
    }

    /// The last complete turn's image (zeros before the first).
    pub fn image(&self) -> &[u8] {
        let front = 1 - self.back;
        self.images
            .get(front * self.pixels..(front + 1) * self.pixels)
            .unwrap_or(&[])
    }

    /// Findings of the last complete turn.
    pub const fn report(&self) -> &TurnReport {
        &self.front
    }

    /// Findings of the turn in progress so far.
    pub const fn pending_report(&self) -> &TurnReport {
        &self.building
    }

    /// Counts since the converter was made.
    pub const fn counters(&self) -> &IngestCounters {
        &self.counters
    }

    /// Whether a complete turn waits for [`Self::take_turn`].
    pub const fn has_turn(&self) -> bool {
        self.unread
    }

    /// Copies the last complete turn into `dst` (one image) and returns its
    /// report, once per turn: `None` if it was taken already or no turn has
    /// completed. `dst` is untouched then.
    pub fn take_turn(&mut self, dst: &mut [u8]) -> Result<Option<TurnReport>, Error> {
        if dst.len() != self.pixels {
            return Err(Error::BufferLength {
                expected: self.pixels,
                actual: dst.len(),
            });
        }
        if !self.unread {
            return Ok(None);
        }
        let src = self.image();
        // Equal by construction; checked so the copy cannot panic.
        if src.len() != dst.len() {
            return Err(Error::BufferLength {
                expected: src.len(),
                actual: dst.len(),
            });
        }
        dst.copy_from_slice(src);
        self.unread = false;
        self.counters.turns_taken = self.counters.turns_taken.wrapping_add(1);
        Ok(Some(self.front))
    }

    /// Pushes a raw row in the Oxford layout (see [`AzimuthRow::parse`]).
    pub fn push_raw(&mut self, raw: &[u8]) -> Result<Progress, Error> {
        let row = AzimuthRow::parse(raw, self.lut.geometry())?;
        self.push(row)
    }

    /// Places one azimuth row by its encoder angle. Never fails on the
    /// row's contents: only a power slice of the wrong length is an error
    /// (and changes nothing).
    pub fn push(&mut self, row: AzimuthRow<'_>) -> Result<Progress, Error> {
        let geometry = *self.lut.geometry();
        let bins = usize::from(geometry.range_bins);
        if row.power.len() != bins {
            return Err(Error::RowLength {
                expected: geometry.row_bytes(),
                actual: row.power.len() + crate::geometry::ROW_META_BYTES,
            });
        }
        let c = &mut self.counters;
        c.rows = c.rows.wrapping_add(1);
        let Some(slot) = slot_of(&geometry, row.encoder) else {
            c.rows_unmatched = c.rows_unmatched.wrapping_add(1);
            // Counted in the turn of the next row placed (the turn it was
            // captured in, whichever side of a wrap it came).
            self.unmatched_pending = self.unmatched_pending.saturating_add(1);
            return Ok(self.pending());
        };
        let before = self.counters.turns_published;
        let newer = self.building.rows == 0 || row.timestamp_us > self.building.last_timestamp_us;
        match place(geometry.azimuths, self.last, slot, newer) {
            Placement::Duplicate | Placement::Late => {
                let c = &mut self.counters;
                c.rows_dropped = c.rows_dropped.wrapping_add(1);
                self.building.dropped = self.building.dropped.saturating_add(1);
                return Ok(self.pending());
            }
            Placement::Open => {
                self.open_turn();
                self.head(slot, row);
            }
            Placement::Forward { gap } => {
                if gap > MAX_FILL {
                    self.torn = true;
                }
                self.fill_to(slot);
                self.place(slot, row);
            }
            Placement::Wrap { tail } => {
                if !self.ended {
                    if tail > MAX_FILL {
                        self.torn = true;
                    }
                    self.fill_to(geometry.azimuths);
                }
                self.open_turn();
                self.head(slot, row);
            }
        }
        Ok(if self.counters.turns_published != before {
            Progress::Complete
        } else {
            self.pending()
        })
    }

    fn pending(&self) -> Progress {
        Progress::Pending {
            received: self.building.rows,
        }
    }

    /// Starts a turn in the back image.
    fn open_turn(&mut self) {
        let back = self.back;
        if !self.covers_every_pixel {
            if let Some(img) = self
                .images
                .get_mut(back * self.pixels..(back + 1) * self.pixels)
            {
                img.fill(0);
            }
        }
        self.cursor = [0; 8];
        self.deferred = [0; 8];
        self.building = TurnReport::default();
        self.torn = false;
        self.ended = false;
        self.last = None;
    }

    /// The first row of a turn, at `slot`: slots before it hold it.
    fn head(&mut self, slot: u16, row: AzimuthRow<'_>) {
        if slot > MAX_FILL {
            self.torn = true;
        }
        if !self.torn && slot > 0 {
            self.keep(row.power, true);
            for m in 0..slot {
                self.building.filled.insert(m);
                self.convert(m, None);
            }
        }
        self.last = slot.checked_sub(1);
        self.place(slot, row);
    }

    /// Fills the missing slots from the last one placed up to (not
    /// including) `end` with the last row placed.
    fn fill_to(&mut self, end: u16) {
        let from = self.last.map_or(0, |l| l + 1);
        for m in from..end {
            self.building.filled.insert(m);
            self.last = Some(m);
            if !self.torn {
                self.convert(m, None);
            }
            self.end_if_last(m);
        }
    }

    /// Places a received row at `slot` (its gap already filled).
    fn place(&mut self, slot: u16, row: AzimuthRow<'_>) {
        let first = self.building.rows == 0;
        self.building.record(slot, first, &row, self.lut.geometry());
        let strays = core::mem::take(&mut self.unmatched_pending);
        self.building.unmatched = self.building.unmatched.saturating_add(strays);
        if !self.torn {
            self.convert(slot, Some(row.power));
            self.keep(row.power, slot == 0);
        }
        self.last = Some(slot);
        self.end_if_last(slot);
    }

    /// Ends the turn when `slot` is its last: publishes it, or counts it torn.
    fn end_if_last(&mut self, slot: u16) {
        if slot + 1 != self.lut.geometry().azimuths {
            return;
        }
        self.ended = true;
        let c = &mut self.counters;
        c.slots_filled = c
            .slots_filled
            .wrapping_add(self.building.filled.len() as u32);
        if self.torn {
            c.turns_torn = c.turns_torn.wrapping_add(1);
            return;
        }
        if self.unread {
            c.turns_dropped = c.turns_dropped.wrapping_add(1);
        }
        c.turns_published = c.turns_published.wrapping_add(1);
        self.building.sequence = c.turns_published;
        self.front = self.building;
        self.back = 1 - self.back;
        self.unread = true;
    }

    /// Keeps `power` as the previous row (and as row 0 if `first`).
    fn keep(&mut self, power: &[u8], first: bool) {
        let bins = usize::from(self.lut.geometry().range_bins);
        // `rows` is 2·bins long (checked in `new`) and `power` bins long;
        // bins past `bins_read` are never read, so never kept.
        let used = self.bins_read.min(bins);
        if let (Some(prev), Some(src)) = (self.rows.get_mut(..used), power.get(..used)) {
            copy_row(prev, src);
        }
        if first {
            let row0 = self.rows.get_mut(bins..bins + used);
            if let (Some(row0), Some(src)) = (row0, power.get(..used)) {
                copy_row(row0, src);
            }
        }
    }
}

/// `dst.copy_from_slice(src)` for a kept row (MICRO keeps about 1 550
/// bytes a row, 400 rows a turn), 16 bytes a turn as four word loads and
/// stores. Bare-metal Rust's `memcpy` is compiler-builtins' loop, 4.3
/// instructions a word on the Cortex-M4F: 0.6 M a MICRO scan. Written as
/// words, not a byte-array assignment, which the optimizer turns back into
/// that `memcpy` call (the tail of under 16 bytes may still be one).
/// Copies `min` of the lengths.
fn copy_row(dst: &mut [u8], src: &[u8]) {
    let (d16, d_tail) = dst.as_chunks_mut::<16>();
    let (s16, s_tail) = src.as_chunks::<16>();
    for (d, &s) in d16.iter_mut().zip(s16) {
        let [a0, a1, a2, a3, b0, b1, b2, b3, c0, c1, c2, c3, e0, e1, e2, e3] = s;
        let words = [
            [a0, a1, a2, a3],
            [b0, b1, b2, b3],
            [c0, c1, c2, c3],
            [e0, e1, e2, e3],
        ]
        .map(u32::from_le_bytes);
        for (dw, w) in d.as_chunks_mut::<4>().0.iter_mut().zip(words) {
            *dw = w.to_le_bytes();
        }
    }
    for (d, s) in d_tail.iter_mut().zip(s_tail) {
        *d = *s;
    }
}
