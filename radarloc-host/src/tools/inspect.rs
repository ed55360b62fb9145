//! `radarloc inspect`: per-layer MACs, parameters, activation and flash
//! bytes of a configuration, the peak of live activations (the lower bound
//! of any arena) and the totals, for people (a table) or machines (JSON).

use radarloc_core::model::graph::{BufferKind, Op, OpKind};

use crate::weights::names::{is_resnet, layer_name};
use radarloc_core::model::ModelConfig;
use radarloc_core::polar::PolarLut;
use radarloc_core::ScanGeometry;
use serde::Serialize;

use crate::graph::host_graph;

/// One layer's row.
#[derive(Clone, Debug, Serialize)]
pub struct LayerRow {
    /// Op index.
    pub index: usize,
    /// Where it sits.
    pub name: String,
    /// What it computes.
    pub kind: String,
    /// Output shape [c, h, w].
    pub output: [u16; 3],
    /// Multiply-accumulates.
    pub macs: u64,
    /// Trained parameters.
    pub params: u64,
    /// Output bytes.
    pub activation_bytes: u64,
    /// Packed flash bytes.
    pub flash_bytes: u64,
}

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct Inspection {
    /// Configuration name.
    pub name: String,
    /// Fingerprint (hex).
    pub fingerprint: String,
    /// Input width, px.
    pub input_width: u16,
    /// Input resolution, m/px.
    pub input_resolution_m: f64,
    /// Layers.
    pub layers: Vec<LayerRow>,
    /// Total MACs per scan.
    pub total_macs: u64,
    /// Total parameters.
    pub total_params: u64,
    /// Total packed weight bytes.
    pub weight_flash_bytes: u64,
    /// Polar→Cartesian lookup-table bytes for the input grid.
    pub lut_flash_bytes: u64,
    /// Largest sum of int8 buffers live at once (the arena's lower bound).
    pub peak_live_bytes: u64,
    /// The activation arena the core plans (liveness, greedy by size;
    /// `MICRO_ARENA_BYTES` for MICRO).
    pub arena_bytes: u64,
    /// The Cartesian input image (u8).
    pub input_image_bytes: u64,
    /// The streaming converter's two rows.
    pub polar_row_bytes: u64,
}

fn kind_name(op: &Op) -> String {
    match op.kind {
        OpKind::Quantize => "quantize".into(),
        OpKind::Conv {
            k,
            stride,
            bn,
            relu,
            ..
        } => {
            format!(
                "conv{k}x{k}/{stride}{}{}",
                if bn { "+bn" } else { "" },
                if relu { "+relu" } else { "" }
            )
        }
        OpKind::Affine { relu } => format!("bn{}", if relu { "+relu" } else { "" }),
        OpKind::MaxPool { k, stride, .. } => format!("maxpool{k}x{k}/{stride}"),
        OpKind::AvgPool { k, stride } => format!("avgpool{k}x{k}/{stride}"),
        OpKind::Upsample2x => "upsample×2".into(),
        OpKind::Mean { groups } => format!("mean of {groups}"),
        OpKind::Sigmoid => "sigmoid".into(),
        OpKind::Mul => "mul".into(),
        OpKind::Add { relu } => format!("add{}", if relu { "+relu" } else { "" }),
        OpKind::GlobalAvgPool => "gap".into(),
        OpKind::FullyConnected { relu } => format!("fc{}", if relu { "+relu" } else { "" }),
    }
}

/// Inspects `cfg`.
pub fn inspect(cfg: &ModelConfig) -> Inspection {
    let g = host_graph(cfg);
    let layers: Vec<LayerRow> = g
        .ops()
        .iter()
        .enumerate()
        .map(|(index, op)| {
            let c = g.op_cost(op);
            let s = g.buffers()[usize::from(op.output.buffer)].shape;
            LayerRow {
                index,
                name: layer_name(op.tag, is_resnet(cfg)),
                kind: kind_name(op),
                output: [op.output.c, s.h, s.w],
                macs: c.macs,
                params: c.params,
                activation_bytes: c.output_bytes,
                flash_bytes: c.flash_bytes,
            }
        })
        .collect();
    let t = g.total_cost();
    let geometry = ScanGeometry::CTS350X;
    let _ = BufferKind::Int8;
    Inspection {
        name: cfg.name.into(),
        fingerprint: format!("{:#018x}", cfg.fingerprint()),
        input_width: cfg.input.width,
        input_resolution_m: cfg.input.resolution_m,
        layers,
        total_macs: t.macs,
        total_params: t.params,
        weight_flash_bytes: t.flash_bytes,
        lut_flash_bytes: (PolarLut::capacity_for(&cfg.input) * 8) as u64,
        peak_live_bytes: g.peak_live_bytes() as u64,
        arena_bytes: g.plan_arena().size as u64,
        input_image_bytes: cfg.input.pixels() as u64,
        polar_row_bytes: radarloc_core::polar::stream_row_buffer_len(&geometry) as u64,
    }
}

/// The table people read.
pub fn render(i: &Inspection, per_layer: bool) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "{} (fingerprint {}): input {} px × {} m\n",
        i.name, i.fingerprint, i.input_width, i.input_resolution_m
    ));
    if per_layer {
        s.push_str(&format!(
            "{:>4}  {:<34} {:<18} {:>15} {:>12} {:>10} {:>11} {:>10}\n",
            "op", "layer", "kind", "output c×h×w", "MACs", "params", "act bytes", "flash B"
        ));
        for l in &i.layers {
            s.push_str(&format!(
                "{:>4}  {:<34} {:<18} {:>15} {:>12} {:>10} {:>11} {:>10}\n",
                l.index,
                l.name,
                l.kind,
                format!("{}×{}×{}", l.output[0], l.output[1], l.output[2]),
                l.macs,
                l.params,
                l.activation_bytes,
                l.flash_bytes
            ));
        }
    }
    let kib = |b: u64| b as f64 / 1024.0;
    s.push_str(&format!(
        "total: {:.2} M MACs, {:.3} M params, weights {:.1} KiB flash + LUT {:.1} KiB\n",
        i.total_macs as f64 / 1e6,
        i.total_params as f64 / 1e6,
        kib(i.weight_flash_bytes),
        kib(i.lut_flash_bytes)
    ));
    s.push_str(&format!(
        "RAM: peak live activations {:.1} KiB (arena lower bound) + input image {:.1} KiB + polar rows {:.1} KiB = {:.1} KiB\n",
        kib(i.peak_live_bytes),
        kib(i.input_image_bytes),
        kib(i.polar_row_bytes),
        kib(i.peak_live_bytes + i.input_image_bytes + i.polar_row_bytes)
    ));
    s
}
