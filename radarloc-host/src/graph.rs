//! The lowered graph on the host: room for any configuration, on the heap.

use std::sync::OnceLock;

use radarloc_core::model::arena::ArenaPlan;
use radarloc_core::model::graph::{Graph, MAX_BUFFERS, MAX_OPS};
use radarloc_core::model::{lower, ModelConfig, PRESETS};

/// A graph with room for any configuration.
pub type HostGraph = Graph<MAX_OPS, MAX_BUFFERS>;

/// Lowers `cfg` on the heap.
pub fn host_graph(cfg: &ModelConfig) -> Box<HostGraph> {
    Box::new(lower::<MAX_OPS, MAX_BUFFERS>(cfg))
}

/// A preset lowered and planned on the host.
#[derive(Debug)]
pub struct Lowered {
    /// The configuration.
    pub config: ModelConfig,
    /// Its graph.
    pub graph: HostGraph,
    /// Its arena plan.
    pub plan: ArenaPlan<MAX_BUFFERS>,
}

/// The host's preset table: every preset of [`PRESETS`] lowered and
/// planned once per process, on first use (the core compiles in only MICRO
/// and PAPER; the ablation presets run on the host from here).
pub fn lowered_presets() -> &'static [Lowered] {
    static TABLE: OnceLock<Vec<Lowered>> = OnceLock::new();
    TABLE.get_or_init(|| {
        PRESETS
            .iter()
            .map(|cfg| {
                let graph = *host_graph(cfg);
                let plan = graph.plan_arena();
                Lowered {
                    config: *cfg,
                    graph,
                    plan,
                }
            })
            .collect()
    })
}

/// The preset of fingerprint `fingerprint` from [`lowered_presets`].
pub fn lowered_by_fingerprint(fingerprint: u64) -> Option<&'static Lowered> {
    lowered_presets()
        .iter()
        .find(|l| l.config.fingerprint() == fingerprint)
}
