//! Polar scan and Cartesian grid geometry (ARCHITECTURE.md §3).
//!
//! This file is also compiled into `build.rs` (which generates the static
//! lookup tables), so it depends on nothing but `core` and [`crate::error`].

use crate::error::Error;

/// Largest Cartesian width the lookup-table encoding supports (pixel
/// half-indices are stored in 8 bits).
pub const MAX_GRID_WIDTH: u16 = 512;

/// Largest azimuth count per turn (bounds the per-turn row bitsets).
pub const MAX_AZIMUTHS: u16 = 1024;

/// Bytes of metadata in front of the power bins of one azimuth row of an
/// Oxford radar PNG: timestamp (i64 LE), encoder angle (u16 LE), valid flag.
pub const ROW_META_BYTES: usize = 11;

/// Polar geometry of one radar turn.
///
/// The defaults ([`ScanGeometry::CTS350X`]) are those of the Navtech CTS350-X
/// of the Oxford Radar RobotCar Dataset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanGeometry {
    /// Azimuth rows per turn.
    pub azimuths: u16,
    /// Range bins per azimuth row.
    pub range_bins: u16,
    /// Metres per range bin; bin `k` is centred at `(k + ½)·range_resolution_m`.
    pub range_resolution_m: f64,
    /// Encoder counts per full turn.
    pub encoder_size: u16,
    /// Encoder angle of row 0 of a nominal turn.
    pub first_encoder: u16,
    /// Encoder counts between consecutive rows of a nominal turn.
    pub encoder_step: u16,
}

impl ScanGeometry {
    /// Navtech CTS350-X: 400 azimuths of 0.9°, 3768 bins of 4.32 cm, encoder
    /// angles 13 + 14·k of 5600.
    pub const CTS350X: Self = Self {
        azimuths: 400,
        range_bins: 3768,
        range_resolution_m: 0.0432,
        encoder_size: 5600,
        first_encoder: 13,
        encoder_step: 14,
    };

    /// Checks every field; the other methods assume a checked geometry.
    pub const fn check(&self) -> Result<(), Error> {
        let last = self.first_encoder as u32
            + (self.azimuths as u32).saturating_sub(1) * self.encoder_step as u32;
        if self.azimuths < 2
            || self.azimuths > MAX_AZIMUTHS
            || self.range_bins < 2
            || !self.range_resolution_m.is_finite()
            || self.range_resolution_m <= 0.0
            || self.encoder_size == 0
            || self.encoder_step == 0
            || last >= self.encoder_size as u32
        {
            return Err(Error::InvalidScanGeometry);
        }
        Ok(())
    }

    /// Bytes of one raw azimuth row (metadata + power bins).
    pub const fn row_bytes(&self) -> usize {
        ROW_META_BYTES + self.range_bins as usize
    }

    /// Bytes of one raw polar scan (all rows).
    pub const fn scan_bytes(&self) -> usize {
        self.row_bytes() * self.azimuths as usize
    }

    /// Encoder angle that row `row` of a nominal turn carries.
    pub const fn nominal_encoder(&self, row: u16) -> u32 {
        self.first_encoder as u32 + row as u32 * self.encoder_step as u32
    }

    /// Azimuth of row 0, radians.
    pub fn first_azimuth_rad(&self) -> f64 {
        core::f64::consts::TAU * self.first_encoder as f64 / self.encoder_size as f64
    }

    /// Azimuth step between rows, radians.
    pub fn azimuth_step_rad(&self) -> f64 {
        core::f64::consts::TAU * self.encoder_step as f64 / self.encoder_size as f64
    }
}

impl Default for ScanGeometry {
    fn default() -> Self {
        Self::CTS350X
    }
}

/// A square Cartesian output grid, Oxford SDK semantics: `width` pixels of
/// `resolution_m` metres; pixel `k` is centred at `(k − (width−1)/2)·resolution_m`;
/// row 0 is the most forward (+x), column index grows to the right (+y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianGrid {
    /// Pixels per side, `1..=MAX_GRID_WIDTH`.
    pub width: u16,
    /// Metres per pixel.
    pub resolution_m: f64,
}

impl CartesianGrid {
    /// A grid of `width` pixels of `resolution_m` metres (unchecked; see [`Self::check`]).
    pub const fn new(width: u16, resolution_m: f64) -> Self {
        Self {
            width,
            resolution_m,
        }
    }

    /// Checks every field; the other methods assume a checked grid.
    pub const fn check(&self) -> Result<(), Error> {
        if self.width == 0
            || self.width > MAX_GRID_WIDTH
            || !self.resolution_m.is_finite()
            || self.resolution_m <= 0.0
        {
            return Err(Error::InvalidGrid);
        }
        Ok(())
    }

    /// Pixels of the output image (`width²`).
    pub const fn pixels(&self) -> usize {
        self.width as usize * self.width as usize
    }
}
