//! The lowered graph as a machine-readable description
//! (`radarloc inspect --preset P --graph`): the single source of truth that
//! other training frameworks (the PyTorch package in `python/`) build the
//! network from, instead of describing it again by hand.
//!
//! Format (JSON, version 1): `buffers` (shape `[c, h, w]`, `kind` `int8` or
//! `output`, `group`: the quantization group, the index of the first buffer
//! that shares its scale and zero point), `ops` in execution order, each with its `name` (`inspect`'s),
//! `kind` and that kind's parameters, its input views (`buffer`, `c0`, `c`;
//! two views of one conv are concatenated along channels), its output view,
//! the documented tensor names and shapes it owns (`tensors`: `weight`,
//! `bias`, `batch_norm` module and channel count), and for a head output its `output` (`p` or
//! `log_q`). Float semantics per kind are those of `reference::float`.

use radarloc_core::model::graph::{Branch, BufferKind, Op, OpKind, View};
use radarloc_core::model::{Encoder, ModelConfig};
use serde::Serialize;

use crate::graph::host_graph;
use crate::weights::names::{op_tensors, BN_EPS, TRANSLATION_MEAN, TRANSLATION_STD};

/// Format version of the description.
pub const GRAPH_DESC_VERSION: u32 = 1;

/// A channel range of a buffer.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub struct ViewDesc {
    /// Buffer index.
    pub buffer: u16,
    /// First channel.
    pub c0: u16,
    /// Channels.
    pub c: u16,
}

impl From<View> for ViewDesc {
    fn from(v: View) -> Self {
        Self {
            buffer: v.buffer,
            c0: v.c0,
            c: v.c,
        }
    }
}

/// One buffer.
#[derive(Clone, Debug, Serialize)]
pub struct BufferDesc {
    /// `[c, h, w]`.
    pub shape: [u16; 3],
    /// `int8` (an activation) or `output` (a head output, f32).
    pub kind: &'static str,
    /// Quantization group: the first buffer sharing this one's scale and
    /// zero point (ARCHITECTURE.md §4: concatenated tensors share their buffer's).
    pub group: u16,
}

/// A trained tensor an op owns.
#[derive(Clone, Debug, Serialize)]
pub struct TensorDesc {
    /// Documented name.
    pub name: String,
    /// PyTorch shape.
    pub shape: Vec<usize>,
}

/// A BatchNorm module an op owns.
#[derive(Clone, Debug, Serialize)]
pub struct BatchNormDesc {
    /// Module name (`.weight`, `.bias`, `.running_mean`, `.running_var`).
    pub name: String,
    /// Channels.
    pub channels: usize,
}

/// The trained tensors of one op (all absent for parameter-free ops).
#[derive(Clone, Debug, Serialize)]
pub struct OpTensorsDesc {
    /// Weight tensor (conv `[out, in, k, k]`, linear `[out, in]`).
    pub weight: Option<TensorDesc>,
    /// Bias tensor `[out]`.
    pub bias: Option<TensorDesc>,
    /// BatchNorm after the op (or the op itself for `affine`).
    pub batch_norm: Option<BatchNormDesc>,
}

/// One op.
#[derive(Clone, Debug, Serialize)]
pub struct OpDesc {
    /// Index in execution order.
    pub index: usize,
    /// Readable name (as `inspect` prints it).
    pub name: String,
    /// Kind and its parameters.
    #[serde(flatten)]
    pub kind: KindDesc,
    /// Input views (concatenated along channels when two).
    pub inputs: Vec<ViewDesc>,
    /// Output view.
    pub output: ViewDesc,
    /// The trained tensors it owns.
    pub tensors: OpTensorsDesc,
    /// For the last layer of a head: `p` (normalized translation) or `log_q`.
    pub head_output: Option<&'static str>,
}

/// An op's kind, tagged `kind` in JSON.
#[derive(Clone, Copy, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum KindDesc {
    /// u8 image → network input, real value pixel / 255.
    Quantize,
    Conv {
        k: u8,
        stride: u8,
        pad: u8,
        bn: bool,
        relu: bool,
        bias: bool,
        broadcast: u8,
    },
    Affine {
        relu: bool,
    },
    MaxPool {
        k: u8,
        stride: u8,
        pad: u8,
    },
    AvgPool {
        k: u8,
        stride: u8,
    },
    /// Nearest ×2, cropped to the output buffer's height and width.
    Upsample2x,
    Mean {
        groups: u8,
    },
    Sigmoid,
    Mul,
    Add {
        relu: bool,
    },
    GlobalAvgPool,
    FullyConnected {
        relu: bool,
    },
}

