//! Lowering a [`ModelConfig`] to its [`Graph`], by `const fn` (so the
//! presets' graphs are compile-time constants): the input quantize, the
//! attention module, the encoder, the FC and the two pose heads. One file
//! per architecture family:
//!
//! - `attention`: UNet / UNet++ attention (none: the input goes through);
//! - `densenet`: the DenseNet encoder;
//! - `resnet`: the ResNet encoder (the paper's Table II ablation).

#![allow(clippy::indexing_slicing)] // const fns over compiled-in configs; bounds are loop limits

mod attention;
mod densenet;
mod resnet;

use super::config::{Attention, Encoder, ModelConfig};
use super::graph::{
    window_out, Branch, BufferKind, Graph, OpKind, Shape, Tag, View, MAX_BUFFERS, MAX_OPS, NONE,
};

pub(super) const fn conv(k: u8, stride: u8, bn: bool, relu: bool) -> OpKind {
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

pub(super) const fn slot(buffer: u16, index: u16, width: u16) -> View {
    View {
        buffer,
        c0: index * width,
        c: width,
    }
}

/// (ops, buffers) of `cfg`'s graph.
pub const fn graph_size(cfg: &ModelConfig) -> (usize, usize) {
    let g = lower::<MAX_OPS, MAX_BUFFERS>(cfg);
    (g.op_count(), g.buffer_count())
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
        Attention::UNet { widths } => attention::attention(&mut g, x, widths, false),
        Attention::UNetPlusPlus { widths } => attention::attention(&mut g, x, widths, true),
    };
    let pooled = match cfg.encoder {
        Encoder::DenseNet(d) => densenet::densenet(&mut g, features_in, &d),
        Encoder::ResNet(r) => resnet::resnet(&mut g, features_in, &r),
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
    let mut b = 0;
    while b < Branch::ALL.len() {
        let branch = Branch::ALL[b];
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
                branch,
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
            branch,
            layer: layer as u8,
        };
        g.add_op(
            OpKind::FullyConnected { relu: false },
            v,
            View::NONE,
            ov,
            tag,
        );
        b += 1;
    }
    g
}

/// The stem conv (+ optional 3×3/2 max-pool) writing into `dest` (a new
/// buffer of `channels` at the stem's output size when `dest` is NONE).
/// Returns (view written, its size).
pub(super) const fn stem<const O: usize, const B: usize>(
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
pub(super) const fn stem_out(size: u16, k: u8, stride: u8, pool: bool) -> u16 {
    let h = window_out(size, k, stride, k / 2);
    if pool {
        window_out(h, 3, 2, 1)
    } else {
        h
    }
}
