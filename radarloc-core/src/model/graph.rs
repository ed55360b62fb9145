//! The layer graph a [`ModelConfig`] lowers to, computed by `const fn`.
//!
//! Activations are int8 **CHW** buffers. A buffer may hold several tensors
//! side by side along the channel axis ([`View`]s): that is how
//! concatenation costs nothing — DenseNet layers append their growth
//! channels to the block's buffer, UNet++ nodes append to their level's
//! buffer, and a convolution may read two views (a buffer prefix and the
//! upsampled tensor) as one concatenated input. Every buffer belongs to a
//! quantization *group* whose members share one (scale, zero point): a
//! buffer with all its views, plus the producers that write in its scale
//! (the pool in front of a DenseNet block, the ×2 upsample feeding a UNet++
//! node).
//!
//! Ops run in graph order. Each carries a [`Tag`] that names it (the host
//! derives the float weights' tensor names from it).

#![allow(clippy::indexing_slicing)] // const fns over compiled-in configs; bounds are loop limits

use super::config::{Attention, DenseNetConfig, Encoder, ModelConfig, ResNetConfig};

/// "No buffer / no view".
pub const NONE: u16 = u16::MAX;

/// Capacity used to count a configuration's ops and buffers.
pub const MAX_OPS: usize = 512;
/// Capacity used to count a configuration's buffers.
pub const MAX_BUFFERS: usize = 512;
/// Most attention levels a configuration may have.
pub const MAX_LEVELS: usize = 8;

/// Channels × height × width.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Shape {
    /// Channels.
    pub c: u16,
    /// Rows.
    pub h: u16,
    /// Columns.
    pub w: u16,
}

impl Shape {
    /// A shape.
    pub const fn new(c: u16, h: u16, w: u16) -> Self {
        Self { c, h, w }
    }

    /// Elements of one channel.
    pub const fn plane(&self) -> usize {
        self.h as usize * self.w as usize
    }

    /// Elements.
    pub const fn elems(&self) -> usize {
        self.c as usize * self.plane()
    }
}

/// What a buffer holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BufferKind {
    /// int8 activations in the arena.
    Int8,
    /// The network's f32 outputs (p or log q), dequantized straight from
    /// the last layer's int32 accumulators; not in the arena.
    Output,
}

/// One activation buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Buffer {
    /// Full shape (all views).
    pub shape: Shape,
    /// What it holds.
    pub kind: BufferKind,
    /// Quantization group: the index of the group's first buffer.
    pub group: u16,
}

impl Buffer {
    const EMPTY: Self = Self {
        shape: Shape::new(0, 0, 0),
        kind: BufferKind::Int8,
        group: NONE,
    };
}

/// Channels `c0 .. c0 + c` of buffer `buffer`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct View {
    /// Buffer index, or [`NONE`].
    pub buffer: u16,
    /// First channel.
    pub c0: u16,
    /// Channels.
    pub c: u16,
}

impl View {
    /// No view.
    pub const NONE: Self = Self {
        buffer: NONE,
        c0: 0,
        c: 0,
    };

    /// Whether this is a real view.
    pub const fn is_some(&self) -> bool {
        self.buffer != NONE
    }
}

/// What an op computes. Float semantics are the network as trained; the
/// int8 semantics of each are in DESIGN §4 and `docs/blob-format.md`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpKind {
    /// u8 image → int8 input: `q = pixel − 128` (real = pixel/255).
    Quantize,
    /// 2-D convolution over the concatenation of the op's inputs.
    Conv {
        /// Square kernel size.
        k: u8,
        /// Stride.
        stride: u8,
        /// Zero padding on every side.
        pad: u8,
        /// A BatchNorm follows (folded into the conv for int8).
        bn: bool,
        /// A ReLU follows.
        relu: bool,
        /// The conv has its own bias.
        bias: bool,
        /// The trained conv sees its 1-channel input broadcast to this many
        /// channels (3 for an ImageNet-style stem; folded for int8).
        broadcast: u8,
    },
    /// Per-channel BatchNorm (+ ReLU) on a view: DenseNet's pre-activation.
    Affine {
        /// A ReLU follows.
        relu: bool,
    },
    /// Max pool.
    MaxPool {
        /// Window.
        k: u8,
        /// Stride.
        stride: u8,
        /// Padding (ignored cells).
        pad: u8,
    },
    /// Average pool (no padding), rounding half away from zero.
    AvgPool {
        /// Window.
        k: u8,
        /// Stride.
        stride: u8,
    },
    /// Nearest-neighbour ×2 upsample, requantized into the output's group.
    Upsample2x,
    /// Mean of `groups` equal consecutive channel groups of the input view.
    Mean {
        /// Number of tensors averaged.
        groups: u8,
    },
    /// Logistic sigmoid (int8 table, output scale 1/256, zero point −128).
    Sigmoid,
    /// Elementwise product of the two inputs (1-channel mask × image).
    Mul,
    /// Elementwise sum of the two inputs (ResNet shortcut).
    Add {
        /// A ReLU follows.
        relu: bool,
    },
    /// Mean over all pixels of each channel.
    GlobalAvgPool,
    /// Fully connected; into an [`BufferKind::Output`] buffer it is the last
    /// layer (int32 accumulators dequantized to f32).
    FullyConnected {
        /// A ReLU follows.
        relu: bool,
    },
}

