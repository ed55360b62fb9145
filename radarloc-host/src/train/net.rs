//! The network in burn, driven by the same lowered graph as the float and
//! integer references: one parameter set per op, named by the tensor-naming
//! contract (`weights::names`), so that export is a walk over the ops and the
//! float reference runs the exported weights unchanged.

use burn::module::{Module, Param};
use burn::nn::{BatchNorm, BatchNormConfig};
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::module::{avg_pool2d, conv2d, max_pool2d};
use burn::tensor::ops::{AvgPoolOptions, ConvOptions, MaxPoolOptions};
use radarloc_core::model::graph::{Branch, BufferKind, OpKind, View};
use radarloc_core::model::{Encoder, ModelConfig};

use crate::error::ModelError;
use crate::graph::{host_graph, HostGraph};
use crate::weights::names::{op_tensors, BN_EPS, TRANSLATION_MEAN, TRANSLATION_STD};
use crate::weights::Weights;

/// The trained tensors of one op (all absent for parameter-free ops).
#[derive(Module, Debug)]
pub struct OpParams {
    /// Convolution weight `[out, in, k, k]`.
    pub conv: Option<Param<Tensor<4>>>,
    /// Linear weight `[out, in]`.
    pub linear: Option<Param<Tensor<2>>>,
    /// Bias `[out]`.
    pub bias: Option<Param<Tensor<1>>>,
    /// BatchNorm after the op (or the op itself for an affine).
    pub bn: Option<BatchNorm>,
}

/// Every op's parameters, in graph order.
#[derive(Module, Debug)]
pub struct NetParams {
    /// One entry per graph op.
    pub ops: Vec<OpParams>,
}

/// A configuration's network in burn.
#[derive(Debug)]
pub struct BurnNet {
    /// The configuration.
    pub cfg: ModelConfig,
    /// Its graph.
    pub graph: Box<HostGraph>,
    /// The parameters (what the optimizer updates).
    pub params: NetParams,
    /// Translation normalization (mean, std), carried to the export.
    pub normalization: ([f32; 3], [f32; 3]),
}

fn tensor<const D: usize>(t: &crate::weights::Tensor, device: &Device) -> Tensor<D> {
    Tensor::from_data(TensorData::new(t.data.clone(), t.shape.clone()), device)
}

fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().unwrap_or_default()
}

impl BurnNet {
    /// The network of `cfg` with `weights` (e.g. `Weights::init`), on `device`.
    pub fn from_weights(
        cfg: ModelConfig,
        weights: &Weights,
        device: &Device,
    ) -> Result<Self, ModelError> {
        weights.check(&cfg)?;
        let graph = host_graph(&cfg);
        let resnet = matches!(cfg.encoder, Encoder::ResNet(_));
        let mut ops = Vec::with_capacity(graph.op_count());
        for op in graph.ops() {
            let t = op_tensors(op, resnet);
            let get = |name: &str, shape: &[usize]| weights.expect(name, shape);
            let mut p = OpParams {
                conv: None,
                linear: None,
                bias: None,
                bn: None,
            };
            if let Some((name, shape)) = &t.weight {
                let w = get(name, shape)?;
                if shape.len() == 4 {
                    p.conv = Some(Param::from_tensor(tensor(w, device)));
                } else {
                    p.linear = Some(Param::from_tensor(tensor(w, device)));
                }
            }
            if let Some((name, shape)) = &t.bias {
                p.bias = Some(Param::from_tensor(tensor(get(name, shape)?, device)));
            }
            if let Some((bn, c)) = &t.bn {
                let field =
                    |f: &str| get(&format!("{bn}.{f}"), &[*c]).map(|w| tensor::<1>(w, device));
                let mut m = BatchNormConfig::new(*c)
                    .with_epsilon(f64::from(BN_EPS))
                    .init(device);
                m.gamma = Param::from_tensor(field("weight")?);
                m.beta = Param::from_tensor(field("bias")?);
                m.running_mean = burn::module::RunningState::new(field("running_mean")?);
                m.running_var = burn::module::RunningState::new(field("running_var")?);
                p.bn = Some(m);
            }
            ops.push(p);
        }
        Ok(Self {
            cfg,
            graph,
            params: NetParams { ops },
            normalization: weights.normalization(),
        })
    }

