//! The integer reference: runs a [`QuantModel`] with plain loops, exactly
//! the arithmetic of ARCHITECTURE.md §4 / `docs/blob-format.md`, nothing optimized.
//! It shares no kernel code with the core: the core must match it bit for
//! bit, layer by layer. Accumulators wrap modulo 2³², as the format defines.

use radarloc_core::blob::format::ADD_LEFT_SHIFT;
use radarloc_core::blob::BufferRecord;
use radarloc_core::model::graph::{Branch, BufferKind, Op, OpKind, View};

use crate::error::ModelError;
use crate::graph::{host_graph, HostGraph};
use crate::quantized::{QuantModel, QuantOp};
use crate::reference::float::{
    input_planes, upsample2x, view_data, zeroed_buffers, ConvGeometry, RawOutput,
};
use crate::reference::tflite::{multiply_by_quantized_multiplier as mbqm, rounded_mean};

/// What one op produced.
#[derive(Clone, Debug, PartialEq)]
pub enum LayerOutput<'a> {
    /// int8 activations (CHW of the output view).
    Int8(&'a [i8]),
    /// The f32 outputs of a last layer.
    F32(&'a [f32]),
}

impl<'a> From<radarloc_core::LayerOutput<'a>> for LayerOutput<'a> {
    fn from(out: radarloc_core::LayerOutput<'a>) -> Self {
        match out {
            radarloc_core::LayerOutput::Int8(v) => Self::Int8(v),
            radarloc_core::LayerOutput::F32(v) => Self::F32(v),
        }
    }
}

impl LayerOutput<'_> {
    /// Little-endian bytes (what the checksum covers).
    pub fn to_bytes(&self) -> Vec<u8> {
        match self {
            Self::Int8(v) => v.iter().map(|&x| x as u8).collect(),
            Self::F32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }

    /// CRC-32 of [`Self::to_bytes`]: the per-layer checksum.
    pub fn checksum(&self) -> u32 {
        crc32fast::hash(&self.to_bytes())
    }
}

/// A quantized model ready to run on the host.
#[derive(Debug)]
pub struct IntModel {
    model: QuantModel,
    graph: Box<HostGraph>,
}

fn clamp8(v: i32, lo: i32) -> i8 {
    v.clamp(lo, 127) as i8
}

impl IntModel {
    /// Wraps a quantized model.
    pub fn new(model: QuantModel) -> Self {
        let graph = host_graph(&model.cfg);
        Self { model, graph }
    }

    /// The quantized model.
    pub fn model(&self) -> &QuantModel {
        &self.model
    }

    /// The graph.
    pub fn graph(&self) -> &HostGraph {
        &self.graph
    }

    /// Runs one Cartesian image.
    pub fn forward(&self, image: &[u8]) -> Result<RawOutput, ModelError> {
        self.forward_with(image, &mut |_, _, _| {})
    }

