//! The error of the model tools (weights, references, PTQ, blob, golden
//! vectors).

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
    /// Trained activation ranges that do not fit the network.
    #[error("trained ranges: {0}")]
    Ranges(#[from] crate::tools::trained_ranges::RangesError),
    /// I/O.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}
