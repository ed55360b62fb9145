//! Post-training quantization (ARCHITECTURE.md §4): calibrate activation ranges on
//! real images through the float reference, then quantize every op.
//!
//! - activations: int8 per tensor *group* (a buffer with all tensors placed
//!   into it share one scale and zero point), asymmetric, from the
//!   calibrated range widened to include 0;
//! - weights: int8 symmetric per output channel (±127), BatchNorm folded
//!   into the convolution it follows, the stem's 3-channel broadcast summed;
//! - pre-activation BatchNorm on a shared buffer: a per-channel int8 affine
//!   (weight ±127 carries the sign, the channel scale the magnitude);
//! - bias int32 at s_in·s_w\[c\]; requantization by TFLite's Q31 multipliers;
//! - last layers: int32 accumulators dequantized to f32 with s_in·s_w\[c\];
//! - sigmoid: 256-entry table for its input's quantization, output 1/256, −128.

use radarloc_core::model::graph::{BufferKind, OpKind};
use radarloc_core::ScanGeometry;

use crate::error::ModelError;
pub use crate::quantized::{QuantModel, QuantOp};
use crate::reference::float::FloatModel;
use crate::reference::tflite::quantize_multiplier;
pub use crate::tools::groups::{
    buffer_quantization, fixed_quantization, quant_params, GroupRange, INPUT_QUANT, SIGMOID_QUANT,
};

/// The calibration report: one line per int8 quantization group that saw
/// values, with the op that first writes it, the range seen, the scale and
/// zero point chosen and the share of values clipped.
pub fn calibration_report(model: &FloatModel, ranges: &[GroupRange]) -> String {
    let g = model.graph();
    let resnet = crate::weights::names::is_resnet(model.config());
    let quant = buffer_quantization(g, ranges);
    let mut text = format!(
        "{:>5}  {:<34} {:>12} {:>12} {:>12} {:>5} {:>10}\n",
        "group", "first producer", "min", "max", "scale", "zp", "clipped %"
    );
    let int8 = |id: usize| g.buffers()[id].kind == BufferKind::Int8;
    for (id, r) in ranges
        .iter()
        .enumerate()
        // A range was seen (calibration) or given (trained ranges: no
        // values counted, nothing clipped to report).
        .filter(|&(id, r)| r.min <= r.max && int8(id))
    {
        let producer = g
            .ops()
            .iter()
            .find(|op| usize::from(g.buffers()[usize::from(op.output.buffer)].group) == id)
            .map_or_else(String::new, |op| {
                crate::weights::names::layer_name(op.tag, resnet)
            });
        let clipped = if r.count > 0 {
            format!("{:.4}", 100.0 * r.clipped as f64 / r.count as f64)
        } else {
            "–".to_string()
        };
        text.push_str(&format!(
            "{id:>5}  {producer:<34} {:>12.5} {:>12.5} {:>12.6} {:>5} {clipped:>10}\n",
            r.min, r.max, quant[id].scale, quant[id].zero_point,
        ));
    }
    text
}

/// Bias magnitudes are kept below this (so accumulators cannot overflow).
const BIAS_LIMIT: f64 = (1u32 << 24) as f64;

impl QuantOp {
    /// The one requantization multiplier and shift of `real`.
    fn set_multiplier(&mut self, real: f64) {
        let (m, s) = quantize_multiplier(real);
        self.multiplier = vec![m];
        self.shift = vec![s];
    }
}

const HISTOGRAM_BINS: usize = 4096;

