//! The layer graph (the IR) a [`ModelConfig`](super::ModelConfig) lowers
//! to; [`super::lower()`] builds it, by `const fn`.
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

/// "No buffer / no view".
pub const NONE: u16 = u16::MAX;

/// Capacity used to count a configuration's ops and buffers.
pub const MAX_OPS: usize = 512;
/// Capacity used to count a configuration's buffers.
pub const MAX_BUFFERS: usize = 512;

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
/// int8 semantics of each are in ARCHITECTURE.md §4 and `docs/blob-format.md`.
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
    /// Layer `layer` of a pose head branch.
    Head {
        branch: Branch,
        layer: u8,
    },
}

/// The two pose heads after the shared FC.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Branch {
    /// The normalized translation `p_norm`.
    Translation = 0,
    /// The rotation `log q`.
    Rotation = 1,
}

impl Branch {
    /// Both, in graph order.
    pub const ALL: [Branch; 2] = [Branch::Translation, Branch::Rotation];

    /// The name its layers and tensors carry (`head.<name>.<layer>`).
    pub const fn name(self) -> &'static str {
        match self {
            Branch::Translation => "translation",
            Branch::Rotation => "rotation",
        }
    }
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
    /// The pose head this op belongs to, if any.
    pub const fn branch(self) -> Option<Branch> {
        match self {
            Tag::Head { branch, .. } => Some(branch),
            _ => None,
        }
    }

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
    /// [`Self::add_op`]; configurations use [`lower()`](super::lower())).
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

    pub(crate) const fn buf(&mut self, c: u16, h: u16, group: u16) -> u16 {
        self.add_buffer(Shape::new(c, h, h), BufferKind::Int8, group)
    }

    pub(crate) const fn group_of(&self, buffer: u16) -> u16 {
        if (buffer as usize) < BUFS && (buffer as usize) < self.n_buffers {
            self.buffers[buffer as usize].group
        } else {
            NONE
        }
    }

    pub(crate) const fn shape_of(&self, buffer: u16) -> Shape {
        if (buffer as usize) < BUFS && (buffer as usize) < self.n_buffers {
            self.buffers[buffer as usize].shape
        } else {
            Shape::new(0, 0, 0)
        }
    }

    pub(crate) const fn all(&self, buffer: u16) -> View {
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

/// A lowered graph borrowed as slices: what a
/// [`Model`](crate::interpreter::Model) runs, the same type whatever
/// capacities its [`Graph`] was built with.
#[derive(Clone, Copy, Debug)]
pub struct GraphView<'g> {
    ops: &'g [Op],
    buffers: &'g [Buffer],
    overflow: bool,
}

impl<'g> GraphView<'g> {
    /// Ops in execution order.
    pub const fn ops(&self) -> &'g [Op] {
        self.ops
    }

    /// Buffers.
    pub const fn buffers(&self) -> &'g [Buffer] {
        self.buffers
    }

    /// Buffer `id`, if it exists.
    pub const fn buffer_at(&self, id: u16) -> Option<&'g Buffer> {
        if (id as usize) < self.buffers.len() {
            Some(&self.buffers[id as usize])
        } else {
            None
        }
    }

    /// Number of ops.
    pub const fn op_count(&self) -> usize {
        self.ops.len()
    }

    /// Number of buffers.
    pub const fn buffer_count(&self) -> usize {
        self.buffers.len()
    }

    /// Whether the graph it views was truncated (capacities too small).
    pub const fn overflowed(&self) -> bool {
        self.overflow
    }
}

impl<const OPS: usize, const BUFS: usize> Graph<OPS, BUFS> {
    /// This graph as slices.
    pub const fn view(&self) -> GraphView<'_> {
        GraphView {
            ops: self.ops(),
            buffers: self.buffers(),
            overflow: self.overflow,
        }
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
