//! UNet / UNet++ attention: an encoder–decoder over the 1-channel input
//! whose sigmoid mask multiplies it.

#![allow(clippy::indexing_slicing)] // const fns over compiled-in configs; bounds are loop limits

use super::super::config::MAX_LEVELS;
use super::super::graph::{Graph, OpKind, Tag, View, NONE};
use super::{conv, slot};

/// UNet / UNet++ attention on the 1-channel input `x`; returns mask × x.
pub(super) const fn attention<const O: usize, const B: usize>(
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