    /// The float weights under their documented names (what `pack` and the
    /// float reference take).
    pub fn to_weights(&self) -> Weights {
        export(&self.cfg, &self.graph, &self.params, self.normalization)
    }

    /// Runs a batch of images `[N, 1, W, W]` in [0, 1] (pixel / 255):
    /// (normalized translation `[N, 3]`, log q `[N, 3]`). BatchNorm uses
    /// batch statistics when the tensors are on an autodiff device.
    pub fn forward(&self, images: Tensor<4>) -> (Tensor<2>, Tensor<2>) {
        forward(&self.graph, &self.params, images)
    }
}

/// `params` of `cfg`'s `graph` as float weights under their documented names.
pub fn export(
    cfg: &ModelConfig,
    graph: &HostGraph,
    params: &NetParams,
    (mean, std): ([f32; 3], [f32; 3]),
) -> Weights {
    let resnet = matches!(cfg.encoder, Encoder::ResNet(_));
    let mut w = Weights::default();
    w.config = Some(cfg.name.to_string());
    for (op, p) in graph.ops().iter().zip(&params.ops) {
        let t = op_tensors(op, resnet);
        if let Some((name, shape)) = t.weight {
            let data = match (&p.conv, &p.linear) {
                (Some(c), _) => values(c.val()),
                (_, Some(l)) => values(l.val()),
                _ => Vec::new(),
            };
            w.insert(name, shape, data);
        }
        if let (Some((name, shape)), Some(b)) = (t.bias, &p.bias) {
            w.insert(name, shape, values(b.val()));
        }
        if let (Some((bn, c)), Some(m)) = (t.bn, &p.bn) {
            w.insert(format!("{bn}.weight"), vec![c], values(m.gamma.val()));
            w.insert(format!("{bn}.bias"), vec![c], values(m.beta.val()));
            w.insert(
                format!("{bn}.running_mean"),
                vec![c],
                values(m.running_mean.value()),
            );
            w.insert(
                format!("{bn}.running_var"),
                vec![c],
                values(m.running_var.value()),
            );
        }
    }
    w.insert(TRANSLATION_MEAN, vec![3], mean.to_vec());
    w.insert(TRANSLATION_STD, vec![3], std.to_vec());
    w
}

