//! What a conversion noticed about the rows of a turn.

use crate::geometry::{ScanGeometry, MAX_AZIMUTHS};

const WORDS: usize = MAX_AZIMUTHS as usize / 32;

/// A set of azimuth row indices (a fixed bitset, no heap).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowSet {
    words: [u32; WORDS],
}

impl RowSet {
    /// The empty set.
    pub const EMPTY: Self = Self { words: [0; WORDS] };

    /// Adds `row` (rows ≥ [`MAX_AZIMUTHS`] are ignored: no geometry has them).
    pub fn insert(&mut self, row: u16) {
        if let Some(w) = self.words.get_mut(usize::from(row / 32)) {
            *w |= 1 << (row % 32);
        }
    }

    /// Whether `row` is in the set.
    pub fn contains(&self, row: u16) -> bool {
        self.words
            .get(usize::from(row / 32))
            .is_some_and(|w| w & (1 << (row % 32)) != 0)
    }

    /// Number of rows in the set.
    pub fn len(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.words.iter().all(|&w| w == 0)
    }

    /// The rows in ascending order.
    pub fn iter(&self) -> impl Iterator<Item = u16> + '_ {
        (0..MAX_AZIMUTHS).filter(|&r| self.contains(r))
    }
}

impl Default for RowSet {
    fn default() -> Self {
        Self::EMPTY
    }
}

/// Per-turn findings. The rows are resampled at the nominal geometry the
/// lookup table was built for, each at the slot its encoder angle names; a
/// caller that cannot accept a repaired or off-nominal turn checks
/// [`TurnReport::is_nominal`] and drops the scan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct TurnReport {
    /// Rows placed (received and kept).
    pub rows: u16,
    /// Rows whose encoder angle is not exactly their slot's nominal
    /// `first + step·k` (jitter within half a step; whole-scan conversion:
    /// any angle other than row `k`'s).
    pub encoder_mismatch: RowSet,
    /// Rows whose valid flag is not 255 (not measured).
    pub invalid: RowSet,
    /// Rows whose timestamp is earlier than the previous row's.
    pub time_regression: RowSet,
    /// Slots no row arrived for, filled by the fill rule (streaming only).
    pub filled: RowSet,
    /// Rows dropped as duplicates or late (streaming only; one that arrives
    /// after its turn was published is counted in
    /// [`IngestCounters::rows_dropped`](super::IngestCounters) only).
    pub dropped: u16,
    /// Rows dropped because their encoder angle matched no slot, counted
    /// in the turn of the next row placed (streaming only).
    pub unmatched: u16,
    /// Which published turn this is, from 1 (streaming; 0 for whole scans).
    pub sequence: u32,
    /// Timestamp of the turn's first row, µs.
    pub first_timestamp_us: i64,
    /// Timestamp of the last row received, µs.
    pub last_timestamp_us: i64,
}

impl TurnReport {
    /// Whether every row arrived once, valid, in time order, at its nominal
    /// encoder angle.
    pub fn is_nominal(&self) -> bool {
        self.encoder_mismatch.is_empty()
            && self.invalid.is_empty()
            && self.time_regression.is_empty()
            && self.filled.is_empty()
            && self.dropped == 0
            && self.unmatched == 0
    }

    /// Records a row placed at `slot`; `first`: the turn's first row.
    pub(crate) fn record(
        &mut self,
        slot: u16,
        first: bool,
        row: &super::AzimuthRow<'_>,
        geometry: &ScanGeometry,
    ) {
        if u32::from(row.encoder) != geometry.nominal_encoder(slot) {
            self.encoder_mismatch.insert(slot);
        }
        if !row.valid {
            self.invalid.insert(slot);
        }
        if first {
            self.first_timestamp_us = row.timestamp_us;
        } else if row.timestamp_us < self.last_timestamp_us {
            self.time_regression.insert(slot);
        }
        self.last_timestamp_us = row.timestamp_us;
        self.rows = self.rows.saturating_add(1);
    }
}