impl From<OpKind> for KindDesc {
    fn from(k: OpKind) -> Self {
        match k {
            OpKind::Quantize => Self::Quantize,
            OpKind::Conv {
                k,
                stride,
                pad,
                bn,
                relu,
                bias,
                broadcast,
            } => Self::Conv {
                k,
                stride,
                pad,
                bn,
                relu,
                bias,
                broadcast,
            },
            OpKind::Affine { relu } => Self::Affine { relu },
            OpKind::MaxPool { k, stride, pad } => Self::MaxPool { k, stride, pad },
            OpKind::AvgPool { k, stride } => Self::AvgPool { k, stride },
            OpKind::Upsample2x => Self::Upsample2x,
            OpKind::Mean { groups } => Self::Mean { groups },
            OpKind::Sigmoid => Self::Sigmoid,
            OpKind::Mul => Self::Mul,
            OpKind::Add { relu } => Self::Add { relu },
            OpKind::GlobalAvgPool => Self::GlobalAvgPool,
            OpKind::FullyConnected { relu } => Self::FullyConnected { relu },
        }
    }
}

/// The whole description.
#[derive(Clone, Debug, Serialize)]
pub struct GraphDesc {
    /// [`GRAPH_DESC_VERSION`].
    pub version: u32,
    /// Configuration name.
    pub name: String,
    /// Fingerprint (hex), as `inspect` and the blob carry it.
    pub fingerprint: String,
    /// Input width and height, px.
    pub input_width: u16,
    /// Input resolution, m/px.
    pub input_resolution_m: f64,
    /// BatchNorm ε.
    pub bn_eps: f32,
    /// Names of the translation normalization tensors (`[3]` each).
    pub translation_mean: &'static str,
    /// See `translation_mean`.
    pub translation_std: &'static str,
    /// Buffers.
    pub buffers: Vec<BufferDesc>,
    /// Ops in execution order.
    pub ops: Vec<OpDesc>,
}

fn op_desc(index: usize, op: &Op, resnet: bool, output_buffer: bool) -> OpDesc {
    let t = op_tensors(op, resnet);
    let tensor =
        |x: Option<(String, Vec<usize>)>| x.map(|(name, shape)| TensorDesc { name, shape });
    OpDesc {
        index,
        name: crate::weights::names::layer_name(op.tag, resnet),
        kind: op.kind.into(),
        inputs: op
            .inputs
            .iter()
            .filter(|v| v.is_some())
            .map(|&v| v.into())
            .collect(),
        output: op.output.into(),
        tensors: OpTensorsDesc {
            weight: tensor(t.weight),
            bias: tensor(t.bias),
            batch_norm: t
                .bn
                .map(|(name, channels)| BatchNormDesc { name, channels }),
        },
        head_output: match (output_buffer, op.tag) {
            (false, _) => None,
            (true, t) => match t.branch() {
                Some(Branch::Translation) => Some("p"),
                Some(Branch::Rotation) | None => Some("log_q"),
            },
        },
    }
}

/// The description of `cfg`'s lowered graph.
pub fn describe(cfg: &ModelConfig) -> GraphDesc {
    let g = host_graph(cfg);
    let resnet = matches!(cfg.encoder, Encoder::ResNet(_));
    let buffers: Vec<BufferDesc> = g
        .buffers()
        .iter()
        .map(|b| BufferDesc {
            shape: [b.shape.c, b.shape.h, b.shape.w],
            kind: match b.kind {
                BufferKind::Int8 => "int8",
                BufferKind::Output => "output",
            },
            group: b.group,
        })
        .collect();
    let ops = g
        .ops()
        .iter()
        .enumerate()
        .map(|(i, op)| {
            let out = g
                .buffer_at(op.output.buffer)
                .is_some_and(|b| b.kind == BufferKind::Output);
            op_desc(i, op, resnet, out)
        })
        .collect();
    GraphDesc {
        version: GRAPH_DESC_VERSION,
        name: cfg.name.to_string(),
        fingerprint: format!("{:#018x}", cfg.fingerprint()),
        input_width: cfg.input.width,
        input_resolution_m: cfg.input.resolution_m,
        bn_eps: BN_EPS,
        translation_mean: TRANSLATION_MEAN,
        translation_std: TRANSLATION_STD,
        buffers,
        ops,
    }
}