/// Where an op sits in the network; names its weights.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tag {
    Empty,
    Input,
    /// Max-pool into level `i`.
    AttPool {
        i: u8,
    },
    /// Node X^{i,j}: conv + BN + ReLU.
    AttNode {
        i: u8,
        j: u8,
    },
    /// The ×2 upsample of X^{i+1,j−1} feeding X^{i,j}.
    AttUp {
        i: u8,
        j: u8,
    },
    AttMean,
    /// The 1×1 conv to one channel.
    AttOut,
    AttSigmoid,
    AttMask,
    Stem,
    StemPool,
    /// DenseNet block `b`, layer `l` (0-based): norm1 + ReLU.
    DenseNorm {
        b: u8,
        l: u8,
    },
    /// conv1 (1×1 bottleneck) + norm2 + ReLU.
    DenseBottleneck {
        b: u8,
        l: u8,
    },
    /// conv2 (3×3, growth channels).
    DenseConv {
        b: u8,
        l: u8,
    },
    TransitionNorm {
        b: u8,
    },
    TransitionConv {
        b: u8,
    },
    TransitionPool {
        b: u8,
    },
    FinalNorm,
    /// ResNet stage `s`, block `b`.
    ResConv1 {
        s: u8,
        b: u8,
    },
    ResConv2 {
        s: u8,
        b: u8,
    },
    ResDown {
        s: u8,
        b: u8,
    },
    ResAdd {
        s: u8,
        b: u8,
    },
    Gap,
    Fc,
    /// Head branch 0 (translation) or 1 (rotation), layer `layer`.
    Head {
        branch: u8,
        layer: u8,
    },
}

/// The pipeline stage an op belongs to (for per-stage cost reports).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// Quantizing the Cartesian image.
    Input,
    /// The self-attention module (U-Net / UNet++ and the mask).
    Attention,
    /// The DenseNet / ResNet encoder up to global pooling.
    Encoder,
    /// The feature layer and the two regression heads.
    Head,
}

impl Tag {
    /// The stage of an op with this tag.
    pub const fn stage(&self) -> Stage {
        match self {
            Tag::Empty | Tag::Input => Stage::Input,
            Tag::AttPool { .. }
            | Tag::AttNode { .. }
            | Tag::AttUp { .. }
            | Tag::AttMean
            | Tag::AttOut
            | Tag::AttSigmoid
            | Tag::AttMask => Stage::Attention,
            Tag::Fc | Tag::Head { .. } => Stage::Head,
            _ => Stage::Encoder,
        }
    }
}

/// One op.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Op {
    /// What it computes.
    pub kind: OpKind,
    /// Inputs (unused ones are [`View::NONE`]).
    pub inputs: [View; 2],
    /// Output.
    pub output: View,
    /// Where it sits.
    pub tag: Tag,
}

impl Op {
    const EMPTY: Self = Self {
        kind: OpKind::Quantize,
        inputs: [View::NONE; 2],
        output: View::NONE,
        tag: Tag::Empty,
    };

    /// Channels of the (concatenated) input.
    pub const fn in_channels(&self) -> u16 {
        self.inputs[0].c + self.inputs[1].c
    }
}

/// The lowered network: ops in execution order and the buffers they use.
#[derive(Clone, Copy, Debug)]
pub struct Graph<const OPS: usize, const BUFS: usize> {
    ops: [Op; OPS],
    n_ops: usize,
    buffers: [Buffer; BUFS],
    n_buffers: usize,
    overflow: bool,
}

