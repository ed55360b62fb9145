//! The RadarLoc network: compile-time configuration, its layer graph and
//! what it costs.

pub mod config;
pub mod cost;
pub mod graph;

pub use config::{
    preset, Attention, DenseNetConfig, Encoder, ModelConfig, ResNetConfig, MICRO, PAPER, PRESETS,
};
pub use cost::OpCost;
pub use graph::{graph_size, lower, Buffer, BufferKind, Graph, Op, OpKind, Shape, Tag, View};

/// (ops, buffers) of the MICRO graph.
pub const MICRO_SIZE: (usize, usize) = graph_size(&MICRO);
/// The MICRO graph type.
pub type MicroGraph = Graph<{ MICRO_SIZE.0 }, { MICRO_SIZE.1 }>;
/// The MICRO graph, lowered at compile time.
pub const MICRO_GRAPH: MicroGraph = lower(&MICRO);

/// (ops, buffers) of the PAPER graph.
pub const PAPER_SIZE: (usize, usize) = graph_size(&PAPER);
/// The PAPER graph type.
pub type PaperGraph = Graph<{ PAPER_SIZE.0 }, { PAPER_SIZE.1 }>;
/// The PAPER graph, lowered at compile time.
pub const PAPER_GRAPH: PaperGraph = lower(&PAPER);

#[cfg(test)]
mod tests;
