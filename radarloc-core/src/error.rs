//! The crate's one error type.
//!
//! Every fallible path of the core returns [`Error`]. It is small, `Copy` and
//! `#[non_exhaustive]` (new variants are not a breaking change), and each
//! variant carries the numbers a caller needs to see what went wrong without
//! a debugger: what was expected and what was found.

use core::fmt;

/// Everything that can go wrong in `radarloc-core`.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// A [`ScanGeometry`](crate::ScanGeometry) field is out of range
    /// (zero or too many azimuths or bins, a non-positive resolution, encoder
    /// angles that do not fit one turn).
    InvalidScanGeometry,
    /// A [`CartesianGrid`](crate::CartesianGrid) field is out of range
    /// (width 0 or above [`MAX_GRID_WIDTH`](crate::MAX_GRID_WIDTH), a
    /// non-positive resolution).
    InvalidGrid,
    /// A caller-owned buffer has the wrong length.
    BufferLength {
        /// Bytes (or elements) the operation needs.
        expected: usize,
        /// Bytes (or elements) the caller passed.
        actual: usize,
    },
    /// The storage handed to the lookup-table builder is too small.
    LutCapacity {
        /// Entries the grid needs.
        needed: usize,
        /// Entries the storage holds.
        capacity: usize,
    },
    /// A lookup-table invariant could not be established for this geometry
    /// (the symmetric encoding cannot reproduce a sample coordinate exactly).
    /// Building a table for the nominal CTS350-X geometry never hits this.
    LutUnrepresentable,
    /// The lookup table was built for a different scan geometry than the data
    /// it is applied to.
    GeometryMismatch,
    /// A [`ModelConfig`](crate::model::ModelConfig) breaks an assumption of
    /// the graph lowering (see `ModelConfig::check`).
    InvalidConfig,
    /// A raw azimuth row has the wrong number of bytes.
    RowLength {
        /// Bytes a row of this geometry has (11 metadata + range bins).
        expected: usize,
        /// Bytes received.
        actual: usize,
    },
    /// A whole polar scan has the wrong number of bytes.
    ScanLength {
        /// Bytes a scan of this geometry has.
        expected: usize,
        /// Bytes received.
        actual: usize,
    },
    /// More azimuth rows were pushed than one turn has; call `finish`/`reset`
    /// before the next turn.
    TurnOverrun {
        /// Azimuths per turn.
        azimuths: u16,
    },
    /// The turn is not complete yet: only `received` of `azimuths` rows arrived.
    TurnIncomplete {
        /// Rows received so far.
        received: u16,
        /// Azimuths per turn.
        azimuths: u16,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::InvalidScanGeometry => f.write_str("invalid scan geometry"),
            Error::InvalidGrid => f.write_str("invalid Cartesian grid"),
            Error::BufferLength { expected, actual } => {
                write!(f, "buffer length {actual}, expected {expected}")
            }
            Error::LutCapacity { needed, capacity } => {
                write!(
                    f,
                    "lookup table needs {needed} entries, storage holds {capacity}"
                )
            }
            Error::LutUnrepresentable => {
                f.write_str("sample coordinates not representable in the symmetric lookup table")
            }
            Error::GeometryMismatch => {
                f.write_str("lookup table was built for another scan geometry")
            }
            Error::InvalidConfig => f.write_str("invalid model configuration"),
            Error::RowLength { expected, actual } => {
                write!(f, "azimuth row of {actual} bytes, expected {expected}")
            }
            Error::ScanLength { expected, actual } => {
                write!(f, "polar scan of {actual} bytes, expected {expected}")
            }
            Error::TurnOverrun { azimuths } => {
                write!(f, "more than {azimuths} azimuth rows pushed in one turn")
            }
            Error::TurnIncomplete { received, azimuths } => {
                write!(f, "turn incomplete: {received} of {azimuths} azimuth rows")
            }
        }
    }
}

impl core::error::Error for Error {}
