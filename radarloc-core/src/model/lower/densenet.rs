//! The DenseNet encoder: stem, dense blocks appending to one buffer each,
//! transitions, global average pool.

#![allow(clippy::indexing_slicing)] // const fns over compiled-in configs; bounds are loop limits

use super::super::config::DenseNetConfig;
use super::super::graph::{window_out, Graph, OpKind, Tag, View, NONE};
use super::{conv, stem, stem_out};

pub(super) const fn densenet<const O: usize, const B: usize>(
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