    /// Runs one image, calling `hook(op index, op, output)` after every op.
    pub fn forward_with(
        &self,
        image: &[u8],
        hook: &mut dyn FnMut(usize, &Op, LayerOutput<'_>),
    ) -> Result<RawOutput, ModelError> {
        let g = &*self.graph;
        let mut bufs: Vec<Vec<i8>> = zeroed_buffers(&self.model.cfg, g, image)?;
        let mut out = RawOutput::default();
        for (index, op) in g.ops().iter().enumerate() {
            let q = &self.model.ops[index];
            let ob = usize::from(op.output.buffer);
            if g.buffers()[ob].kind == BufferKind::Output {
                let v = self.last_layer(op, q, &bufs);
                let v3 = [v[0], v[1], v[2]];
                match op.tag.branch() {
                    Some(Branch::Translation) => out.p_norm = v3,
                    Some(Branch::Rotation) | None => out.log_q = v3,
                }
                hook(index, op, LayerOutput::F32(&v));
                continue;
            }
            let result = self.run_op(op, q, &bufs, image);
            let plane = g.buffers()[ob].shape.plane();
            let start = usize::from(op.output.c0) * plane;
            bufs[ob][start..start + result.len()].copy_from_slice(&result);
            hook(index, op, LayerOutput::Int8(&result));
        }
        Ok(out)
    }

    fn quant(&self, v: View) -> BufferRecord {
        self.model.buffers[usize::from(v.buffer)]
    }

    fn last_layer(&self, op: &Op, q: &QuantOp, bufs: &[Vec<i8>]) -> Vec<f32> {
        let x = view_data(&self.graph, bufs, op.inputs[0]);
        let z = i32::from(self.quant(op.inputs[0]).zero_point);
        let cin = x.len();
        (0..usize::from(op.output.c))
            .map(|o| {
                let mut acc = q.bias[o];
                for (i, &v) in x.iter().enumerate() {
                    acc = acc.wrapping_add(i32::from(q.weights[o * cin + i]) * (i32::from(v) - z));
                }
                acc as f32 * q.dequant[o]
            })
            .collect()
    }

    fn run_op(&self, op: &Op, q: &QuantOp, bufs: &[Vec<i8>], image: &[u8]) -> Vec<i8> {
        let g = &*self.graph;
        let shape_of = |v: View| g.buffers()[usize::from(v.buffer)].shape;
        let out_shape = shape_of(op.output);
        let (oh, ow) = (usize::from(out_shape.h), usize::from(out_shape.w));
        let cout = usize::from(op.output.c);
        let zo = i32::from(self.quant(op.output).zero_point);
        let zi = if op.inputs[0].is_some() {
            i32::from(self.quant(op.inputs[0]).zero_point)
        } else {
            0
        };
        let input = |k: usize| view_data(g, bufs, op.inputs[k]);
        let requant = |acc: i32, c: usize, relu: bool| {
            clamp8(
                mbqm(acc, q.multiplier[c], q.shift[c]).wrapping_add(zo),
                if relu { zo } else { -128 },
            )
        };
        match op.kind {
            OpKind::Quantize => image.iter().map(|&p| (i32::from(p) - 128) as i8).collect(),
            OpKind::Conv {
                k,
                stride,
                pad,
                relu,
                ..
            } => {
                let planes = input_planes(g, bufs, op);
                let cg = ConvGeometry::of(g, op, k, stride, pad);
                let kk = cg.k * cg.k;
                let cin = planes.len();
                let mut y = Vec::with_capacity(cout * oh * ow);
                for co in 0..cout {
                    for oy in 0..oh {
                        for ox in 0..ow {
                            let mut acc = q.bias[co];
                            for (ci, plane) in planes.iter().enumerate() {
                                for (t, i) in cg.taps(oy, ox) {
                                    let w = i32::from(q.weights[(co * cin + ci) * kk + t]);
                                    acc = acc.wrapping_add(w * (i32::from(plane[i]) - zi));
                                }
                            }
                            y.push(requant(acc, co, relu));
                        }
                    }
                }
                y
            }
            OpKind::Affine { relu } => {
                let plane = oh * ow;
                input(0)
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| {
                        let c = i / plane;
                        requant(
                            q.bias[c].wrapping_add(i32::from(q.weights[c]) * (i32::from(v) - zi)),
                            c,
                            relu,
                        )
                    })
                    .collect()
            }
            OpKind::MaxPool { k, stride, pad } => window_pool(
                &ConvGeometry::of(g, op, k, stride, pad),
                input(0),
                (oh, ow),
                true,
            ),
            OpKind::AvgPool { k, stride } => window_pool(
                &ConvGeometry::of(g, op, k, stride, 0),
                input(0),
                (oh, ow),
                false,
            ),
            OpKind::GlobalAvgPool => {
                let plane = shape_of(op.inputs[0]).plane();
                input(0)
                    .chunks_exact(plane)
                    .map(|c| {
                        clamp8(
                            rounded_mean(c.iter().map(|&v| i32::from(v)).sum(), plane as i32),
                            -128,
                        )
                    })
                    .collect()
            }
            OpKind::Upsample2x => upsample2x(input(0), &ConvGeometry::of(g, op, 1, 1, 0))
                .into_iter()
                .map(|v| requant(i32::from(v) - zi, 0, false))
                .collect(),
            OpKind::Mean { groups } => {
                let x = input(0);
                let n = cout * oh * ow;
                (0..n)
                    .map(|i| {
                        let acc: i32 = (0..usize::from(groups))
                            .map(|gi| i32::from(x[gi * n + i]) - zi)
                            .sum();
                        requant(acc, 0, false)
                    })
                    .collect()
            }
            OpKind::Sigmoid => input(0)
                .iter()
                .map(|&v| q.table[(i32::from(v) + 128) as usize])
                .collect(),
            OpKind::Mul => {
                let zb = i32::from(self.quant(op.inputs[1]).zero_point);
                input(0)
                    .iter()
                    .zip(input(1))
                    .map(|(&a, &b)| requant((i32::from(a) - zi) * (i32::from(b) - zb), 0, false))
                    .collect()
            }
            OpKind::Add { relu } => {
                let zb = i32::from(self.quant(op.inputs[1]).zero_point);
                input(0)
                    .iter()
                    .zip(input(1))
                    .map(|(&a, &b)| {
                        let a = mbqm(
                            (i32::from(a) - zi) << ADD_LEFT_SHIFT,
                            q.multiplier[0],
                            q.shift[0],
                        );
                        let b = mbqm(
                            (i32::from(b) - zb) << ADD_LEFT_SHIFT,
                            q.multiplier[1],
                            q.shift[1],
                        );
                        requant(a.wrapping_add(b), 2, relu)
                    })
                    .collect()
            }
            OpKind::FullyConnected { relu } => {
                let x = input(0);
                let cin = x.len();
                (0..cout)
                    .map(|o| {
                        let mut acc = q.bias[o];
                        for (i, &v) in x.iter().enumerate() {
                            acc = acc.wrapping_add(
                                i32::from(q.weights[o * cin + i]) * (i32::from(v) - zi),
                            );
                        }
                        requant(acc, o, relu)
                    })
                    .collect()
            }
        }
    }
}

/// Max (`is_max`) or average pool of every plane of `x` over the windows
/// of `cg`; the average rounds half away from zero (TFLite's AVERAGE_POOL_2D).
fn window_pool(cg: &ConvGeometry, x: &[i8], (oh, ow): (usize, usize), is_max: bool) -> Vec<i8> {
    let mut y = Vec::with_capacity(x.len() / (cg.ih * cg.iw).max(1) * oh * ow);
    for plane in x.chunks_exact(cg.ih * cg.iw) {
        for oy in 0..oh {
            for ox in 0..ow {
                let mut max = i32::MIN;
                let (mut sum, mut count) = (0i32, 0i32);
                for (_, i) in cg.taps(oy, ox) {
                    let v = i32::from(plane[i]);
                    max = max.max(v);
                    sum += v;
                    count += 1;
                }
                y.push(if is_max {
                    max as i8
                } else {
                    clamp8(rounded_mean(sum, count), -128)
                });
            }
        }
    }
    y
}
