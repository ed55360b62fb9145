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

/// Per-turn findings. The rows are still resampled at the nominal geometry
/// the lookup table was built for; a caller that cannot accept that checks
/// [`TurnReport::is_nominal`] and drops the scan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct TurnReport {
    /// Rows received.
    pub rows: u16,
    /// Rows whose encoder angle is not the nominal `first + step·k`.
    pub encoder_mismatch: RowSet,
    /// Rows whose valid flag is not 255 (not measured).
    pub invalid: RowSet,
    /// Rows whose timestamp is earlier than the previous row's.
    pub time_regression: RowSet,
    /// Timestamp of row 0, µs.
    pub first_timestamp_us: i64,
    /// Timestamp of the last row received, µs.
    pub last_timestamp_us: i64,
}

impl TurnReport {
    /// Whether every row matched the nominal geometry, was valid and in time order.
    pub fn is_nominal(&self) -> bool {
        self.encoder_mismatch.is_empty()
            && self.invalid.is_empty()
            && self.time_regression.is_empty()
    }

    /// Records row `index` of the turn.
    pub(crate) fn record(
        &mut self,
        index: u16,
        row: &super::AzimuthRow<'_>,
        geometry: &ScanGeometry,
    ) {
        if u32::from(row.encoder) != geometry.nominal_encoder(index) {
            self.encoder_mismatch.insert(index);
        }
        if !row.valid {
            self.invalid.insert(index);
        }
        if index == 0 {
            self.first_timestamp_us = row.timestamp_us;
        } else if row.timestamp_us < self.last_timestamp_us {
            self.time_regression.insert(index);
        }
        self.last_timestamp_us = row.timestamp_us;
        self.rows = index.saturating_add(1);
    }
}
