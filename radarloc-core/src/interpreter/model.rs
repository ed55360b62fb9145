//! A blob validated against a compiled network: everything the interpreter
//! will read is checked once, here, before the first inference.

use crate::blob::format::{
    BufferRecord, DType, Role, BUFFER_RECORD_BYTES, PAYLOAD_ALIGN, TENSOR_RECORD_BYTES,
};
use crate::blob::{
    Blob, TensorCursor, MAX_DEQUANT, MAX_FIX_SIGMA, MAX_TRANSLATION_MEAN_M, MAX_TRANSLATION_STD_M,
    MIN_FIX_SIGMA, MIN_TRANSLATION_STD_M,
};
use crate::error::Error;
use crate::geometry::{CartesianGrid, ScanGeometry};
use crate::model::arena::PlanView;
use crate::model::graph::{BufferKind, GraphView, Op, OpKind, View};
use crate::model::ModelConfig;

/// Shift range every requantization stage must respect.
pub const SHIFT_RANGE: core::ops::RangeInclusive<i32> = -31..=30;

/// A model ready to run: the compiled graph, its arena plan and a blob that
/// passed every check. Borrows the blob (zero-copy, e.g. from flash).
#[derive(Clone, Copy, Debug)]
pub struct Model<'g, 'b> {
    graph: GraphView<'g>,
    plan: PlanView<'g>,
    blob: Blob<'b>,
}

/// What an op's tensor of one role must look like.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Need {
    role: Role,
    dims: [u16; 4],
}

const fn vector(role: Role, n: u16) -> Need {
    Need {
        role,
        dims: [n, 1, 1, 1],
    }
}

/// The tensors op `op` takes, in role order (at most four).
fn needs(g: GraphView<'_>, op: &Op) -> Result<[Option<Need>; 4], Error> {
    let cout = op.output.c;
    let cin = op.in_channels();
    let requant = |n| {
        [
            Some(vector(Role::Multiplier, n)),
            Some(vector(Role::Shift, n)),
        ]
    };
    let [m, s] = requant(cout);
    let weights = |dims| {
        Some(Need {
            role: Role::Weights,
            dims,
        })
    };
    let bias = Some(vector(Role::Bias, cout));
    Ok(match op.kind {
        OpKind::Conv { k, .. } => [weights([cout, cin, u16::from(k), u16::from(k)]), bias, m, s],
        OpKind::Affine { .. } => [weights([cout, 1, 1, 1]), bias, m, s],
        OpKind::FullyConnected { .. } => {
            let input = g
                .buffer_at(op.inputs[0].buffer)
                .ok_or(Error::InvalidGraph)?;
            let fan_in = usize::from(op.inputs[0].c) * input.shape.plane();
            let fan_in = u16::try_from(fan_in).map_err(|_| Error::InvalidGraph)?;
            let w = weights([cout, fan_in, 1, 1]);
            if is_output(g, op.output) {
                [w, bias, Some(vector(Role::Dequant, cout)), None]
            } else {
                [w, bias, m, s]
            }
        }
        OpKind::Upsample2x | OpKind::Mean { .. } | OpKind::Mul => {
            let [m, s] = requant(1);
            [m, s, None, None]
        }
        OpKind::Add { .. } => {
            let [m, s] = requant(3);
            [m, s, None, None]
        }
        OpKind::Sigmoid => [Some(vector(Role::Table, 256)), None, None, None],
        OpKind::Quantize
        | OpKind::MaxPool { .. }
        | OpKind::AvgPool { .. }
        | OpKind::GlobalAvgPool => [None; 4],
    })
}

fn is_output(g: GraphView<'_>, v: View) -> bool {
    g.buffer_at(v.buffer)
        .is_some_and(|b| b.kind == BufferKind::Output)
}