impl<const OPS: usize, const BUFS: usize> Default for Graph<OPS, BUFS> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const OPS: usize, const BUFS: usize> Graph<OPS, BUFS> {
    /// An empty graph (build custom graphs with [`Self::add_buffer`] and
    /// [`Self::add_op`]; configurations use [`lower`]).
    pub const fn new() -> Self {
        Self {
            ops: [Op::EMPTY; OPS],
            n_ops: 0,
            buffers: [Buffer::EMPTY; BUFS],
            n_buffers: 0,
            overflow: false,
        }
    }

    /// The ops in execution order.
    pub const fn ops(&self) -> &[Op] {
        let n = if self.n_ops < OPS { self.n_ops } else { OPS };
        self.ops.split_at(n).0
    }

    /// The buffers.
    pub const fn buffers(&self) -> &[Buffer] {
        let n = if self.n_buffers < BUFS {
            self.n_buffers
        } else {
            BUFS
        };
        self.buffers.split_at(n).0
    }

    /// Buffer `id`, if it exists (const).
    pub const fn buffer_at(&self, id: u16) -> Option<&Buffer> {
        let all = self.buffers();
        if (id as usize) < all.len() {
            Some(&all[id as usize])
        } else {
            None
        }
    }

    /// Number of ops.
    pub const fn op_count(&self) -> usize {
        self.n_ops
    }

    /// Number of buffers.
    pub const fn buffer_count(&self) -> usize {
        self.n_buffers
    }

    /// Whether the capacities were too small (the graph is then truncated).
    pub const fn overflowed(&self) -> bool {
        self.overflow
    }

    /// Appends a buffer; `group` [`NONE`] starts a new quantization group.
    /// Returns its index.
    pub const fn add_buffer(&mut self, shape: Shape, kind: BufferKind, group: u16) -> u16 {
        let id = self.n_buffers;
        if id < BUFS {
            self.buffers[id] = Buffer {
                shape,
                kind,
                group: if group == NONE { id as u16 } else { group },
            };
        } else {
            self.overflow = true;
        }
        self.n_buffers += 1;
        id as u16
    }

    const fn buf(&mut self, c: u16, h: u16, group: u16) -> u16 {
        self.add_buffer(Shape::new(c, h, h), BufferKind::Int8, group)
    }

    const fn group_of(&self, buffer: u16) -> u16 {
        if (buffer as usize) < BUFS && (buffer as usize) < self.n_buffers {
            self.buffers[buffer as usize].group
        } else {
            NONE
        }
    }

    const fn shape_of(&self, buffer: u16) -> Shape {
        if (buffer as usize) < BUFS && (buffer as usize) < self.n_buffers {
            self.buffers[buffer as usize].shape
        } else {
            Shape::new(0, 0, 0)
        }
    }

    const fn all(&self, buffer: u16) -> View {
        View {
            buffer,
            c0: 0,
            c: self.shape_of(buffer).c,
        }
    }

    /// Appends an op.
    pub const fn add_op(&mut self, kind: OpKind, a: View, b: View, output: View, tag: Tag) {
        if self.n_ops < OPS {
            self.ops[self.n_ops] = Op {
                kind,
                inputs: [a, b],
                output,
                tag,
            };
        } else {
            self.overflow = true;
        }
        self.n_ops += 1;
    }
}

/// Output size of a window op.
pub const fn window_out(size: u16, k: u8, stride: u8, pad: u8) -> u16 {
    let padded = size as i32 + 2 * pad as i32 - k as i32;
    if padded < 0 || stride == 0 {
        0
    } else {
        (padded / stride as i32 + 1) as u16
    }
}

const fn conv(k: u8, stride: u8, bn: bool, relu: bool) -> OpKind {
    OpKind::Conv {
        k,
        stride,
        pad: k / 2,
        bn,
        relu,
        bias: false,
        broadcast: 1,
    }
}

const fn slot(buffer: u16, index: u16, width: u16) -> View {
    View {
        buffer,
        c0: index * width,
        c: width,
    }
}

/// (ops, buffers) of `cfg`'s graph.
pub const fn graph_size(cfg: &ModelConfig) -> (usize, usize) {
    let g = lower::<MAX_OPS, MAX_BUFFERS>(cfg);
    (g.n_ops, g.n_buffers)
}

