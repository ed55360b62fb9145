//! Training in burn (feature `train`): the network driven by the lowered
//! graph, the paper's geometry-aware loss, data from Oxford-layout
//! sequences through the core's front end, Adam, checkpoints.

/// The training data (moved to [`crate::inputs`], shared with the PyTorch export).
pub use crate::inputs as data;
pub mod loss;
pub mod net;
pub mod trainer;

#[cfg(test)]
mod tests;

pub use net::{BurnNet, NetParams, OpParams};
pub use trainer::{EpochRecord, StepReport, TrainConfig, TrainEvent, Trainer};