/// Every view inside its buffer; int8 ops write int8 buffers; outputs are 3 floats.
fn check_graph(g: GraphView<'_>) -> Result<(), Error> {
    if g.overflowed()
        || g.ops().is_empty()
        || g.ops().first().map(|o| o.kind) != Some(OpKind::Quantize)
    {
        return Err(Error::InvalidGraph);
    }
    for b in g.buffers() {
        if b.kind == BufferKind::Output && (b.shape.c != 3 || b.shape.plane() != 1) {
            return Err(Error::InvalidGraph);
        }
    }
    for op in g.ops() {
        for v in op.inputs.iter().chain(core::iter::once(&op.output)) {
            if !v.is_some() {
                continue;
            }
            let b = g.buffer_at(v.buffer).ok_or(Error::InvalidGraph)?;
            if u32::from(v.c0) + u32::from(v.c) > u32::from(b.shape.c) {
                return Err(Error::InvalidGraph);
            }
        }
        let last = matches!(op.kind, OpKind::FullyConnected { .. }) && is_output(g, op.output);
        if !op.output.is_some() || (is_output(g, op.output) && !last) {
            return Err(Error::InvalidGraph);
        }
        if op.inputs.iter().any(|v| is_output(g, *v)) {
            return Err(Error::InvalidGraph);
        }
    }
    Ok(())
}

/// A plan with an offset for every buffer, each int8 buffer inside the
/// arena it sizes.
fn check_plan(g: GraphView<'_>, plan: PlanView<'_>) -> Result<(), Error> {
    if plan.offsets.len() < g.buffer_count() || plan.split > plan.size {
        return Err(Error::InvalidGraph);
    }
    for (b, &offset) in g.buffers().iter().zip(plan.offsets) {
        let end = offset.checked_add(b.shape.elems());
        let crosses = end.is_some_and(|e| offset < plan.split && e > plan.split);
        if b.kind == BufferKind::Int8 && (end.is_none_or(|e| e > plan.size) || crosses) {
            return Err(Error::InvalidGraph);
        }
    }
    Ok(())
}

impl<'g, 'b> Model<'g, 'b> {
    /// Validates `blob` for network `cfg` lowered to `graph` (which must be
    /// [`lower`](crate::model::lower())`(cfg)`, viewed) with `plan` (its
    /// [`plan_arena`](crate::model::Graph::plan_arena)), checking
    /// integrity, the configuration, the geometry, every buffer record and
    /// every tensor.
    pub fn new(
        cfg: &ModelConfig,
        graph: GraphView<'g>,
        plan: PlanView<'g>,
        blob: &'b [u8],
    ) -> Result<Self, Error> {
        Self::from_blob(cfg, graph, plan, Blob::parse(blob)?)
    }

    /// [`Self::new`] for a blob whose integrity [`Blob::parse`] has already
    /// checked (a host tool that reads the header first parses once).
    pub fn from_blob(
        cfg: &ModelConfig,
        graph: GraphView<'g>,
        plan: PlanView<'g>,
        blob: Blob<'b>,
    ) -> Result<Self, Error> {
        check_graph(graph)?;
        check_plan(graph, plan)?;
        let model = Self { graph, plan, blob };
        model.check_header(cfg)?;
        model.check_buffers()?;
        model.check_tensors()?;
        Ok(model)
    }

    fn check_header(&self, cfg: &ModelConfig) -> Result<(), Error> {
        let h = &self.blob.header;
        let expected = cfg.fingerprint();
        let same_config = cfg.encode().is_some_and(|e| e.as_bytes() == h.config);
        if h.config_fingerprint != expected || !same_config {
            return Err(Error::ConfigMismatch {
                found: h.config_fingerprint,
                expected,
            });
        }
        ScanGeometry::from(h.scan).check()?;
        let grid = CartesianGrid::new(h.grid_width, h.grid_resolution_m);
        if grid.width != cfg.input.width
            || grid.resolution_m.to_bits() != cfg.input.resolution_m.to_bits()
        {
            return Err(Error::GridMismatch);
        }
        // Physical limits (NaN fails every comparison): with them and the
        // dequantization bound, every int32 accumulator gives a finite pose.
        let mean_ok = h
            .translation_mean
            .iter()
            .all(|m| m.abs() <= MAX_TRANSLATION_MEAN_M);
        let std_ok = h
            .translation_std
            .iter()
            .all(|s| (MIN_TRANSLATION_STD_M..=MAX_TRANSLATION_STD_M).contains(s));
        if !mean_ok || !std_ok {
            return Err(Error::BadNormalization);
        }
        let n = h.fix_noise;
        let calibrated = n
            .iter()
            .all(|v| (MIN_FIX_SIGMA..=MAX_FIX_SIGMA).contains(v));
        if !calibrated && n != [0.0; 3] {
            return Err(Error::BadFixNoise);
        }
        Ok(())
    }

