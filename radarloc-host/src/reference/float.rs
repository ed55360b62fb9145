//! The f32 reference: the network exactly as trained (BatchNorm unfolded,
//! the stem seeing its grey input broadcast to 3 channels), one plain loop
//! per op over CHW planes. No quantization anywhere.

use radarloc_core::model::graph::{Branch, BufferKind, Op, OpKind, View};
use radarloc_core::model::{Encoder, ModelConfig};

use crate::error::ModelError;
use crate::graph::{host_graph, HostGraph};
use crate::weights::names::{op_tensors, BN_EPS};
use crate::weights::Weights;

/// A BatchNorm in eval mode.
#[derive(Clone, Debug)]
pub(crate) struct BatchNorm {
    pub(crate) gamma: Vec<f32>,
    pub(crate) beta: Vec<f32>,
    pub(crate) mean: Vec<f32>,
    /// sqrt(var + ε).
    pub(crate) std: Vec<f32>,
}

impl BatchNorm {
    fn apply(&self, c: usize, x: f32) -> f32 {
        (x - self.mean[c]) / self.std[c] * self.gamma[c] + self.beta[c]
    }
}

/// The trained tensors of one op.
#[derive(Clone, Debug, Default)]
pub(crate) struct FloatParams {
    pub(crate) weight: Vec<f32>,
    pub(crate) bias: Vec<f32>,
    pub(crate) bn: Option<BatchNorm>,
}

impl FloatParams {
    /// BatchNorm as (scale, shift) per channel: y = scale·x + shift.
    pub(crate) fn bn_affine(&self) -> Option<(Vec<f32>, Vec<f32>)> {
        self.bn.as_ref().map(|bn| {
            let scale: Vec<f32> = bn.gamma.iter().zip(&bn.std).map(|(g, s)| g / s).collect();
            let shift = bn
                .beta
                .iter()
                .zip(&bn.mean)
                .zip(&scale)
                .map(|((b, m), a)| b - m * a)
                .collect();
            (scale, shift)
        })
    }
}

/// The network's raw outputs.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RawOutput {
    /// Normalized translation.
    pub p_norm: [f32; 3],
    /// Rotation as log q.
    pub log_q: [f32; 3],
}

/// A configuration with its float weights, ready to run.
#[derive(Debug)]
pub struct FloatModel {
    cfg: ModelConfig,
    graph: Box<HostGraph>,
    params: Vec<FloatParams>,
    weights: Weights,
}