/// Lowers `cfg` to its graph. Size the capacities with [`graph_size`].
pub const fn lower<const OPS: usize, const BUFS: usize>(cfg: &ModelConfig) -> Graph<OPS, BUFS> {
    let mut g = Graph::<OPS, BUFS>::new();
    let w = cfg.input.width;
    let input = g.buf(1, w, NONE);
    let x = g.all(input);
    g.add_op(OpKind::Quantize, View::NONE, View::NONE, x, Tag::Input);
    let features_in = match cfg.attention {
        Attention::None => x,
        Attention::UNet { widths } => attention(&mut g, x, widths, false),
        Attention::UNetPlusPlus { widths } => attention(&mut g, x, widths, true),
    };
    let pooled = match cfg.encoder {
        Encoder::DenseNet(d) => densenet(&mut g, features_in, &d),
        Encoder::ResNet(r) => resnet(&mut g, features_in, &r),
    };
    let fc = g.add_buffer(Shape::new(cfg.features, 1, 1), BufferKind::Int8, NONE);
    let fc_view = g.all(fc);
    g.add_op(
        OpKind::FullyConnected { relu: true },
        pooled,
        View::NONE,
        fc_view,
        Tag::Fc,
    );
    let mut branch = 0;
    while branch < 2 {
        let mut v = fc_view;
        let mut layer = 0;
        while layer < cfg.head_hidden.len() {
            let h = g.add_buffer(
                Shape::new(cfg.head_hidden[layer], 1, 1),
                BufferKind::Int8,
                NONE,
            );
            let hv = g.all(h);
            let tag = Tag::Head {
                branch: branch as u8,
                layer: layer as u8,
            };
            g.add_op(
                OpKind::FullyConnected { relu: true },
                v,
                View::NONE,
                hv,
                tag,
            );
            v = hv;
            layer += 1;
        }
        let out = g.add_buffer(Shape::new(3, 1, 1), BufferKind::Output, NONE);
        let ov = g.all(out);
        let tag = Tag::Head {
            branch: branch as u8,
            layer: layer as u8,
        };
        g.add_op(
            OpKind::FullyConnected { relu: false },
            v,
            View::NONE,
            ov,
            tag,
        );
        branch += 1;
    }
    g
}

/// UNet / UNet++ attention on the 1-channel input `x`; returns mask × x.
const fn attention<const O: usize, const B: usize>(
    g: &mut Graph<O, B>,
    x: View,
    widths: &[u16],
    nested: bool,
) -> View {
    let n = if widths.len() > MAX_LEVELS {
        MAX_LEVELS
    } else {
        widths.len()
    };
    let size = g.shape_of(x.buffer).h;
    let mut level = [NONE; MAX_LEVELS];
    let mut i = 0;
    while i < n {
        let slots = if nested {
            n - i
        } else if i + 1 == n {
            1
        } else {
            2
        };
        level[i] = g.buf(slots as u16 * widths[i], size >> i, NONE);
        i += 1;
    }
    let node = conv(3, 1, true, true);
    // Column 0: X^{i,0} = g(pool(X^{i−1,0})).
    i = 0;
    while i < n {
        let input = if i == 0 {
            x
        } else {
            let p = g.buf(widths[i - 1], size >> i, g.group_of(level[i - 1]));
            let pv = g.all(p);
            let kind = OpKind::MaxPool {
                k: 2,
                stride: 2,
                pad: 0,
            };
            g.add_op(
                kind,
                slot(level[i - 1], 0, widths[i - 1]),
                View::NONE,
                pv,
                Tag::AttPool { i: i as u8 },
            );
            pv
        };
        g.add_op(
            node,
            input,
            View::NONE,
            slot(level[i], 0, widths[i]),
            Tag::AttNode { i: i as u8, j: 0 },
        );
        i += 1;
    }
    // Columns j ≥ 1: X^{i,j} = g([X^{i,0..j−1}, up(X^{i+1,j−1})]).
    let mut j = 1;
    while j < n {
        i = 0;
        while i + j < n {
            if nested || i + j + 1 == n {
                // Where X^{i+1,j−1} sits: slot j−1 (nested); the decoder
                // slot 1, or slot 0 at the bottom level (plain U-Net).
                let below = if nested {
                    j - 1
                } else if i + 2 == n {
                    0
                } else {
                    1
                };
                let u = g.buf(widths[i + 1], size >> i, g.group_of(level[i]));
                let uv = g.all(u);
                let up = slot(level[i + 1], below as u16, widths[i + 1]);
                g.add_op(
                    OpKind::Upsample2x,
                    up,
                    View::NONE,
                    uv,
                    Tag::AttUp {
                        i: i as u8,
                        j: j as u8,
                    },
                );
                let (prefix, out) = if nested {
                    (
                        View {
                            buffer: level[i],
                            c0: 0,
                            c: j as u16 * widths[i],
                        },
                        slot(level[i], j as u16, widths[i]),
                    )
                } else {
                    (slot(level[i], 0, widths[i]), slot(level[i], 1, widths[i]))
                };
                g.add_op(
                    node,
                    prefix,
                    uv,
                    out,
                    Tag::AttNode {
                        i: i as u8,
                        j: j as u8,
                    },
                );
            }
            i += 1;
        }
        j += 1;
    }
    let top = if nested {
        let m = g.buf(widths[0], size, NONE);
        let mv = g.all(m);
        g.add_op(
            OpKind::Mean { groups: n as u8 },
            g.all(level[0]),
            View::NONE,
            mv,
            Tag::AttMean,
        );
        mv
    } else {
        slot(level[0], if n == 1 { 0 } else { 1 }, widths[0])
    };
    let logits = g.buf(1, size, NONE);
    let lv = g.all(logits);
    let out_conv = OpKind::Conv {
        k: 1,
        stride: 1,
        pad: 0,
        bn: false,
        relu: false,
        bias: true,
        broadcast: 1,
    };
    g.add_op(out_conv, top, View::NONE, lv, Tag::AttOut);
    let mask = g.buf(1, size, NONE);
    let mask_v = g.all(mask);
    g.add_op(OpKind::Sigmoid, lv, View::NONE, mask_v, Tag::AttSigmoid);
    let masked = g.buf(1, size, NONE);
    let masked_v = g.all(masked);
    g.add_op(OpKind::Mul, mask_v, x, masked_v, Tag::AttMask);
    masked_v
}

