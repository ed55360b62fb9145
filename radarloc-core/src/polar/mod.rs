//! Polar→Cartesian front end (ARCHITECTURE.md §3): Oxford SDK
//! `radar_polar_to_cartesian` semantics, driven by a fixed-point lookup table
//! that lives in flash.
//!
//! - [`lut`]: the table's encoding (eight-fold symmetric, 8 bytes per entry,
//!   a short exception list) and its builder, shared with `build.rs`.
//! - `sdk`: the Oxford SDK's float32 coordinate arithmetic the builder follows.
//! - [`builtin`]: tables generated at compile time for the grids the
//!   presets use.
//! - [`polar_to_cartesian`]: a whole scan at once.
//! - [`StreamingConverter`]: one azimuth row at a time, placed by its
//!   encoder angle, double-buffered; the same bits on a clean turn.

pub mod builtin;
mod convert;
pub mod lut;
mod placement;
mod report;
mod rows;
mod sample;
mod sdk;
mod stream;

pub use convert::polar_to_cartesian;
pub use lut::{LutEntry, PolarLut, COORD_FRAC_BITS, MAX_LUT_EXCEPTIONS};
pub use placement::{slot_of, MAX_FILL, REORDER_WINDOW};
pub use report::{RowSet, TurnReport};
pub use rows::{AzimuthRow, PolarScan, VALID_FLAG};
pub use stream::{
    stream_image_buffer_len, stream_row_buffer_len, IngestCounters, Progress, StreamingConverter,
};

#[cfg(test)]
mod tests;
