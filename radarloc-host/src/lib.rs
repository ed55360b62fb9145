//! `radarloc-host`: the std half of RadarLoc for embedded targets.
//!
//! The modules follow the data flow of ARCHITECTURE.md §2:
//!
//! - [`dataset`]: scans and poses in (the Oxford layout, the `ScanSource`
//!   seam).
//! - [`inputs`]: a source's network inputs (the core's front end) and pose
//!   targets, cached, and their safetensors export for other trainers.
//! - [`frontend`]: polar→Cartesian conversion through the no_std core.
//! - [`weights`]: the float weights file (safetensors, documented tensor
//!   names) and seeded initialisation.
//! - [`mod@reference`]: the independent f64 front end, f32 network and integer
//!   network the core is checked against.
//! - [`tools`]: PTQ, the blob writer, `inspect`, the graph description,
//!   golden vectors.
//! - [`localize`]: scans → poses through the no_std core, timed per stage.
//! - [`eval`]: localization errors (the paper's table), the
//!   nearest-neighbour baseline, plots.
//! - [`pose`]: pose targets (normalized translation, log q) and error measures.
//! - [`sim`]: the FMCW radar world simulator (Oxford-layout output).
//! - `train` (feature `train`): the network in burn, the loss, the training loop.
//! - [`quantized`]: a quantized network as data (what a blob holds).
//! - [`graph`], [`error`]: the host's lowered graph and the model tools' error.
#![warn(missing_docs)]

pub mod dataset;
pub mod error;
pub mod eval;
pub mod frontend;
pub mod graph;
pub mod inputs;
pub mod localize;
pub mod pose;
pub mod quantized;
pub mod reference;
pub mod sim;
pub mod tools;
pub mod tracking;
#[cfg(feature = "train")]
pub mod train;
pub mod weights;
