//! Range equalization across a concatenation, before quantization.
//!
//! A DenseNet block's buffer holds the channels of several producers (the
//! stem or transition, then every layer's 3×3 conv), and int8 gives the
//! whole buffer one scale (ARCHITECTURE.md §4: a pool or a concatenation cannot
//! requantize). The producers' ranges differ by up to 50×: MICRO's stem
//! writes values of RMS 0.8 into a buffer whose range is [−42, 25], so it
//! keeps about 5 bits, and its error (SQNR 24.7 dB) is what every later
//! layer inherits (`radarloc quant-error`).
//!
//! The fix changes the weights, not the arithmetic: a producer's output
//! channel c is multiplied by k_c > 0 and every reader of that channel
//! divides it out again. This is exact in real numbers wherever the
//! channel only passes through positively homogeneous ops (ReLU, max and
//! average pooling) and is read by per-channel BatchNorms (a DenseNet's
//! norm1, transition and final norms): the producer's BatchNorm γ, β (or
//! its conv weights and bias) scale by k_c, the reader's γ by 1/k_c and its
//! running mean by k_c. Each channel's k_c stretches its calibrated range
//! to fill the group's. The quantized network then gets, in effect, one
//! scale per channel — with no change to the blob, the kernels or the
//! integer reference. (Cross-layer equalization in the spirit of Nagel et
//! al., "Data-Free Quantization Through Weight Equalization and Bias
//! Correction", 2019, applied to concatenations.)
//!
//! A group with any other reader or writer (a conv reading a U-Net
//! concatenation, an add, a mean, the sigmoid) is left as it is.

use radarloc_core::model::graph::{BufferKind, Op, OpKind};

use crate::error::ModelError;
use crate::reference::float::FloatModel;
use crate::weights::names::{is_resnet, op_tensors};
use crate::weights::Weights;

/// The largest stretch of one channel (a near-dead channel is not blown up
/// past what its few values can use).
pub const MAX_STRETCH: f32 = 64.0;

/// What [`equalize`] changed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Equalization {
    /// Per equalized group: (group, channels stretched, geometric-mean stretch).
    pub groups: Vec<(usize, usize, f32)>,
}

/// Per-channel (min, max) of every conv's output on `images`.
fn conv_channel_ranges(
    model: &FloatModel,
    images: &[Vec<u8>],
) -> Result<Vec<Vec<(f32, f32)>>, ModelError> {
    let g = model.graph();
    let mut ranges: Vec<Vec<(f32, f32)>> = g
        .ops()
        .iter()
        .map(|op| vec![(0.0, 0.0); usize::from(op.output.c)])
        .collect();
    for image in images {
        model.forward_with(image, &mut |index, op, values| {
            if !matches!(op.kind, OpKind::Conv { .. }) {
                return;
            }
            let c = usize::from(op.output.c).max(1);
            let plane = values.len() / c;
            for (ch, r) in ranges[index].iter_mut().enumerate() {
                for &v in &values[ch * plane..(ch + 1) * plane] {
                    r.0 = r.0.min(v);
                    r.1 = r.1.max(v);
                }
            }
        })?;
    }
    Ok(ranges)
}

/// The (buffer, channel) pairs an op reads, in its input channel order.
fn input_channels(op: &Op) -> Vec<(usize, usize)> {
    op.inputs
        .iter()
        .filter(|v| v.is_some())
        .flat_map(|v| {
            (0..usize::from(v.c)).map(move |i| (usize::from(v.buffer), usize::from(v.c0) + i))
        })
        .collect()
}

/// The groups whose every writer is a conv or a pool and whose every reader
/// is a per-channel BatchNorm or a pool (within the group).
fn equalizable_groups(model: &FloatModel) -> Vec<bool> {
    let g = model.graph();
    let group_of = |b: u16| usize::from(g.buffers()[usize::from(b)].group);
    let mut ok = vec![true; g.buffer_count()];
    let mut convs = vec![0usize; g.buffer_count()];
    for op in g.ops() {
        let out_group = group_of(op.output.buffer);
        let pool = matches!(op.kind, OpKind::MaxPool { .. } | OpKind::AvgPool { .. });
        match op.kind {
            OpKind::Conv { .. } => convs[out_group] += 1,
            _ if pool => {}
            _ => ok[out_group] = false,
        }
        for v in op.inputs.iter().filter(|v| v.is_some()) {
            let in_group = group_of(v.buffer);
            let reader_ok =
                matches!(op.kind, OpKind::Affine { .. }) || (pool && in_group == out_group);
            if !reader_ok {
                ok[in_group] = false;
            }
        }
    }
    g.buffers()
        .iter()
        .enumerate()
        .map(|(i, b)| ok[i] && convs[i] > 1 && b.kind == BufferKind::Int8)
        .collect()
}

fn scale_tensor_rows(w: &mut Weights, name: &str, k: &[f32]) {
    if let Some(t) = w.get_mut(name) {
        let row = t.data.len() / k.len().max(1);
        for (chunk, &kc) in t.data.chunks_mut(row.max(1)).zip(k) {
            chunk.iter_mut().for_each(|v| *v *= kc);
        }
    }
}