impl FloatModel {
    /// Binds `weights` to `cfg`, checking every tensor's presence and shape.
    pub fn new(cfg: ModelConfig, weights: Weights) -> Result<Self, ModelError> {
        cfg.check().map_err(|e| ModelError::Config {
            name: cfg.name.into(),
            message: e.to_string(),
        })?;
        let graph = host_graph(&cfg);
        if graph.overflowed() {
            return Err(ModelError::Config {
                name: cfg.name.into(),
                message: "graph exceeds the host capacity".into(),
            });
        }
        let resnet = matches!(cfg.encoder, Encoder::ResNet(_));
        let mut params = Vec::with_capacity(graph.op_count());
        for op in graph.ops() {
            let t = op_tensors(op, resnet);
            let mut p = FloatParams::default();
            if let Some((name, shape)) = &t.weight {
                p.weight = weights.expect(name, shape)?.data.clone();
            }
            if let Some((name, shape)) = &t.bias {
                p.bias = weights.expect(name, shape)?.data.clone();
            }
            if let Some((bn, c)) = &t.bn {
                let get = |f: &str| {
                    weights
                        .expect(&format!("{bn}.{f}"), &[*c])
                        .map(|t| t.data.clone())
                };
                p.bn = Some(BatchNorm {
                    gamma: get("weight")?,
                    beta: get("bias")?,
                    mean: get("running_mean")?,
                    std: get("running_var")?
                        .iter()
                        .map(|v| (v + BN_EPS).sqrt())
                        .collect(),
                });
            }
            params.push(p);
        }
        Ok(Self {
            cfg,
            graph,
            params,
            weights,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ModelConfig {
        &self.cfg
    }

    /// The graph.
    pub fn graph(&self) -> &HostGraph {
        &self.graph
    }

    /// The weights.
    pub fn weights(&self) -> &Weights {
        &self.weights
    }

    pub(crate) fn params(&self, op: usize) -> Option<&FloatParams> {
        self.params.get(op)
    }

    /// Runs one Cartesian image (u8, W×W, row 0 forward).
    pub fn forward(&self, image: &[u8]) -> Result<RawOutput, ModelError> {
        self.forward_with(image, &mut |_, _, _| {})
    }

    /// Runs one image, calling `hook(op index, op, output values)` after every op.
    pub fn forward_with(
        &self,
        image: &[u8],
        hook: &mut dyn FnMut(usize, &Op, &[f32]),
    ) -> Result<RawOutput, ModelError> {
        let g = &*self.graph;
        let mut bufs: Vec<Vec<f32>> = zeroed_buffers(&self.cfg, g, image)?;
        let mut out = RawOutput::default();
        for (index, op) in g.ops().iter().enumerate() {
            let p = &self.params[index];
            let result = run_op(g, op, p, &bufs, image);
            let ob = usize::from(op.output.buffer);
            if g.buffers()[ob].kind == BufferKind::Output {
                let v = [result[0], result[1], result[2]];
                match op.tag.branch() {
                    Some(Branch::Translation) => out.p_norm = v,
                    Some(Branch::Rotation) | None => out.log_q = v,
                }
            }
            let plane = g.buffers()[ob].shape.plane();
            let start = usize::from(op.output.c0) * plane;
            bufs[ob][start..start + result.len()].copy_from_slice(&result);
            hook(index, op, &result);
        }
        Ok(out)
    }
}

/// One zeroed vector per graph buffer, after checking `image` is one input image.
pub(crate) fn zeroed_buffers<T: Default + Clone>(
    cfg: &ModelConfig,
    g: &HostGraph,
    image: &[u8],
) -> Result<Vec<Vec<T>>, ModelError> {
    let w = usize::from(cfg.input.width);
    if image.len() != w * w {
        return Err(ModelError::Config {
            name: cfg.name.into(),
            message: format!("input image of {} bytes, expected {}", image.len(), w * w),
        });
    }
    Ok(g.buffers()
        .iter()
        .map(|b| vec![T::default(); b.shape.elems()])
        .collect())
}

/// The channel planes of `op`'s (concatenated) inputs, in channel order.
pub(crate) fn input_planes<'a, T>(g: &HostGraph, bufs: &'a [Vec<T>], op: &Op) -> Vec<&'a [T]> {
    let s = g.buffers()[usize::from(op.inputs[0].buffer)].shape;
    op.inputs
        .iter()
        .filter(|v| v.is_some())
        .flat_map(|v| view_data(g, bufs, *v).chunks_exact(s.plane()))
        .collect()
}

/// The values of `view` (its channels' planes, contiguous in CHW).
pub(crate) fn view_data<'a, T>(g: &HostGraph, bufs: &'a [Vec<T>], view: View) -> &'a [T] {
    let b = &g.buffers()[usize::from(view.buffer)];
    let plane = b.shape.plane();
    let start = usize::from(view.c0) * plane;
    &bufs[usize::from(view.buffer)][start..start + usize::from(view.c) * plane]
}

