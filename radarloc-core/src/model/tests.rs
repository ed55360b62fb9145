//! Unit tests of configuration lowering and costs.

extern crate std;
use std::println;

use super::*;

#[test]
fn presets_lower_without_overflow() {
    assert!(!MICRO_GRAPH.overflowed());
    assert!(!PAPER_GRAPH.overflowed());
    for (name, ops, bufs, t, peak) in [
        (
            "MICRO",
            MICRO_GRAPH.op_count(),
            MICRO_GRAPH.buffer_count(),
            MICRO_GRAPH.total_cost(),
            MICRO_GRAPH.peak_live_bytes(),
        ),
        (
            "PAPER",
            PAPER_GRAPH.op_count(),
            PAPER_GRAPH.buffer_count(),
            PAPER_GRAPH.total_cost(),
            PAPER_GRAPH.peak_live_bytes(),
        ),
    ] {
        println!(
            "{name}: {ops} ops {bufs} buffers, {} MACs, {} params, {} flash, peak {}",
            t.macs, t.params, t.flash_bytes, peak
        );
    }
}