    /// Raw bytes of buffer `id`'s record.
    fn record_bytes(&self, id: u16) -> Option<&'b [u8]> {
        let at = usize::from(id) * BUFFER_RECORD_BYTES;
        self.blob.header.buffers.get(at..at + BUFFER_RECORD_BYTES)
    }

    /// The quantization record of buffer `id` (validated in [`Self::new`]).
    pub fn buffer_record(&self, id: u16) -> Option<BufferRecord> {
        BufferRecord::from_bytes(self.record_bytes(id)?)
    }

    fn check_buffers(&self) -> Result<(), Error> {
        let g = self.graph;
        if self.blob.header.buffers.len() != g.buffer_count() * BUFFER_RECORD_BYTES {
            return Err(Error::BufferTable);
        }
        for (id, b) in (0u16..).zip(g.buffers()) {
            let bad = Error::BadQuantization { buffer: id };
            let raw = self.record_bytes(id).ok_or(Error::BufferTable)?;
            let rec = BufferRecord::from_bytes(raw).ok_or(Error::BufferTable)?;
            if raw.get(5..) != Some(&[0u8; 3][..]) {
                return Err(bad);
            }
            if b.kind == BufferKind::Int8 && !(rec.scale.is_finite() && rec.scale > 0.0) {
                return Err(bad);
            }
            if self.record_bytes(b.group) != Some(raw) {
                return Err(bad);
            }
        }
        for op in g.ops() {
            let out = op.output.buffer;
            let zp = |v: View| self.buffer_record(v.buffer).map(|r| r.zero_point);
            let same_as_input = match op.kind {
                OpKind::Quantize => zp(op.output) == Some(-128),
                OpKind::MaxPool { .. } | OpKind::AvgPool { .. } | OpKind::GlobalAvgPool => {
                    zp(op.output) == zp(op.inputs[0])
                }
                // These requantize (their multipliers are checked with
                // their tensors) or dequantize, so any zero point is theirs.
                OpKind::Conv { .. }
                | OpKind::Affine { .. }
                | OpKind::Upsample2x
                | OpKind::Mean { .. }
                | OpKind::Sigmoid
                | OpKind::Mul
                | OpKind::Add { .. }
                | OpKind::FullyConnected { .. } => true,
            };
            if !same_as_input {
                return Err(Error::BadQuantization { buffer: out });
            }
        }
        Ok(())
    }

    fn check_tensors(&self) -> Result<(), Error> {
        let h = &self.blob.header;
        if !h.tensors.len().is_multiple_of(TENSOR_RECORD_BYTES) {
            return Err(Error::TensorTable);
        }
        let table = TensorCursor::new(h.tensors, self.blob.payload);
        let ops = self.graph.ops();
        // Pass 1: every record on its own, their order, and that their bytes
        // are disjoint (each starts at or after the previous one's end).
        let mut last: Option<(u16, u8)> = None;
        let mut end = 0usize;
        for i in 0..h.tensors.len() / TENSOR_RECORD_BYTES {
            let r = table.record(i).ok_or(Error::TensorTable)?;
            let (op, code) = (r.op, r.role);
            if last.is_some_and(|l| l >= (op, code)) {
                return Err(Error::TensorOrder { op });
            }
            last = Some((op, code));
            let role = Role::from_u8(code).ok_or(Error::UnknownRole { op, role: code })?;
            if DType::from_u8(r.dtype) != Some(role.dtype()) {
                return Err(Error::DTypeMismatch { op, role: code });
            }
            if usize::from(op) >= ops.len() {
                return Err(Error::UnexpectedTensor { op, role: code });
            }
            if !(r.offset as usize).is_multiple_of(PAYLOAD_ALIGN) {
                return Err(Error::TensorMisaligned { op, role: code });
            }
            let bytes = table
                .bytes(&r)
                .ok_or(Error::TensorOutOfBounds { op, role: code })?;
            let start = r.offset as usize;
            if start < end {
                return Err(Error::TensorOverlap { op, role: code });
            }
            end = start.saturating_add(bytes.len());
            check_values(op, role, bytes)?;
        }
        // Pass 2: exactly the tensors each op needs, with their shapes.
        let mut i = 0;
        for (index, op) in (0u16..).zip(ops) {
            for need in needs(self.graph, op)?.into_iter().flatten() {
                let code = need.role as u8;
                let r = match table.record(i) {
                    Some(r) if (r.op, r.role) == (index, code) => r,
                    Some(r) if (r.op, r.role) < (index, code) => {
                        return Err(Error::UnexpectedTensor {
                            op: r.op,
                            role: r.role,
                        })
                    }
                    _ => {
                        return Err(Error::MissingTensor {
                            op: index,
                            role: code,
                        })
                    }
                };
                let elems: u32 = need.dims.iter().map(|&d| u32::from(d)).product();
                if r.dims != need.dims || r.len != elems {
                    return Err(Error::TensorShape {
                        op: index,
                        role: code,
                    });
                }
                i += 1;
            }
        }
        if let Some(r) = table.record(i) {
            return Err(Error::UnexpectedTensor {
                op: r.op,
                role: r.role,
            });
        }
        Ok(())
    }

    /// The same model with another arena plan of its graph (e.g. one
    /// split over two memories, for [`Interpreter::new_split`](super::Interpreter::new_split)),
    /// checked as [`Self::new`] checks one: an offset for every buffer,
    /// each inside the arena and none across the split. The caller vouches
    /// that live buffers do not overlap, as for [`Self::new`]'s plan (the
    /// compiled plans are tested for it).
    pub fn with_plan(self, plan: PlanView<'g>) -> Result<Self, Error> {
        check_plan(self.graph, plan)?;
        Ok(Self { plan, ..self })
    }

    /// The graph.
    pub const fn graph(&self) -> GraphView<'g> {
        self.graph
    }

    /// The arena plan.
    pub const fn plan(&self) -> PlanView<'g> {
        self.plan
    }

    /// Arena bytes [`Interpreter::new`](super::Interpreter::new) needs.
    pub const fn arena_bytes(&self) -> usize {
        self.plan.size
    }

    /// The validated blob.
    pub const fn blob(&self) -> &Blob<'b> {
        &self.blob
    }

    /// The scan geometry the model was trained on.
    pub fn scan_geometry(&self) -> ScanGeometry {
        self.blob.header.scan.into()
    }

    /// The fix noise calibrated for the pose filter, if the blob has one.
    pub fn fix_noise(&self) -> Option<crate::filter::FixNoise> {
        let [along_m, across_m, yaw_rad] = self.blob.header.fix_noise;
        (along_m > 0.0).then_some(crate::filter::FixNoise {
            along_m,
            across_m,
            yaw_rad,
        })
    }

    /// The model's Cartesian input grid.
    pub fn grid(&self) -> CartesianGrid {
        CartesianGrid::new(
            self.blob.header.grid_width,
            self.blob.header.grid_resolution_m,
        )
    }
}

/// Shifts in range, multipliers non-negative, dequant factors finite.
fn check_values(op: u16, role: Role, bytes: &[u8]) -> Result<(), Error> {
    let words = bytes
        .chunks_exact(4)
        .filter_map(|c| <[u8; 4]>::try_from(c).ok());
    match role {
        Role::Shift => {
            if words
                .map(i32::from_le_bytes)
                .any(|s| !SHIFT_RANGE.contains(&s))
            {
                return Err(Error::ShiftRange { op });
            }
        }
        Role::Multiplier => {
            if words.map(i32::from_le_bytes).any(|m| m < 0) {
                return Err(Error::MultiplierRange { op });
            }
        }
        Role::Dequant => {
            if words
                .map(f32::from_le_bytes)
                .any(|d| !d.is_finite() || d.abs() > MAX_DEQUANT)
            {
                return Err(Error::BadDequant { op });
            }
        }
        Role::Weights | Role::Bias | Role::Table => {}
    }
    Ok(())
}
