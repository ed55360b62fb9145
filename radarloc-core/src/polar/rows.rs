//! Borrowed views of raw azimuth rows and whole scans (the Oxford PNG row
//! layout: i64 LE timestamp µs, u16 LE encoder angle, u8 valid flag, then
//! one u8 power per range bin). Validate once with `new_checked`, then read
//! without further checks failing.

use crate::error::Error;
use crate::geometry::{ScanGeometry, ROW_META_BYTES};

/// The valid flag of a measured azimuth.
pub const VALID_FLAG: u8 = 255;

/// One azimuth as the radar delivers it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AzimuthRow<'a> {
    /// Capture time, UNIX µs.
    pub timestamp_us: i64,
    /// Encoder angle, counts of `encoder_size` per turn.
    pub encoder: u16,
    /// Whether the valid flag was 255.
    pub valid: bool,
    /// Power per range bin.
    pub power: &'a [u8],
}

impl<'a> AzimuthRow<'a> {
    /// Parses one raw row of `geometry.row_bytes()` bytes.
    pub fn parse(raw: &'a [u8], geometry: &ScanGeometry) -> Result<Self, Error> {
        if raw.len() != geometry.row_bytes() {
            return Err(Error::RowLength {
                expected: geometry.row_bytes(),
                actual: raw.len(),
            });
        }
        let (meta, power) = raw
            .split_at_checked(ROW_META_BYTES)
            .ok_or(Error::RowLength {
                expected: geometry.row_bytes(),
                actual: raw.len(),
            })?;
        let mut ts = [0u8; 8];
        let mut enc = [0u8; 2];
        ts.copy_from_slice(meta.get(0..8).unwrap_or(&[0; 8]));
        enc.copy_from_slice(meta.get(8..10).unwrap_or(&[0; 2]));
        Ok(Self {
            timestamp_us: i64::from_le_bytes(ts),
            encoder: u16::from_le_bytes(enc),
            valid: meta.get(10) == Some(&VALID_FLAG),
            power,
        })
    }
}

/// A whole polar scan in the raw row layout, borrowed.
#[derive(Clone, Copy, Debug)]
pub struct PolarScan<'a> {
    data: &'a [u8],
    geometry: ScanGeometry,
}

impl<'a> PolarScan<'a> {
    /// Wraps `data` after checking the geometry and that it holds exactly
    /// `geometry.scan_bytes()` bytes.
    pub fn new_checked(data: &'a [u8], geometry: ScanGeometry) -> Result<Self, Error> {
        geometry.check()?;
        if data.len() != geometry.scan_bytes() {
            return Err(Error::ScanLength {
                expected: geometry.scan_bytes(),
                actual: data.len(),
            });
        }
        Ok(Self { data, geometry })
    }

    /// The geometry the scan was checked against.
    pub const fn geometry(&self) -> &ScanGeometry {
        &self.geometry
    }

    /// The raw bytes.
    pub const fn as_bytes(&self) -> &'a [u8] {
        self.data
    }

    /// Row `index`, or `None` past the last row.
    pub fn row(&self, index: u16) -> Option<AzimuthRow<'a>> {
        let len = self.geometry.row_bytes();
        let start = usize::from(index).checked_mul(len)?;
        let raw = self.data.get(start..start.checked_add(len)?)?;
        AzimuthRow::parse(raw, &self.geometry).ok()
    }

    /// Power bins of row `index` (the hot path of whole-scan conversion:
    /// no metadata parsing).
    pub fn power(&self, index: u16) -> Option<&'a [u8]> {
        let len = self.geometry.row_bytes();
        let start = usize::from(index).checked_mul(len)?;
        self.data
            .get(start.checked_add(ROW_META_BYTES)?..start.checked_add(len)?)
    }

    /// All rows in order.
    pub fn rows(&self) -> impl Iterator<Item = AzimuthRow<'a>> + '_ {
        (0..self.geometry.azimuths).filter_map(move |k| self.row(k))
    }
}
