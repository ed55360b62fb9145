//! `radarloc-core`: the on-target half of RadarLoc for embedded targets.
//!
//! `#![no_std]`, no `alloc`, no panics on any input: every buffer is owned
//! by the caller and every fallible path returns [`Error`].
//!
//! - [`geometry`]: the radar's polar geometry and the Cartesian grid.
//! - [`polar`]: the static-LUT polar→Cartesian front end, whole-scan and
//!   streaming.
#![no_std]
#![deny(unsafe_code)]
#![warn(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing,
        clippy::unreachable
    )
)]

pub mod blob;
pub mod error;
pub mod geometry;
pub mod model;
pub mod polar;

pub use error::Error;
pub use geometry::{CartesianGrid, ScanGeometry, MAX_AZIMUTHS, MAX_GRID_WIDTH, ROW_META_BYTES};
