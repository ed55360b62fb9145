//! A quantized network as data: what a blob holds, what post-training
//! quantization produces and what the integer reference runs. Its own
//! module so the references do not depend on the tools that make it.

use radarloc_core::blob::BufferRecord;
use radarloc_core::model::ModelConfig;
use radarloc_core::ScanGeometry;

/// The int8 tensors of one op.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct QuantOp {
    /// int8 weights.
    pub weights: Vec<i8>,
    /// Weight dimensions (unused trailing ones 1).
    pub weight_dims: [u16; 4],
    /// int32 bias.
    pub bias: Vec<i32>,
    /// Q31 multipliers.
    pub multiplier: Vec<i32>,
    /// Shifts.
    pub shift: Vec<i32>,
    /// Sigmoid table (`table[q + 128]`).
    pub table: Vec<i8>,
    /// Dequantization scales of a last layer.
    pub dequant: Vec<f32>,
}

/// A quantized network: what a blob holds.
#[derive(Clone, Debug, PartialEq)]
pub struct QuantModel {
    /// The configuration.
    pub cfg: ModelConfig,
    /// Radar geometry.
    pub scan: ScanGeometry,
    /// Quantization per graph buffer.
    pub buffers: Vec<BufferRecord>,
    /// Tensors per graph op.
    pub ops: Vec<QuantOp>,
    /// Translation normalization mean.
    pub translation_mean: [f32; 3],
    /// Translation normalization std.
    pub translation_std: [f32; 3],
    /// The fix's one-σ error (along m, across m, yaw rad); zeros when not
    /// calibrated.
    pub fix_noise: [f32; 3],
}