/// The forward pass of `params` over `graph`.
pub fn forward(graph: &HostGraph, params: &NetParams, images: Tensor<4>) -> (Tensor<2>, Tensor<2>) {
    let n = images.dims()[0];
    // Each buffer as the pieces written into it, by first channel.
    let mut bufs: Vec<Vec<(u16, Tensor<4>)>> = vec![Vec::new(); graph.buffer_count()];
    let read = |bufs: &[Vec<(u16, Tensor<4>)>], v: View| -> Tensor<4> {
        let mut parts: Vec<&(u16, Tensor<4>)> = bufs[usize::from(v.buffer)]
            .iter()
            .filter(|(c0, _)| *c0 >= v.c0 && *c0 < v.c0 + v.c)
            .collect();
        parts.sort_by_key(|(c0, _)| *c0);
        Tensor::cat(parts.into_iter().map(|(_, t)| t.clone()).collect(), 1)
    };
    let (mut p_out, mut q_out) = (None, None);
    for (op, p) in graph.ops().iter().zip(&params.ops) {
        let [a, b] = op.inputs;
        let out_shape = graph.buffers()[usize::from(op.output.buffer)].shape;
        let y = match op.kind {
            OpKind::Quantize => images.clone(),
            OpKind::Conv {
                stride,
                pad,
                relu: r,
                broadcast,
                ..
            } => {
                let mut x = if b.is_some() {
                    Tensor::cat(vec![read(&bufs, a), read(&bufs, b)], 1)
                } else {
                    read(&bufs, a)
                };
                if broadcast > 1 {
                    x = x.repeat_dim(1, usize::from(broadcast));
                }
                let s = usize::from(stride);
                let pd = usize::from(pad);
                let w = p.conv.as_ref().map(|w| w.val());
                let bias = p.bias.as_ref().map(|b| b.val());
                let mut y = match w {
                    Some(w) => conv2d(x, w, bias, ConvOptions::new([s, s], [pd, pd], [1, 1], 1)),
                    None => x,
                };
                if let Some(bn) = &p.bn {
                    y = bn.forward(y);
                }
                if r {
                    relu(y)
                } else {
                    y
                }
            }
            OpKind::Affine { relu: r } => {
                let x = read(&bufs, a);
                let y = p.bn.as_ref().map_or(x.clone(), |bn| bn.forward(x));
                if r {
                    relu(y)
                } else {
                    y
                }
            }
            OpKind::MaxPool { k, stride, pad } => {
                let (k, s, pd) = (usize::from(k), usize::from(stride), usize::from(pad));
                max_pool2d(
                    read(&bufs, a),
                    MaxPoolOptions::new([k, k])
                        .with_stride([s, s])
                        .with_padding([pd, pd]),
                )
            }
            OpKind::AvgPool { k, stride } => {
                let (k, s) = (usize::from(k), usize::from(stride));
                avg_pool2d(
                    read(&bufs, a),
                    AvgPoolOptions::new([k, k]).with_stride([s, s]),
                )
            }
            OpKind::Upsample2x => {
                let x = read(&bufs, a);
                let [nn, c, h, w] = x.dims();
                let up: Tensor<4> = x
                    .reshape([nn, c, h, 1, w, 1])
                    .expand([nn, c, h, 2, w, 2])
                    .reshape([nn, c, 2 * h, 2 * w]);
                up.narrow(2, 0, usize::from(out_shape.h))
                    .narrow(3, 0, usize::from(out_shape.w))
            }
            OpKind::Mean { groups } => {
                let x = read(&bufs, a);
                let [nn, c, h, w] = x.dims();
                let g = usize::from(groups);
                let m: Tensor<5> = x.reshape([nn, g, c / g, h, w]).mean_dim(1);
                m.reshape([nn, c / g, h, w])
            }
            OpKind::Sigmoid => sigmoid(read(&bufs, a)),
            OpKind::Mul => read(&bufs, a) * read(&bufs, b),
            OpKind::Add { relu: r } => {
                let y = read(&bufs, a) + read(&bufs, b);
                if r {
                    relu(y)
                } else {
                    y
                }
            }
            OpKind::GlobalAvgPool => read(&bufs, a).mean_dims(&[2, 3]),
            OpKind::FullyConnected { relu: r } => {
                let x = read(&bufs, a);
                let [nn, c, h, w] = x.dims();
                let x: Tensor<2> = x.reshape([nn, c * h * w]);
                let mut y = match &p.linear {
                    Some(wt) => x.matmul(wt.val().transpose()),
                    None => x,
                };
                if let Some(bias) = &p.bias {
                    y = y + bias.val().unsqueeze_dim(0);
                }
                let y = if r { relu(y) } else { y };
                if graph.buffers()[usize::from(op.output.buffer)].kind == BufferKind::Output {
                    match op.tag.branch() {
                        Some(Branch::Translation) => p_out = Some(y.clone()),
                        Some(Branch::Rotation) | None => q_out = Some(y.clone()),
                    }
                }
                let out = y.dims()[1];
                y.reshape([n, out, 1, 1])
            }
        };
        bufs[usize::from(op.output.buffer)].push((op.output.c0, y));
    }
    let device = images.device();
    (
        p_out.unwrap_or_else(|| Tensor::zeros([n, 3], &device)),
        q_out.unwrap_or_else(|| Tensor::zeros([n, 3], &device)),
    )
}
