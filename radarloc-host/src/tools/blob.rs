//! A [`QuantModel`] to and from `.rlm` bytes. The format is
//! `docs/blob-format.md`; its one codec is the core's
//! (`radarloc_core::blob`: [`Blob::parse`] and [`writer`]). This module
//! only lays out the tensor table and payload of a `QuantModel`, and reads
//! them back for the host tools.

use radarloc_core::blob::format::{
    BlobHeader, BufferRecord, DType, Role, TensorRecord, BUFFER_RECORD_BYTES, PAYLOAD_ALIGN,
    TENSOR_RECORD_BYTES,
};
use radarloc_core::blob::{writer, Blob};
use radarloc_core::model::{ModelConfig, PRESETS};

use crate::error::ModelError;
use crate::quantized::{QuantModel, QuantOp};

fn align(n: usize) -> usize {
    n.div_ceil(PAYLOAD_ALIGN) * PAYLOAD_ALIGN
}

/// The tensors of one op as (role, dims, bytes).
fn op_tensors(op: &QuantOp) -> Vec<(Role, [u16; 4], Vec<u8>)> {
    let i32s = |v: &[i32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let len = |n: usize| [n as u16, 1, 1, 1];
    let mut out = Vec::new();
    if !op.weights.is_empty() {
        out.push((
            Role::Weights,
            op.weight_dims,
            op.weights.iter().map(|&w| w as u8).collect(),
        ));
    }
    if !op.bias.is_empty() {
        out.push((Role::Bias, len(op.bias.len()), i32s(&op.bias)));
    }
    if !op.multiplier.is_empty() {
        out.push((
            Role::Multiplier,
            len(op.multiplier.len()),
            i32s(&op.multiplier),
        ));
        out.push((Role::Shift, len(op.shift.len()), i32s(&op.shift)));
    }
    if !op.table.is_empty() {
        out.push((
            Role::Table,
            len(op.table.len()),
            op.table.iter().map(|&v| v as u8).collect(),
        ));
    }
    if !op.dequant.is_empty() {
        out.push((
            Role::Dequant,
            len(op.dequant.len()),
            op.dequant.iter().flat_map(|x| x.to_le_bytes()).collect(),
        ));
    }
    out
}

/// Encodes `model` as a blob.
pub fn write_blob(model: &QuantModel) -> Result<Vec<u8>, ModelError> {
    let config = model
        .cfg
        .encode()
        .ok_or_else(|| ModelError::Blob("configuration too large to encode".into()))?;
    let buffers: Vec<u8> = model
        .buffers
        .iter()
        .flat_map(BufferRecord::to_bytes)
        .collect();
    let mut payload = Vec::new();
    let mut tensors = Vec::new();
    for (index, op) in model.ops.iter().enumerate() {
        for (role, dims, bytes) in op_tensors(op) {
            payload.resize(align(payload.len()), 0);
            let record = TensorRecord {
                op: index as u16,
                role: role as u8,
                dtype: role.dtype() as u8,
                offset: payload.len() as u32,
                len: (bytes.len() / role.dtype().size()) as u32,
                dims,
            };
            tensors.extend_from_slice(&record.to_bytes());
            payload.extend_from_slice(&bytes);
        }
    }
    payload.resize(align(payload.len()), 0);
    let header = BlobHeader {
        config_fingerprint: model.cfg.fingerprint(),
        config: config.as_bytes(),
        scan: model.scan.into(),
        grid_width: model.cfg.input.width,
        grid_resolution_m: model.cfg.input.resolution_m,
        translation_mean: model.translation_mean,
        translation_std: model.translation_std,
        fix_noise: model.fix_noise,
        buffers: &buffers,
        tensors: &tensors,
        payload_len: payload.len() as u32,
    };
    writer::to_vec(&header, &payload).map_err(|e| ModelError::Blob(e.to_string()))
}

/// Reads a blob of a known preset back into a [`QuantModel`].
///
/// The core's reader checks the blob (integrity, then everything the
/// header means against the preset's graph): the host is never laxer than
/// the core, and whatever the core rejects is rejected here, with its
/// reason, before anything is read.
pub fn read_blob(blob: &[u8]) -> Result<QuantModel, ModelError> {
    let core_err = |e: radarloc_core::Error| ModelError::Blob(e.to_string());
    let d = Blob::parse(blob).map_err(core_err)?;
    let h = &d.header;
    let cfg: ModelConfig = PRESETS
        .iter()
        .copied()
        .find(|c| {
            c.fingerprint() == h.config_fingerprint
                && c.encode().is_some_and(|e| e.as_bytes() == h.config)
        })
        .ok_or_else(|| {
            ModelError::Blob(format!(
                "configuration {:#018x} is not a known preset",
                h.config_fingerprint
            ))
        })?;
    let lowered = crate::graph::lowered_by_fingerprint(cfg.fingerprint())
        .ok_or_else(|| ModelError::Blob(format!("{} is not lowered", cfg.name)))?;
    let graph = &lowered.graph;
    radarloc_core::interpreter::Model::from_blob(&cfg, graph.view(), lowered.plan.view(), d)
        .map_err(core_err)?;
    let buffers: Vec<BufferRecord> = h
        .buffers
        .chunks_exact(BUFFER_RECORD_BYTES)
        .filter_map(BufferRecord::from_bytes)
        .collect();
    let mut ops = vec![QuantOp::default(); graph.op_count()];
    for rec in h
        .tensors
        .chunks_exact(TENSOR_RECORD_BYTES)
        .filter_map(TensorRecord::from_bytes)
    {
        let role = Role::from_u8(rec.role)
            .ok_or_else(|| ModelError::Blob(format!("unknown role {}", rec.role)))?;
        let dtype = DType::from_u8(rec.dtype)
            .ok_or_else(|| ModelError::Blob(format!("unknown dtype {}", rec.dtype)))?;
        let start = rec.offset as usize;
        let bytes = d
            .payload
            .get(start..start + rec.len as usize * dtype.size())
            .ok_or_else(|| ModelError::Blob(format!("tensor of op {} past the payload", rec.op)))?;
        let op = ops
            .get_mut(usize::from(rec.op))
            .ok_or_else(|| ModelError::Blob(format!("tensor of op {} beyond the graph", rec.op)))?;
        let i32s = || {
            bytes
                .chunks_exact(4)
                .map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect::<Vec<_>>()
        };
        match role {
            Role::Weights => {
                op.weights = bytes.iter().map(|&b| b as i8).collect();
                op.weight_dims = rec.dims;
            }
            Role::Bias => op.bias = i32s(),
            Role::Multiplier => op.multiplier = i32s(),
            Role::Shift => op.shift = i32s(),
            Role::Table => op.table = bytes.iter().map(|&b| b as i8).collect(),
            Role::Dequant => {
                op.dequant = bytes
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect()
            }
        }
    }
    Ok(QuantModel {
        cfg,
        scan: h.scan.into(),
        buffers,
        ops,
        translation_mean: h.translation_mean,
        translation_std: h.translation_std,
        fix_noise: h.fix_noise,
    })
}
