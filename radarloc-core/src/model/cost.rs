//! What a graph costs: MACs, parameters, flash and activation bytes, and
//! the peak of live activation bytes (the lower bound of any arena).
//! All `const fn`, so firmware can size its memory at compile time.

#![allow(clippy::indexing_slicing)] // const fns; indices bounded by the graph's counts

use super::graph::{BufferKind, Graph, Op, OpKind, NONE};

/// Cost of one op.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct OpCost {
    /// Multiply-accumulates (int8 graph: the stem's input broadcast folded).
    pub macs: u64,
    /// Trained parameters (float graph, BatchNorm unfolded, stem 3-channel).
    pub params: u64,
    /// Flash bytes of the op's packed int8 tensors (weights, int32 bias,
    /// int32 multiplier and shift per output channel).
    pub flash_bytes: u64,
    /// Bytes of the op's output view.
    pub output_bytes: u64,
}

/// Flash bytes per output channel besides the weights: bias, multiplier, shift (i32 each).
pub const PER_CHANNEL_BYTES: u64 = 12;

impl<const O: usize, const B: usize> Graph<O, B> {
    const fn buffer_shape(&self, id: u16) -> super::graph::Shape {
        match self.buffer_at(id) {
            Some(b) => b.shape,
            None => super::graph::Shape::new(0, 0, 0),
        }
    }

    /// The cost of `op`.
    pub const fn op_cost(&self, op: &Op) -> OpCost {
        let out = self.buffer_shape(op.output.buffer);
        let out_elems = op.output.c as u64 * out.plane() as u64;
        let cin = op.in_channels() as u64;
        let cout = op.output.c as u64;
        let mut cost = OpCost {
            macs: 0,
            params: 0,
            flash_bytes: 0,
            output_bytes: out_elems,
        };
        match op.kind {
            OpKind::Conv {
                k,
                bn,
                bias,
                broadcast,
                ..
            } => {
                let taps = k as u64 * k as u64;
                cost.macs = out_elems * cin * taps;
                cost.params = cout * cin * broadcast as u64 * taps
                    + if bias { cout } else { 0 }
                    + if bn { 4 * cout } else { 0 };
                cost.flash_bytes = cout * cin * taps + PER_CHANNEL_BYTES * cout;
            }
            OpKind::Affine { .. } => {
                cost.macs = out_elems;
                cost.params = 4 * cout;
                cost.flash_bytes = cout + PER_CHANNEL_BYTES * cout;
            }
            OpKind::FullyConnected { .. } => {
                cost.macs = cin * cout;
                cost.params = cin * cout + cout;
                cost.flash_bytes = cin * cout + PER_CHANNEL_BYTES * cout;
            }
            OpKind::Mul => cost.macs = out_elems,
            OpKind::Sigmoid => cost.flash_bytes = 256,
            // No weights; their cost is their output.
            OpKind::Quantize
            | OpKind::MaxPool { .. }
            | OpKind::AvgPool { .. }
            | OpKind::Upsample2x
            | OpKind::Mean { .. }
            | OpKind::Add { .. }
            | OpKind::GlobalAvgPool => {}
        }
        if let Some(b) = self.buffer_at(op.output.buffer) {
            if matches!(b.kind, BufferKind::Output) {
                cost.output_bytes = 4 * cout; // f32
            }
        }
        cost
    }

    /// Sum of every op's cost.
    pub const fn total_cost(&self) -> OpCost {
        let mut t = OpCost {
            macs: 0,
            params: 0,
            flash_bytes: 0,
            output_bytes: 0,
        };
        let ops = self.ops();
        let mut i = 0;
        while i < ops.len() {
            let c = self.op_cost(&ops[i]);
            t.macs += c.macs;
            t.params += c.params;
            t.flash_bytes += c.flash_bytes;
            t.output_bytes += c.output_bytes;
            i += 1;
        }
        t
    }

    /// Bytes of int8 buffer `id` (0 for output buffers).
    pub const fn buffer_bytes(&self, id: u16) -> usize {
        match self.buffer_at(id) {
            Some(b) if matches!(b.kind, BufferKind::Int8) => b.shape.elems(),
            _ => 0,
        }
    }

    /// Op index range `[first, last]` during which buffer `id` is live (written
    /// first at `first`, read last at `last`); `None` if no op touches it.
    pub const fn lifetime(&self, id: u16) -> Option<(usize, usize)> {
        let ops = self.ops();
        let mut first = usize::MAX;
        let mut last = 0;
        let mut i = 0;
        while i < ops.len() {
            let op = &ops[i];
            if op.output.buffer == id || op.inputs[0].buffer == id || op.inputs[1].buffer == id {
                if first == usize::MAX {
                    first = i;
                }
                last = i;
            }
            i += 1;
        }
        if first == usize::MAX || id == NONE {
            None
        } else {
            Some((first, last))
        }
    }

    /// Largest sum of bytes of int8 buffers live at once: no arena can be smaller.
    pub const fn peak_live_bytes(&self) -> usize {
        let n_ops = self.op_count();
        let n_buf = self.buffer_count();
        let mut peak = 0;
        let mut i = 0;
        while i < n_ops {
            let mut live = 0;
            let mut b = 0;
            while b < n_buf {
                if let Some((first, last)) = self.lifetime(b as u16) {
                    if first <= i && i <= last {
                        live += self.buffer_bytes(b as u16);
                    }
                }
                b += 1;
            }
            if live > peak {
                peak = live;
            }
            i += 1;
        }
        peak
    }
}
