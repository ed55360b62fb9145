//! The tensor table at run time: ops run in graph order and the records are
//! sorted by (op, role), so one cursor walks the table once per inference.

use super::format::{Role, TensorRecord, TENSOR_RECORD_BYTES};
use crate::kernels::{LeF32s, LeI32s, PerChannelQuant};

/// The tensors of one op, borrowed from the blob (empty when absent).
#[derive(Clone, Copy, Debug, Default)]
pub struct OpTensors<'b> {
    /// int8 weights.
    pub weights: &'b [i8],
    /// int32 bias.
    pub bias: LeI32s<'b>,
    /// Multipliers and shifts.
    pub quant: PerChannelQuant<'b>,
    /// Sigmoid table.
    pub table: &'b [i8],
    /// Dequantization factors of a last layer.
    pub dequant: LeF32s<'b>,
}

/// Walks a tensor table in order.
#[derive(Clone, Copy, Debug)]
pub struct TensorCursor<'b> {
    records: &'b [u8],
    payload: &'b [u8],
    next: usize,
}

impl<'b> TensorCursor<'b> {
    /// A cursor at the first record.
    pub const fn new(records: &'b [u8], payload: &'b [u8]) -> Self {
        Self {
            records,
            payload,
            next: 0,
        }
    }

    /// Record `i`.
    pub fn record(&self, i: usize) -> Option<TensorRecord> {
        let at = i.checked_mul(TENSOR_RECORD_BYTES)?;
        TensorRecord::from_bytes(self.records.get(at..at + TENSOR_RECORD_BYTES)?)
    }

    /// The bytes a record points to (`None` if out of the payload).
    pub fn bytes(&self, r: &TensorRecord) -> Option<&'b [u8]> {
        let role = Role::from_u8(r.role)?;
        let start = r.offset as usize;
        let len = (r.len as usize).checked_mul(role.dtype().size())?;
        self.payload.get(start..start.checked_add(len)?)
    }

    /// Collects the records of op `op` (which must be at the cursor or
    /// later) and moves past them.
    pub fn take(&mut self, op: u16) -> OpTensors<'b> {
        let mut t = OpTensors::default();
        while let Some(r) = self.record(self.next) {
            if r.op > op {
                break;
            }
            self.next += 1;
            if r.op < op {
                continue;
            }
            let (Some(role), Some(bytes)) = (Role::from_u8(r.role), self.bytes(&r)) else {
                continue;
            };
            let i32s = LeI32s::new(bytes).unwrap_or_default();
            match role {
                Role::Weights => t.weights = bytemuck::cast_slice(bytes),
                Role::Bias => t.bias = i32s,
                Role::Multiplier => t.quant.multiplier = i32s,
                Role::Shift => t.quant.shift = i32s,
                Role::Table => t.table = bytemuck::cast_slice(bytes),
                Role::Dequant => t.dequant = LeF32s::new(bytes).unwrap_or_default(),
            }
        }
        t
    }
}