pub(crate) fn run_op(
    g: &HostGraph,
    op: &Op,
    p: &FloatParams,
    bufs: &[Vec<f32>],
    image: &[u8],
) -> Vec<f32> {
    let shape_of = |v: View| g.buffers()[usize::from(v.buffer)].shape;
    let out_shape = shape_of(op.output);
    let (oh, ow) = (usize::from(out_shape.h), usize::from(out_shape.w));
    let cout = usize::from(op.output.c);
    let input = |k: usize| view_data(g, bufs, op.inputs[k]);
    match op.kind {
        OpKind::Quantize => image.iter().map(|&v| f32::from(v) / 255.0).collect(),
        OpKind::Conv {
            k,
            stride,
            pad,
            relu,
            broadcast,
            ..
        } => {
            let planes = input_planes(g, bufs, op);
            let geometry = ConvGeometry::of(g, op, k, stride, pad);
            let mut y = conv2d(&planes, usize::from(broadcast), &p.weight, cout, &geometry);
            for (c, plane) in y.chunks_exact_mut(oh * ow).enumerate() {
                for v in plane {
                    if let Some(b) = p.bias.get(c) {
                        *v += b;
                    }
                    if let Some(bn) = &p.bn {
                        *v = bn.apply(c, *v);
                    }
                    if relu {
                        *v = v.max(0.0);
                    }
                }
            }
            y
        }
        OpKind::Affine { relu } => {
            let x = input(0);
            let plane = oh * ow;
            let bn = p.bn.as_ref();
            x.iter()
                .enumerate()
                .map(|(i, &v)| {
                    let y = bn.map_or(v, |bn| bn.apply(i / plane, v));
                    if relu {
                        y.max(0.0)
                    } else {
                        y
                    }
                })
                .collect()
        }
        OpKind::MaxPool { k, stride, pad } => {
            pool(input(0), &ConvGeometry::of(g, op, k, stride, pad), true)
        }
        OpKind::AvgPool { k, stride } => {
            pool(input(0), &ConvGeometry::of(g, op, k, stride, 0), false)
        }
        OpKind::Upsample2x => upsample2x(input(0), &ConvGeometry::of(g, op, 1, 1, 0)),
        OpKind::Mean { groups } => {
            let x = input(0);
            let n = cout * oh * ow;
            (0..n)
                .map(|i| {
                    (0..usize::from(groups))
                        .map(|gi| x[gi * n + i])
                        .sum::<f32>()
                        / f32::from(groups)
                })
                .collect()
        }
        OpKind::Sigmoid => input(0).iter().map(|&v| 1.0 / (1.0 + (-v).exp())).collect(),
        OpKind::Mul => input(0).iter().zip(input(1)).map(|(a, b)| a * b).collect(),
        OpKind::Add { relu } => input(0)
            .iter()
            .zip(input(1))
            .map(|(a, b)| if relu { (a + b).max(0.0) } else { a + b })
            .collect(),
        OpKind::GlobalAvgPool => {
            let s = shape_of(op.inputs[0]);
            let plane = s.plane();
            input(0)
                .chunks_exact(plane)
                .map(|c| c.iter().sum::<f32>() / plane as f32)
                .collect()
        }
        OpKind::FullyConnected { relu } => {
            let x = input(0);
            let cin = x.len();
            (0..cout)
                .map(|o| {
                    let row = &p.weight[o * cin..(o + 1) * cin];
                    let y = row.iter().zip(x).map(|(w, v)| w * v).sum::<f32>() + p.bias[o];
                    if relu {
                        y.max(0.0)
                    } else {
                        y
                    }
                })
                .collect()
        }
    }
}

/// Spatial geometry of a convolution.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ConvGeometry {
    pub(crate) ih: usize,
    pub(crate) iw: usize,
    pub(crate) oh: usize,
    pub(crate) ow: usize,
    pub(crate) k: usize,
    pub(crate) stride: usize,
    pub(crate) pad: usize,
}

impl ConvGeometry {
    /// The window geometry of `op` (input = its first input view, output = its output view).
    pub(crate) fn of(g: &HostGraph, op: &Op, k: u8, stride: u8, pad: u8) -> Self {
        let i = g.buffers()[usize::from(op.inputs[0].buffer)].shape;
        let o = g.buffers()[usize::from(op.output.buffer)].shape;
        Self {
            ih: usize::from(i.h),
            iw: usize::from(i.w),
            oh: usize::from(o.h),
            ow: usize::from(o.w),
            k: usize::from(k),
            stride: usize::from(stride),
            pad: usize::from(pad),
        }
    }

