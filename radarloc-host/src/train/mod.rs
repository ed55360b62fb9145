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

/// The preset name of the paper's Table II variant of `base` with
/// `attention` (`none`, `unet`, `unet++`) and `encoder` (`densenet`,
/// `resnet`); the ablations vary one of them at a time.
pub fn ablation_preset(base: &str, attention: &str, encoder: &str) -> Result<String, String> {
    match (attention, encoder) {
        ("unet++", "densenet") => Ok(base.to_string()),
        ("unet", "densenet") => Ok(format!("{base}-UNET")),
        ("none", "densenet") => Ok(format!("{base}-NOATT")),
        ("unet++", "resnet") => Ok(format!("{base}-RESNET")),
        (att, enc) => Err(format!(
            "no preset with attention {att} and encoder {enc}: the ablations vary one at a time"
        )),
    }
}