/// Calibrates every group's range on `images` (Cartesian u8 images). With
/// `percentile < 100`, a second pass cuts each range at that two-sided
/// percentile; the values outside are counted as clipped.
pub fn calibrate(
    model: &FloatModel,
    images: &[Vec<u8>],
    percentile: f64,
) -> Result<Vec<GroupRange>, ModelError> {
    let g = model.graph();
    let mut ranges = vec![GroupRange::default(); g.buffer_count()];
    for image in images {
        model.forward_with(image, &mut |_, op, values| {
            let group = usize::from(g.buffers()[usize::from(op.output.buffer)].group);
            let r = &mut ranges[group];
            for &v in values {
                r.min = r.min.min(v);
                r.max = r.max.max(v);
            }
            r.count += values.len() as u64;
        })?;
    }
    for r in &mut ranges {
        (r.lo, r.hi) = (r.min.min(0.0), r.max.max(0.0));
    }
    if percentile < 100.0 {
        let mut hist = vec![vec![0u64; HISTOGRAM_BINS]; ranges.len()];
        for image in images {
            model.forward_with(image, &mut |_, op, values| {
                let group = usize::from(g.buffers()[usize::from(op.output.buffer)].group);
                let r = &ranges[group];
                let width = (r.max - r.min).max(f32::MIN_POSITIVE);
                for &v in values {
                    let bin = (((v - r.min) / width) * (HISTOGRAM_BINS - 1) as f32) as usize;
                    hist[group][bin.min(HISTOGRAM_BINS - 1)] += 1;
                }
            })?;
        }
        for (r, h) in ranges.iter_mut().zip(&hist) {
            if r.count == 0 {
                continue;
            }
            let tail = ((1.0 - percentile / 100.0) / 2.0 * r.count as f64) as u64;
            let bin_value =
                |b: usize| r.min + (r.max - r.min) * b as f32 / (HISTOGRAM_BINS - 1) as f32;
            let (mut lo_bin, mut seen) = (0, 0);
            while lo_bin < HISTOGRAM_BINS && seen + h[lo_bin] <= tail {
                seen += h[lo_bin];
                lo_bin += 1;
            }
            let (mut hi_bin, mut seen_hi) = (HISTOGRAM_BINS - 1, 0);
            while hi_bin > lo_bin && seen_hi + h[hi_bin] <= tail {
                seen_hi += h[hi_bin];
                hi_bin -= 1;
            }
            r.lo = bin_value(lo_bin).min(0.0);
            r.hi = bin_value(hi_bin).max(0.0);
            r.clipped = seen + seen_hi;
        }
    }
    Ok(ranges)
}

/// Symmetric per-channel int8 weights of `rows` (one row per output channel)
/// and the channel scales; `min_scale[c]` bounds each scale from below.
fn quantize_rows(rows: &[Vec<f64>], min_scale: &[f64]) -> (Vec<i8>, Vec<f64>) {
    let mut q = Vec::new();
    let mut scales = Vec::new();
    for (row, &floor) in rows.iter().zip(min_scale) {
        let max = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let s = (max / 127.0).max(floor);
        let s = if s > 0.0 { s } else { 1.0 };
        q.extend(
            row.iter()
                .map(|v| (v / s).round().clamp(-127.0, 127.0) as i8),
        );
        scales.push(s);
    }
    (q, scales)
}

/// Fills bias, multipliers (or the last layer's dequantization) of a
/// per-channel op from float biases and weight scales.
fn finish_channels(
    op: &mut QuantOp,
    bias: &[f64],
    w_scales: &[f64],
    s_in: f64,
    s_out: Option<f64>,
) {
    op.bias = bias
        .iter()
        .zip(w_scales)
        .map(|(b, s)| {
            (b / (s_in * s))
                .round()
                .clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
        })
        .collect();
    match s_out {
        Some(s_out) => {
            for s in w_scales {
                let (m, sh) = quantize_multiplier(s_in * s / s_out);
                op.multiplier.push(m);
                op.shift.push(sh);
            }
        }
        None => op.dequant = w_scales.iter().map(|s| (s_in * s) as f32).collect(),
    }
}