    /// The in-bounds taps of output pixel (oy, ox): (tap index ky·k + kx,
    /// input index iy·iw + ix); padding taps are skipped.
    pub(crate) fn taps(&self, oy: usize, ox: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.k).flat_map(move |ky| {
            (0..self.k).filter_map(move |kx| {
                let iy = self.tap(oy, ky, self.ih)?;
                let ix = self.tap(ox, kx, self.iw)?;
                Some((ky * self.k + kx, iy * self.iw + ix))
            })
        })
    }

    /// Input coordinate of output `o` at tap `t`, if inside the input.
    pub(crate) fn tap(&self, o: usize, t: usize, size: usize) -> Option<usize> {
        (o * self.stride + t)
            .checked_sub(self.pad)
            .filter(|&i| i < size)
    }
}

/// Convolution of input planes (weights `[cout, planes·broadcast, k, k]`).
pub(crate) fn conv2d(
    planes: &[&[f32]],
    broadcast: usize,
    weight: &[f32],
    cout: usize,
    g: &ConvGeometry,
) -> Vec<f32> {
    let cin_eff = planes.len() * broadcast;
    let kk = g.k * g.k;
    let mut y = vec![0.0f32; cout * g.oh * g.ow];
    for (co, out) in y.chunks_exact_mut(g.oh * g.ow).enumerate() {
        for ci in 0..cin_eff {
            // A broadcast input repeats the planes: channel ci reads plane ci mod n.
            let src = planes[ci % planes.len()];
            for ky in 0..g.k {
                for kx in 0..g.k {
                    let wv = weight[(co * cin_eff + ci) * kk + ky * g.k + kx];
                    for oy in 0..g.oh {
                        let Some(iy) = g.tap(oy, ky, g.ih) else {
                            continue;
                        };
                        let row = &src[iy * g.iw..(iy + 1) * g.iw];
                        let orow = &mut out[oy * g.ow..(oy + 1) * g.ow];
                        for (ox, o) in orow.iter_mut().enumerate() {
                            if let Some(ix) = g.tap(ox, kx, g.iw) {
                                *o += wv * row[ix];
                            }
                        }
                    }
                }
            }
        }
    }
    y
}

/// Nearest-neighbour ×2 upsampling of every plane of `x` (output pixel
/// (oy, ox) takes input (oy/2, ox/2)).
pub(crate) fn upsample2x<T: Copy>(x: &[T], g: &ConvGeometry) -> Vec<T> {
    let mut y = Vec::with_capacity(x.len() / (g.ih * g.iw) * g.oh * g.ow);
    for plane in x.chunks_exact(g.ih * g.iw) {
        for oy in 0..g.oh {
            y.extend((0..g.ow).map(|ox| plane[(oy / 2) * g.iw + ox / 2]));
        }
    }
    y
}

/// Max or average pooling of every plane of `x`.
pub(crate) fn pool(x: &[f32], g: &ConvGeometry, max: bool) -> Vec<f32> {
    let (ih, iw, oh, ow) = (g.ih, g.iw, g.oh, g.ow);
    let mut y = Vec::with_capacity(x.len() / (ih * iw) * oh * ow);
    for plane in x.chunks_exact(ih * iw) {
        for oy in 0..oh {
            for ox in 0..ow {
                let mut acc = if max { f32::NEG_INFINITY } else { 0.0 };
                for (_, i) in g.taps(oy, ox) {
                    acc = if max {
                        acc.max(plane[i])
                    } else {
                        acc + plane[i]
                    };
                }
                y.push(if max { acc } else { acc / (g.k * g.k) as f32 });
            }
        }
    }
    y
}
