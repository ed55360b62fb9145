//! Where scans and their poses come from.
//!
//! - [`oxford`]: the Oxford Radar RobotCar Dataset's layout (scan PNGs,
//!   timestamps, INS/GPS/odometry CSVs, sequence folders); the simulator
//!   writes the same layout.
//! - [`inputs`]: a sequence's network inputs (the core's front end) and
//!   pose targets, cached, and their safetensors export for other trainers.

pub mod inputs;
pub mod oxford;