/// Quantizes `model` with calibrated `ranges`.
pub fn quantize(
    model: &FloatModel,
    ranges: &[GroupRange],
    scan: ScanGeometry,
) -> Result<QuantModel, ModelError> {
    let g = model.graph();
    let buffers = buffer_quantization(g, ranges);
    let scale = |b: u16| f64::from(buffers[usize::from(b)].scale);
    let mut ops = Vec::with_capacity(g.op_count());
    for (index, op) in g.ops().iter().enumerate() {
        let p = model
            .params(index)
            .ok_or_else(|| ModelError::Blob(format!("op {index} has no parameters")))?;
        let mut q = QuantOp::default();
        let out_buffer = &g.buffers()[usize::from(op.output.buffer)];
        let s_out = (out_buffer.kind == BufferKind::Int8).then(|| scale(op.output.buffer));
        let cout = usize::from(op.output.c);
        let s_in = if op.inputs[0].is_some() {
            scale(op.inputs[0].buffer)
        } else {
            0.0
        };
        match op.kind {
            OpKind::Conv { k, broadcast, .. } => {
                let cin = usize::from(op.in_channels());
                let (k, bc) = (usize::from(k), usize::from(broadcast));
                let kk = k * k;
                let bn = p.bn_affine();
                let mut rows = Vec::with_capacity(cout);
                let mut bias = Vec::with_capacity(cout);
                for co in 0..cout {
                    let (a, shift) = bn
                        .as_ref()
                        .map_or((1.0, 0.0), |(s, t)| (f64::from(s[co]), f64::from(t[co])));
                    let mut row = vec![0.0f64; cin * kk];
                    for ce in 0..cin * bc {
                        // Broadcast input channel ce reads plane ce mod cin: sum them.
                        for t in 0..kk {
                            row[(ce % cin) * kk + t] +=
                                f64::from(p.weight[(co * cin * bc + ce) * kk + t]);
                        }
                    }
                    row.iter_mut().for_each(|w| *w *= a);
                    let b = f64::from(p.bias.get(co).copied().unwrap_or(0.0));
                    bias.push(b * a + shift);
                    rows.push(row);
                }
                let floors: Vec<f64> = bias.iter().map(|b| b.abs() / (s_in * BIAS_LIMIT)).collect();
                let (w, scales) = quantize_rows(&rows, &floors);
                q.weights = w;
                q.weight_dims = [cout as u16, cin as u16, k as u16, k as u16];
                finish_channels(&mut q, &bias, &scales, s_in, s_out);
            }
            OpKind::Affine { .. } => {
                let (a, b) = p
                    .bn_affine()
                    .unwrap_or_else(|| (vec![1.0; cout], vec![0.0; cout]));
                let rows: Vec<Vec<f64>> = a.iter().map(|&v| vec![f64::from(v)]).collect();
                let bias: Vec<f64> = b.iter().map(|&v| f64::from(v)).collect();
                let floors: Vec<f64> = bias.iter().map(|b| b.abs() / (s_in * BIAS_LIMIT)).collect();
                let (w, scales) = quantize_rows(&rows, &floors);
                q.weights = w;
                q.weight_dims = [cout as u16, 1, 1, 1];
                finish_channels(&mut q, &bias, &scales, s_in, s_out);
            }
            OpKind::FullyConnected { .. } => {
                let cin = usize::from(op.in_channels());
                let rows: Vec<Vec<f64>> = p
                    .weight
                    .chunks_exact(cin)
                    .map(|r| r.iter().map(|&v| f64::from(v)).collect())
                    .collect();
                let bias: Vec<f64> = p.bias.iter().map(|&v| f64::from(v)).collect();
                let floors: Vec<f64> = bias.iter().map(|b| b.abs() / (s_in * BIAS_LIMIT)).collect();
                let (w, scales) = quantize_rows(&rows, &floors);
                q.weights = w;
                q.weight_dims = [cout as u16, cin as u16, 1, 1];
                finish_channels(&mut q, &bias, &scales, s_in, s_out);
            }
            // One requantization multiplier each.
            OpKind::Upsample2x => q.set_multiplier(s_in / s_out.unwrap_or(1.0)),
            OpKind::Mean { groups } => {
                q.set_multiplier(s_in / (f64::from(groups) * s_out.unwrap_or(1.0)))
            }
            OpKind::Mul => {
                q.set_multiplier(s_in * scale(op.inputs[1].buffer) / s_out.unwrap_or(1.0))
            }
            OpKind::Add { .. } => {
                let (s1, s2) = (s_in, scale(op.inputs[1].buffer));
                let twice_max = 2.0 * s1.max(s2);
                let reals = [
                    s1 / twice_max,
                    s2 / twice_max,
                    twice_max
                        / (f64::from(1u32 << radarloc_core::blob::format::ADD_LEFT_SHIFT)
                            * s_out.unwrap_or(1.0)),
                ];
                for r in reals {
                    let (m, s) = quantize_multiplier(r);
                    q.multiplier.push(m);
                    q.shift.push(s);
                }
            }
            OpKind::Sigmoid => {
                let z = f64::from(buffers[usize::from(op.inputs[0].buffer)].zero_point);
                q.table = (-128i32..=127)
                    .map(|v| {
                        let x = s_in * (f64::from(v) - z);
                        let y = 1.0 / (1.0 + (-x).exp());
                        ((y * 256.0).round() - 128.0).clamp(-128.0, 127.0) as i8
                    })
                    .collect();
            }
            OpKind::MaxPool { .. } | OpKind::AvgPool { .. } | OpKind::GlobalAvgPool => {
                let (a, b) = (
                    buffers[usize::from(op.inputs[0].buffer)],
                    buffers[usize::from(op.output.buffer)],
                );
                if a != b {
                    return Err(ModelError::Blob(format!(
                        "op {index}: pool input and output quantization differ"
                    )));
                }
            }
            OpKind::Quantize => {}
        }
        ops.push(q);
    }
    let (translation_mean, translation_std) = model.weights().normalization();
    Ok(QuantModel {
        cfg: *model.config(),
        scan,
        buffers,
        ops,
        translation_mean,
        translation_std,
        fix_noise: [0.0; 3],
    })
}

