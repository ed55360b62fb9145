//! The ResNet encoder (Table II's ablation): stem, basic blocks with
//! projection shortcuts, global average pool.

#![allow(clippy::indexing_slicing)] // const fns over compiled-in configs; bounds are loop limits

use super::super::config::ResNetConfig;
use super::super::graph::{window_out, Graph, OpKind, Tag, View, NONE};
use super::{conv, stem, stem_out};

pub(super) const fn resnet<const O: usize, const B: usize>(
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
