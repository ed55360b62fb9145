//! `radarloc-core`: the on-target half of RadarLoc for embedded targets.
//!
//! `#![no_std]`, no `alloc`, no panics on any input: every buffer is owned
//! by the caller and every fallible path returns [`Error`].
//!
//! - [`geometry`]: the radar's polar geometry and the Cartesian grid.
//! - [`polar`]: the static-LUT polar→Cartesian front end, whole-scan and
//!   streaming.
//! - [`model`]: network configurations, their layer graph, costs and arena plan.
//! - [`blob`]: the packed-model format and its integrity reader.
//! - [`kernels`]: the int8 kernels (CMSIS-NN / TFLite Micro naming).
//! - [`interpreter`]: a validated model running in a static arena.
//! - [`pose`]: the output pose and the exponential map.
//! - `capi` (feature `capi`): the C API for ECU firmware (`radarloc-capi` builds it as a static library).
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

// Only the `alloc` feature's owned conveniences (host tools) use it.
#[cfg(feature = "alloc")]
extern crate alloc;

pub mod blob;
#[cfg(feature = "capi")]
pub mod capi;
pub mod error;
pub mod filter;
pub mod geometry;
pub mod interpreter;
pub mod kernels;
pub mod model;
pub mod polar;
pub mod pose;

pub use error::Error;
pub use geometry::{CartesianGrid, ScanGeometry, MAX_AZIMUTHS, MAX_GRID_WIDTH, ROW_META_BYTES};
pub use interpreter::{Interpreter, LayerOutput, Model};
pub use pose::Pose;
