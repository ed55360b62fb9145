//! The network on the host: the graph of any configuration, float weights
//! with documented names, the f32 reference, post-training quantization, the
//! blob writer/reader and the plain integer reference.
//!
//! - [`names`]: the tensor-naming contract (training writes these names).
//! - [`weights`]: safetensors I/O and seeded He initialisation.
//! - [`float_ref`]: the f32 reference forward pass.
//! - [`tflite`]: TFLite's fixed-point requantization arithmetic.
//! - [`ptq`]: calibration and quantization to a [`ptq::QuantModel`].
//! - [`blob`]: `.rlm` writer and reader.
//! - [`int_ref`]: the integer reference executor.
//! - [`inspect`]: per-layer cost table.
//! - [`graph_desc`]: the lowered graph as JSON, for other training frameworks.

pub mod blob;
pub mod float_ref;
pub mod graph_desc;
pub mod inspect;
pub mod int_ref;
pub mod names;
pub mod ptq;
pub mod tflite;
pub mod weights;

use radarloc_core::model::graph::{lower, Graph, MAX_BUFFERS, MAX_OPS};
use radarloc_core::model::ModelConfig;

/// A graph with room for any configuration.
pub type HostGraph = Graph<MAX_OPS, MAX_BUFFERS>;

/// Lowers `cfg` on the heap.
pub fn host_graph(cfg: &ModelConfig) -> Box<HostGraph> {
    Box::new(lower::<MAX_OPS, MAX_BUFFERS>(cfg))
}

/// Errors of the model tools.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A tensor the configuration needs is missing.
    #[error("tensor {name:?} missing from the weights")]
    MissingTensor {
        /// Its documented name.
        name: String,
    },
    /// A tensor has the wrong shape.
    #[error("tensor {name:?} has shape {found:?}, expected {expected:?}")]
    TensorShape {
        /// Its name.
        name: String,
        /// Shape expected by the configuration.
        expected: Vec<usize>,
        /// Shape found.
        found: Vec<usize>,
    },
    /// The safetensors file is unreadable or not f32.
    #[error("{path}: {message}")]
    Safetensors {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The blob is malformed.
    #[error("blob: {0}")]
    Blob(String),
    /// The configuration is unusable (graph overflow, bad sizes).
    #[error("configuration {name}: {message}")]
    Config {
        /// Preset name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// I/O.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}

#[cfg(test)]
mod tests;