/// Equalizes `model`'s concatenation groups on calibration `images`:
/// returns weights computing the same function (to f32 rounding) whose
/// channels fill their group's range, and what changed.
pub fn equalize(
    model: &FloatModel,
    images: &[Vec<u8>],
) -> Result<(Weights, Equalization), ModelError> {
    let g = model.graph();
    let resnet = is_resnet(model.config());
    let ranges = conv_channel_ranges(model, images)?;
    let groups = equalizable_groups(model);
    let group_of = |b: u16| usize::from(g.buffers()[usize::from(b)].group);
    // The group's range: the union over its convs' channels.
    let mut span = vec![(0.0f32, 0.0f32); g.buffer_count()];
    for (op, r) in g.ops().iter().zip(&ranges) {
        let gi = group_of(op.output.buffer);
        if groups[gi] && matches!(op.kind, OpKind::Conv { .. }) {
            for &(lo, hi) in r {
                span[gi] = (span[gi].0.min(lo), span[gi].1.max(hi));
            }
        }
    }
    // Each conv channel's stretch, then each buffer channel's, through the pools.
    let mut stretch: Vec<Vec<f32>> = g
        .buffers()
        .iter()
        .map(|b| vec![1.0; usize::from(b.shape.c)])
        .collect();
    let mut weights = model.weights().clone();
    let mut report = Equalization::default();
    let mut log_sum = vec![(0usize, 0.0f64); g.buffer_count()];
    for (op, r) in g.ops().iter().zip(&ranges) {
        let gi = group_of(op.output.buffer);
        if !groups[gi] {
            continue;
        }
        let (out_b, c0) = (usize::from(op.output.buffer), usize::from(op.output.c0));
        let k: Vec<f32> = match op.kind {
            OpKind::Conv { .. } => r
                .iter()
                .map(|&(lo, hi)| {
                    let up = if hi > 0.0 {
                        span[gi].1 / hi
                    } else {
                        f32::INFINITY
                    };
                    let down = if lo < 0.0 {
                        span[gi].0 / lo
                    } else {
                        f32::INFINITY
                    };
                    let k = up.min(down);
                    if k.is_finite() {
                        k.clamp(1.0, MAX_STRETCH)
                    } else {
                        1.0
                    }
                })
                .collect(),
            // A pool carries its input channels' stretch.
            _ => input_channels(op)
                .iter()
                .map(|&(b, c)| stretch[b][c])
                .collect(),
        };
        for (i, &kc) in k.iter().enumerate() {
            stretch[out_b][c0 + i] = kc;
        }
        if let OpKind::Conv { .. } = op.kind {
            let t = op_tensors(op, resnet);
            match t.bn {
                Some((bn, _)) => {
                    scale_tensor_rows(&mut weights, &format!("{bn}.weight"), &k);
                    scale_tensor_rows(&mut weights, &format!("{bn}.bias"), &k);
                }
                None => {
                    if let Some((w, _)) = &t.weight {
                        scale_tensor_rows(&mut weights, w, &k);
                    }
                    if let Some((b, _)) = &t.bias {
                        scale_tensor_rows(&mut weights, b, &k);
                    }
                }
            }
            let e = &mut log_sum[gi];
            for &kc in &k {
                e.0 += usize::from(kc > 1.0);
                e.1 += f64::from(kc).ln();
            }
        }
    }
    // Readers divide the stretch out.
    for op in g.ops() {
        if !matches!(op.kind, OpKind::Affine { .. }) {
            continue;
        }
        let chans = input_channels(op);
        if !chans
            .iter()
            .all(|&(b, _)| groups[usize::from(g.buffers()[b].group)])
        {
            continue;
        }
        let k: Vec<f32> = chans.iter().map(|&(b, c)| stretch[b][c]).collect();
        if let Some((bn, _)) = op_tensors(op, resnet).bn {
            let inv: Vec<f32> = k.iter().map(|v| 1.0 / v).collect();
            scale_tensor_rows(&mut weights, &format!("{bn}.weight"), &inv);
            scale_tensor_rows(&mut weights, &format!("{bn}.running_mean"), &k);
        }
    }
    for (gi, &(n, sum)) in log_sum.iter().enumerate() {
        if groups[gi] {
            let channels: usize = g
                .ops()
                .iter()
                .filter(|op| {
                    matches!(op.kind, OpKind::Conv { .. }) && group_of(op.output.buffer) == gi
                })
                .map(|op| usize::from(op.output.c))
                .sum();
            report
                .groups
                .push((gi, n, (sum / channels.max(1) as f64).exp() as f32));
        }
    }
    Ok((weights, report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use radarloc_core::model::MICRO;

    fn images() -> Vec<Vec<u8>> {
        (0..3u32)
            .map(|k| {
                (0..MICRO.input.pixels() as u32)
                    .map(|i| (i.wrapping_mul(2_654_435_761).wrapping_add(k << 20) >> 24) as u8)
                    .collect()
            })
            .collect()
    }

    /// The equalized weights compute the same network, they stretch the
    /// dense blocks' channels, and a second pass finds nothing to stretch.
    #[test]
    fn equalization_preserves_the_function_and_fills_the_groups() {
        let model = FloatModel::new(MICRO, Weights::init(&MICRO, 4)).unwrap();
        let imgs = images();
        let (w, report) = equalize(&model, &imgs).unwrap();
        // The three dense blocks.
        assert_eq!(report.groups.len(), 3, "{report:?}");
        assert!(
            report.groups.iter().all(|&(_, n, k)| n > 0 && k > 1.0),
            "{report:?}"
        );
        let eq = FloatModel::new(MICRO, w).unwrap();
        for image in &imgs {
            let (a, b) = (model.forward(image).unwrap(), eq.forward(image).unwrap());
            for (x, y) in a
                .p_norm
                .iter()
                .chain(&a.log_q)
                .zip(b.p_norm.iter().chain(&b.log_q))
            {
                assert!((x - y).abs() <= 1e-4 * (1.0 + x.abs()), "{a:?} vs {b:?}");
            }
        }
        let (_, again) = equalize(&eq, &imgs).unwrap();
        for &(_, _, k) in &again.groups {
            assert!(k < 1.01, "{again:?}");
        }
    }
}
