//! Typed errors of the dataset I/O: each names the file and, where there
//! is one, the row (line) and column.

use std::path::PathBuf;

/// What can go wrong reading or writing Oxford Radar RobotCar files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OxfordError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not a PNG, or a truncated or corrupt one.
    #[error("{path}: not a valid PNG: {message}")]
    Png {
        /// The file.
        path: PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// The PNG is not 8-bit greyscale.
    #[error("{path}: {color} PNG of {bit_depth} bits, expected 8-bit greyscale")]
    PixelFormat {
        /// The file.
        path: PathBuf,
        /// The PNG colour type found.
        color: String,
        /// Bits per sample found.
        bit_depth: u8,
    },
    /// The scan image has the wrong size.
    #[error("{path}: image is {width}×{height} (columns×rows), expected {expected_width}×{expected_height}")]
    ImageSize {
        /// The file.
        path: PathBuf,
        /// Columns found.
        width: u32,
        /// Rows found.
        height: u32,
        /// Columns expected (11 + range bins).
        expected_width: u32,
        /// Rows expected (azimuths).
        expected_height: u32,
    },
    /// An encoder angle at or beyond the encoder size.
    #[error("{path}: row {row}: encoder angle {value} ≥ {encoder_size}")]
    EncoderRange {
        /// The file.
        path: PathBuf,
        /// Azimuth row (0-based).
        row: usize,
        /// The value found.
        value: u16,
        /// Counts per turn.
        encoder_size: u16,
    },
    /// Timestamps that go backwards (or repeat where they must grow).
    #[error("{path}: {what} {row}: timestamp {timestamp} is not after {previous}")]
    NonMonotonic {
        /// The file.
        path: PathBuf,
        /// "row" (scan) or "line" (text file).
        what: &'static str,
        /// Row or line number (rows 0-based, lines 1-based).
        row: usize,
        /// The offending timestamp.
        timestamp: i64,
        /// The one before it.
        previous: i64,
    },
    /// A scan PNG named by a timestamp (as the dataset names them) whose
    /// first row carries another one.
    #[error("{path}: named {named} but its first row's timestamp is {first_row}")]
    NameMismatch {
        /// The file.
        path: PathBuf,
        /// The timestamp in its name.
        named: i64,
        /// The first row's timestamp.
        first_row: i64,
    },
    /// A CSV header that is not the dataset's.
    #[error("{path}: line 1: header {found:?}, expected {expected:?}")]
    Header {
        /// The file.
        path: PathBuf,
        /// The dataset's header.
        expected: String,
        /// The header found.
        found: String,
    },
    /// A data line with missing or extra columns.
    #[error("{path}: line {line}: {found} columns, expected {expected}")]
    ColumnCount {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// Columns expected.
        expected: usize,
        /// Columns found.
        found: usize,
    },
    /// A field that does not parse.
    #[error("{path}: line {line}, column {column} ({name}): cannot parse {text:?}: {reason}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        column: usize,
        /// The column's name.
        name: &'static str,
        /// The text found.
        text: String,
        /// Why it failed.
        reason: String,
    },
    /// A scan whose timestamp lies outside the poses.
    #[error("scan {timestamp}: no pose in {path} ({coverage})")]
    NoPose {
        /// The pose file.
        path: PathBuf,
        /// The scan's timestamp.
        timestamp: i64,
        /// What the file covers.
        coverage: String,
    },
    /// A CSV file the CSV reader cannot read (text that is not UTF-8, a
    /// malformed record).
    #[error("{path}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// What the reader says.
        message: String,
    },
    /// A traversal asked for by name that the dataset being written or
    /// read does not have.
    #[error("{path}: no traversal of this name in the configured dataset")]
    UnknownTraversal {
        /// Where it would be.
        path: PathBuf,
    },
    /// A scan file whose name is not its first row's timestamp, or that is
    /// listed but missing.
    #[error("{path}: {message}")]
    Scan {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl OxfordError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result of the dataset I/O.
pub type Result<T, E = OxfordError> = std::result::Result<T, E>;
