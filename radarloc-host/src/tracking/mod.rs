//! Tracking: the core's pose filter (`radarloc_core::filter`) on
//! sequences.
//!
//! - [`odometry`]: the odometry noise model and SE(2) composition;
//! - [`fix_noise`]: a model's fix covariance, calibrated on held-out scans;
//! - [`run`]: the filter over a sequence, kidnapping, the error statistics.

pub mod fix_noise;
pub mod odometry;
pub mod run;

#[cfg(test)]
mod tests;