/// The stem conv (+ optional 3×3/2 max-pool) writing into `dest` (a new
/// buffer of `channels` at the stem's output size when `dest` is NONE).
/// Returns (view written, its size).
const fn stem<const O: usize, const B: usize>(
    g: &mut Graph<O, B>,
    x: View,
    channels: u16,
    k: u8,
    stride: u8,
    pool: bool,
    dest: u16,
) -> View {
    let kind = OpKind::Conv {
        k,
        stride,
        pad: k / 2,
        bn: true,
        relu: true,
        bias: false,
        broadcast: 3,
    };
    let target = View {
        buffer: dest,
        c0: 0,
        c: channels,
    };
    if pool {
        let h = window_out(g.shape_of(x.buffer).h, k, stride, k / 2);
        let s = g.buf(channels, h, g.group_of(dest));
        let sv = g.all(s);
        g.add_op(kind, x, View::NONE, sv, Tag::Stem);
        let pool = OpKind::MaxPool {
            k: 3,
            stride: 2,
            pad: 1,
        };
        g.add_op(pool, sv, View::NONE, target, Tag::StemPool);
    } else {
        g.add_op(kind, x, View::NONE, target, Tag::Stem);
    }
    target
}

/// Spatial size after the stem.
const fn stem_out(size: u16, k: u8, stride: u8, pool: bool) -> u16 {
    let h = window_out(size, k, stride, k / 2);
    if pool {
        window_out(h, 3, 2, 1)
    } else {
        h
    }
}

