//! The lowered graph on the host: room for any configuration, on the heap.

use radarloc_core::model::graph::{Graph, MAX_BUFFERS, MAX_OPS};
use radarloc_core::model::lower;
use radarloc_core::model::ModelConfig;

/// A graph with room for any configuration.
pub type HostGraph = Graph<MAX_OPS, MAX_BUFFERS>;

/// Lowers `cfg` on the heap.
pub fn host_graph(cfg: &ModelConfig) -> Box<HostGraph> {
    Box::new(lower::<MAX_OPS, MAX_BUFFERS>(cfg))
}
