//! Quantization groups: the calibrated range of a group, the fixed
//! quantization of the input and the sigmoid, and every buffer's int8
//! parameters from the ranges. Below both calibration ([`super::ptq`])
//! and trained ranges ([`super::trained_ranges`]), which share it.

use radarloc_core::blob::BufferRecord;
use radarloc_core::model::graph::{BufferKind, OpKind};

use crate::graph::HostGraph;

/// The input image's fixed quantization: real = pixel/255, q = pixel − 128.
pub const INPUT_QUANT: BufferRecord = BufferRecord {
    scale: 1.0 / 255.0,
    zero_point: -128,
};
/// The sigmoid's fixed output quantization.
pub const SIGMOID_QUANT: BufferRecord = BufferRecord {
    scale: 1.0 / 256.0,
    zero_point: -128,
};
/// The calibrated range of one quantization group.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupRange {
    /// Smallest value seen.
    pub min: f32,
    /// Largest value seen.
    pub max: f32,
    /// Values seen.
    pub count: u64,
    /// Values outside the range finally used (percentile calibration).
    pub clipped: u64,
    /// The range used.
    pub lo: f32,
    /// The range used.
    pub hi: f32,
}

impl Default for GroupRange {
    fn default() -> Self {
        Self {
            min: f32::INFINITY,
            max: f32::NEG_INFINITY,
            count: 0,
            clipped: 0,
            lo: 0.0,
            hi: 0.0,
        }
    }
}

/// Asymmetric int8 parameters covering [lo, hi] (which contains 0).
pub fn quant_params(lo: f32, hi: f32) -> BufferRecord {
    let (lo, hi) = (f64::from(lo.min(0.0)), f64::from(hi.max(0.0)));
    let scale = if hi > lo {
        (hi - lo) / 255.0
    } else {
        1.0 / 255.0
    };
    let zp = (-128.0 - lo / scale).round().clamp(-128.0, 127.0);
    BufferRecord {
        scale: scale as f32,
        zero_point: zp as i8,
    }
}

/// The groups whose quantization is fixed (the input's, the sigmoid
/// output's), by group; `None` where it is calibrated (or trained).
pub fn fixed_quantization(g: &HostGraph) -> Vec<Option<BufferRecord>> {
    let mut fixed: Vec<Option<BufferRecord>> = vec![None; g.buffer_count()];
    for op in g.ops() {
        let group = usize::from(g.buffers()[usize::from(op.output.buffer)].group);
        match op.kind {
            OpKind::Quantize => fixed[group] = Some(INPUT_QUANT),
            OpKind::Sigmoid => fixed[group] = Some(SIGMOID_QUANT),
            // Calibrated.
            OpKind::Conv { .. }
            | OpKind::Affine { .. }
            | OpKind::MaxPool { .. }
            | OpKind::AvgPool { .. }
            | OpKind::Upsample2x
            | OpKind::Mean { .. }
            | OpKind::Mul
            | OpKind::Add { .. }
            | OpKind::GlobalAvgPool
            | OpKind::FullyConnected { .. } => {}
        }
    }
    fixed
}

/// Per-buffer quantization: fixed for the input and the sigmoid's output,
/// calibrated for everything else, shared within each group.
pub fn buffer_quantization(g: &HostGraph, ranges: &[GroupRange]) -> Vec<BufferRecord> {
    let fixed = fixed_quantization(g);
    g.buffers()
        .iter()
        .map(|b| {
            let group = usize::from(b.group);
            match b.kind {
                // f32 outputs: not int8, the record is a placeholder.
                BufferKind::Output => BufferRecord {
                    scale: 1.0,
                    zero_point: 0,
                },
                BufferKind::Int8 => {
                    fixed[group].unwrap_or_else(|| quant_params(ranges[group].lo, ranges[group].hi))
                }
            }
        })
        .collect()
}
