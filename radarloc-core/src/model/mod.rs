//! The RadarLoc network: compile-time configuration, its layer graph and
//! what it costs.

pub mod arena;
pub mod config;
pub mod cost;
pub mod graph;
pub mod lower;

pub use arena::Arena;
pub use config::{
    preset, Attention, DenseNetConfig, Encoder, ModelConfig, ResNetConfig, MICRO, PAPER, PRESETS,
};
pub use cost::OpCost;
pub use graph::{Branch, Buffer, BufferKind, Graph, Op, OpKind, Shape, Stage, Tag, View};
pub use lower::{graph_size, lower};

/// (ops, buffers) of the MICRO graph.
pub const MICRO_SIZE: (usize, usize) = graph_size(&MICRO);
/// The MICRO graph type.
pub type MicroGraph = Graph<{ MICRO_SIZE.0 }, { MICRO_SIZE.1 }>;
/// The MICRO graph, lowered at compile time.
pub const MICRO_GRAPH: MicroGraph = lower(&MICRO);

/// MICRO's arena plan.
pub const MICRO_ARENA: arena::ArenaPlan<{ MICRO_SIZE.1 }> = MICRO_GRAPH.plan_arena();
/// Bytes of MICRO's activation arena (declare `static mut ARENA: Arena<MICRO_ARENA_BYTES>`).
pub const MICRO_ARENA_BYTES: usize = MICRO_ARENA.size;

/// Bytes of the first region of [`MICRO_ARENA_SPLIT`].
pub const MICRO_ARENA_FIRST_BYTES: usize = 73_728;
/// MICRO's arena plan in two regions, for parts whose RAM is in two
/// memories (the STM32F405/407: 72 KiB of SRAM and 32 KiB of CCM), with
/// [`Interpreter::new_split`](crate::interpreter::Interpreter::new_split).
/// No larger than the one-region plan: the split falls where no live
/// buffer has to cross it.
pub const MICRO_ARENA_SPLIT: arena::ArenaPlan<{ MICRO_SIZE.1 }> =
    MICRO_GRAPH.plan_arena_split(MICRO_ARENA_FIRST_BYTES);
/// Bytes of the second region of [`MICRO_ARENA_SPLIT`].
pub const MICRO_ARENA_SECOND_BYTES: usize = MICRO_ARENA_SPLIT.size - MICRO_ARENA_FIRST_BYTES;
const _: () = assert!(MICRO_ARENA_SPLIT.size == MICRO_ARENA_BYTES);
const _: () = assert!(MICRO_ARENA_SPLIT.split == MICRO_ARENA_FIRST_BYTES);

/// (ops, buffers) of the PAPER graph.
pub const PAPER_SIZE: (usize, usize) = graph_size(&PAPER);
/// The PAPER graph type.
pub type PaperGraph = Graph<{ PAPER_SIZE.0 }, { PAPER_SIZE.1 }>;
/// The PAPER graph, lowered at compile time.
pub const PAPER_GRAPH: PaperGraph = lower(&PAPER);

#[cfg(test)]
mod tests;
/// PAPER's arena plan.
pub const PAPER_ARENA: arena::ArenaPlan<{ PAPER_SIZE.1 }> = PAPER_GRAPH.plan_arena();
/// Bytes of PAPER's activation arena.
pub const PAPER_ARENA_BYTES: usize = PAPER_ARENA.size;
