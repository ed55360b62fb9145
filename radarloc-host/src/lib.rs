//! `radarloc-host`: the std half of RadarLoc for embedded targets.
//!
//! - [`oxford`]: Oxford Radar RobotCar dataset I/O (scan PNGs, timestamps,
//!   INS/GPS/odometry CSVs, sequence folders).
//! - [`cartesian`]: the plain f64 reference of the polar→Cartesian front end.
//! - [`frontend`]: conversion through the core, and comparison with the reference.
//! - [`nn`]: the float and integer references, PTQ and the blob writer.
//! - [`pose`]: pose targets (normalized translation, log q) and error measures.
//! - [`baseline`]: the raw-pixel nearest-neighbour baseline.
//! - [`eval`]: localization errors of float and int8 models, the paper's table.
//! - [`plots`]: error CDFs and trajectories as PNG.
//! - [`sim`]: the FMCW radar world simulator (Oxford-layout output).
//! - `train` (feature `train`): the network in burn, the loss, the training loop.
//! - [`inputs`]: the network's inputs and targets of a sequence (the core's
//!   front end, cached), and their safetensors export for other trainers.
//! - [`golden`]: golden vectors (scans, layer checksums, pose bits) for on-target conformance.
//! - [`localize`]: scans → poses through the no_std core, timed per stage.
#![warn(missing_docs)]

pub mod baseline;
pub mod cartesian;
pub mod eval;
pub mod frontend;
pub mod golden;
pub mod inputs;
pub mod localize;
pub mod nn;
pub mod oxford;
pub mod plots;
pub mod pose;
pub mod sim;
#[cfg(feature = "train")]
pub mod train;
