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
//!
//! # Features
//!
//! | feature | default | what it does | when to enable it |
//! | --- | --- | --- | --- |
//! | `dsp` | off | SXTB16/SMLAD (Armv7E-M DSP) inner loops in the convolution, fully connected and pooling kernels; the same bits as the portable kernels | always on Cortex-M4/M7 (and Armv8-M built with `+dsp`): it roughly halves the instructions a scan; a no-op on other architectures |
//! | `capi` | off | the C API (module `capi`, header `radarloc.h`) | building `radarloc-capi` (it enables it) |
//! | `alloc` | off | owned conveniences over the caller-buffer APIs (`blob::writer::to_vec`) | host tools; the firmware never needs it |
//! | `soft-float` | off | libm's portable routines instead of its x86 SSE ones (the same bits) | Miri, which runs no inline assembly |
//!
//! `dsp` stays opt-in rather than on by default for Arm targets: Cargo
//! features cannot depend on the target, and a default-on `dsp` would
//! have to be turned off by hand on Armv7-M and Armv6-M parts, which lack
//! the instructions. Every build line this project documents for a
//! Cortex-M4F/M7 passes `--features dsp`.
//!
//! # Targets
//!
//! Built and tested in CI: `thumbv7em-none-eabihf` (Cortex-M4F/M7, run in
//! QEMU, bit-exact), `thumbv8m.main-none-eabihf` (Cortex-M33/M55 class),
//! `riscv32imac-unknown-none-elf`, `armv7r-none-eabihf` (Cortex-R5F, built
//! with the nightly toolchain's `build-std`), and the hosts (x86-64,
//! i686).
#![no_std]
#![deny(unsafe_code)]
#![deny(missing_docs)]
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