/// One packing run: the float model as quantized (equalized unless
/// `equalize` is false), its calibrated ranges, the quantized model and
/// what equalization changed.
#[derive(Debug)]
pub struct Packed {
    /// The float network the int8 one approximates, layer for layer.
    pub float: FloatModel,
    /// Its calibrated group ranges.
    pub ranges: Vec<GroupRange>,
    /// The quantized model.
    pub quant: QuantModel,
    /// The channels stretched.
    pub equalization: crate::tools::equalize::Equalization,
}

/// Equalizes (optionally), calibrates on `images` at `percentile` and
/// quantizes `model`: what `radarloc pack` does, deterministic in its inputs.
pub fn pack(
    model: &FloatModel,
    images: &[Vec<u8>],
    percentile: f64,
    equalize: bool,
    scan: ScanGeometry,
) -> Result<Packed, ModelError> {
    let (float, equalization) = if equalize {
        let (w, e) = crate::tools::equalize::equalize(model, images)?;
        (FloatModel::new(*model.config(), w)?, e)
    } else {
        (
            FloatModel::new(*model.config(), model.weights().clone())?,
            Default::default(),
        )
    };
    let ranges = calibrate(&float, images, percentile)?;
    let quant = quantize(&float, &ranges, scan)?;
    Ok(Packed {
        float,
        ranges,
        quant,
        equalization,
    })
}

/// Quantizes `model` with the activation ranges quantization-aware
/// training learned for it (no calibration, no equalization: the weights
/// were trained for exactly these ranges): `radarloc pack --ranges`.
pub fn pack_trained(
    model: &FloatModel,
    trained: &crate::tools::trained_ranges::TrainedRanges,
    scan: ScanGeometry,
) -> Result<Packed, ModelError> {
    let float = FloatModel::new(*model.config(), model.weights().clone())?;
    let ranges = trained.group_ranges(float.config(), float.graph())?;
    let quant = quantize(&float, &ranges, scan)?;
    Ok(Packed {
        float,
        ranges,
        quant,
        equalization: Default::default(),
    })
}
