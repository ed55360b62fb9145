//! The independent references the core is checked against (ARCHITECTURE.md §7).
//! None of them calls the core's kernels: each re-derives the arithmetic.
//!
//! - [`cartesian`]: the plain f64 polar→Cartesian front end (and the
//!   dataset SDK's OpenCV sampling).
//! - [`float`]: the f32 forward pass of any configuration.
//! - [`int`]: the integer forward pass of a quantized model.
//! - [`tflite`]: TFLite's fixed-point requantization arithmetic.

pub mod cartesian;
pub mod float;
pub mod int;
pub mod tflite;

#[cfg(test)]
mod tests;