const fn densenet<const O: usize, const B: usize>(
    g: &mut Graph<O, B>,
    x: View,
    d: &DenseNetConfig,
) -> View {
    let nb = d.blocks.len();
    let mut size = stem_out(
        g.shape_of(x.buffer).h,
        d.stem_kernel,
        d.stem_stride,
        d.stem_pool,
    );
    let first_layers = if nb > 0 { d.blocks[0] as u16 } else { 0 };
    let mut block = g.buf(d.stem_channels + first_layers * d.growth, size, NONE);
    stem(
        g,
        x,
        d.stem_channels,
        d.stem_kernel,
        d.stem_stride,
        d.stem_pool,
        block,
    );
    let mut c = d.stem_channels;
    let mut b = 0;
    while b < nb {
        let mut l = 0;
        while l < d.blocks[b] {
            let (bt, lt) = (b as u8, l);
            let t = g.buf(c, size, NONE);
            let tv = g.all(t);
            let prefix = View {
                buffer: block,
                c0: 0,
                c,
            };
            g.add_op(
                OpKind::Affine { relu: true },
                prefix,
                View::NONE,
                tv,
                Tag::DenseNorm { b: bt, l: lt },
            );
            let inner = if d.bottleneck > 0 {
                let bn = g.buf(d.bottleneck, size, NONE);
                let bv = g.all(bn);
                g.add_op(
                    conv(1, 1, true, true),
                    tv,
                    View::NONE,
                    bv,
                    Tag::DenseBottleneck { b: bt, l: lt },
                );
                bv
            } else {
                tv
            };
            let grow = View {
                buffer: block,
                c0: c,
                c: d.growth,
            };
            g.add_op(
                conv(3, 1, false, false),
                inner,
                View::NONE,
                grow,
                Tag::DenseConv { b: bt, l: lt },
            );
            c += d.growth;
            l += 1;
        }
        if b + 1 < nb {
            let t = g.buf(c, size, NONE);
            let tv = g.all(t);
            let all = View {
                buffer: block,
                c0: 0,
                c,
            };
            g.add_op(
                OpKind::Affine { relu: true },
                all,
                View::NONE,
                tv,
                Tag::TransitionNorm { b: b as u8 },
            );
            let cn = (c as u32 * d.compression_percent as u32 / 100) as u16;
            let next_size = window_out(size, 2, 2, 0);
            let next = g.buf(cn + d.blocks[b + 1] as u16 * d.growth, next_size, NONE);
            let tc = g.buf(cn, size, g.group_of(next));
            let tcv = g.all(tc);
            g.add_op(
                conv(1, 1, false, false),
                tv,
                View::NONE,
                tcv,
                Tag::TransitionConv { b: b as u8 },
            );
            let pooled = View {
                buffer: next,
                c0: 0,
                c: cn,
            };
            g.add_op(
                OpKind::AvgPool { k: 2, stride: 2 },
                tcv,
                View::NONE,
                pooled,
                Tag::TransitionPool { b: b as u8 },
            );
            block = next;
            c = cn;
            size = next_size;
        }
        b += 1;
    }
    let f = g.buf(c, size, NONE);
    let fv = g.all(f);
    g.add_op(
        OpKind::Affine { relu: true },
        View {
            buffer: block,
            c0: 0,
            c,
        },
        View::NONE,
        fv,
        Tag::FinalNorm,
    );
    let p = g.buf(c, 1, g.group_of(f));
    let pv = g.all(p);
    g.add_op(OpKind::GlobalAvgPool, fv, View::NONE, pv, Tag::Gap);
    pv
}

const fn resnet<const O: usize, const B: usize>(
    g: &mut Graph<O, B>,
    x: View,
    r: &ResNetConfig,
) -> View {
    let mut size = stem_out(
        g.shape_of(x.buffer).h,
        r.stem_kernel,
        r.stem_stride,
        r.stem_pool,
    );
    let first = g.buf(r.stem_channels, size, NONE);
    let mut cur = stem(
        g,
        x,
        r.stem_channels,
        r.stem_kernel,
        r.stem_stride,
        r.stem_pool,
        first,
    );
    let mut cin = r.stem_channels;
    let mut s = 0;
    while s < r.stages.len() && s < r.widths.len() {
        let mut b = 0;
        while b < r.stages[s] {
            let stride = if s > 0 && b == 0 { 2 } else { 1 };
            let cout = r.widths[s];
            let out_size = window_out(size, 3, stride, 1);
            let (st, bt) = (s as u8, b);
            let t1 = g.buf(cout, out_size, NONE);
            let t1v = g.all(t1);
            g.add_op(
                conv(3, stride, true, true),
                cur,
                View::NONE,
                t1v,
                Tag::ResConv1 { s: st, b: bt },
            );
            let t2 = g.buf(cout, out_size, NONE);
            let t2v = g.all(t2);
            g.add_op(
                conv(3, 1, true, false),
                t1v,
                View::NONE,
                t2v,
                Tag::ResConv2 { s: st, b: bt },
            );
            let shortcut = if stride != 1 || cin != cout {
                let d = g.buf(cout, out_size, NONE);
                let dv = g.all(d);
                g.add_op(
                    conv(1, stride, true, false),
                    cur,
                    View::NONE,
                    dv,
                    Tag::ResDown { s: st, b: bt },
                );
                dv
            } else {
                cur
            };
            let o = g.buf(cout, out_size, NONE);
            let ov = g.all(o);
            g.add_op(
                OpKind::Add { relu: true },
                t2v,
                shortcut,
                ov,
                Tag::ResAdd { s: st, b: bt },
            );
            cur = ov;
            cin = cout;
            size = out_size;
            b += 1;
        }
        s += 1;
    }
    let p = g.buf(cin, 1, g.group_of(cur.buffer));
    let pv = g.all(p);
    g.add_op(OpKind::GlobalAvgPool, cur, View::NONE, pv, Tag::Gap);
    pv
}
