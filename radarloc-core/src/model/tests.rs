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

/// No two buffers whose lifetimes overlap may share arena bytes.
fn check_plan<const O: usize, const B: usize>(g: &Graph<O, B>, plan: &arena::ArenaPlan<B>) {
    let n = g.buffer_count();
    for a in 0..n {
        for b in a + 1..n {
            let (Some((fa, la)), Some((fb, lb))) = (g.lifetime(a as u16), g.lifetime(b as u16))
            else {
                continue;
            };
            let (sa, sb) = (g.buffer_bytes(a as u16), g.buffer_bytes(b as u16));
            if sa == 0 || sb == 0 || la < fb || lb < fa {
                continue;
            }
            let (oa, ob) = (plan.offsets[a], plan.offsets[b]);
            assert!(
                oa + sa <= ob || ob + sb <= oa,
                "buffers {a} and {b} overlap"
            );
        }
        assert!(plan.offsets[a] + g.buffer_bytes(a as u16) <= plan.size);
    }
}

#[test]
fn arena_plans_are_valid_and_near_the_lower_bound() {
    check_plan(&MICRO_GRAPH, &MICRO_ARENA);
    check_plan(&PAPER_GRAPH, &PAPER_ARENA);
    for (name, arena, bound) in [
        ("MICRO", MICRO_ARENA_BYTES, MICRO_GRAPH.peak_live_bytes()),
        ("PAPER", PAPER_ARENA_BYTES, PAPER_GRAPH.peak_live_bytes()),
    ] {
        println!(
            "{name}: arena {arena} bytes, lower bound {bound} ({:.2} %)",
            100.0 * arena as f64 / bound as f64 - 100.0
        );
        assert!(arena >= bound);
        assert!(
            arena * 10 <= bound * 11,
            "{name}: arena {arena} more than 10 % above {bound}"
        );
    }
}

#[test]
fn presets_pass_the_config_check_and_broken_configs_fail() {
    for cfg in PRESETS {
        assert_eq!(cfg.check(), Ok(()), "{}", cfg.name);
    }
    let bad = [
        ModelConfig {
            features: 0,
            ..MICRO
        },
        MICRO.with_attention(Attention::UNetPlusPlus { widths: &[] }),
        MICRO.with_attention(Attention::UNetPlusPlus { widths: &[4, 0] }),
        // 64 is not divisible by 2^7.
        MICRO.with_attention(Attention::UNetPlusPlus { widths: &[1; 8] }),
        ModelConfig {
            head_hidden: &[0],
            ..MICRO
        },
        ModelConfig {
            input: crate::CartesianGrid::new(0, 1.0),
            ..MICRO
        },
        MICRO.with_encoder(Encoder::ResNet(ResNetConfig {
            stem_channels: 8,
            stem_kernel: 3,
            stem_stride: 1,
            stem_pool: false,
            stages: &[1, 1],
            widths: &[8],
        })),
    ];
    for cfg in bad {
        assert_eq!(cfg.check(), Err(crate::Error::InvalidConfig), "{cfg:?}");
    }
}

#[test]
fn the_split_micro_plan_is_valid_and_no_larger() {
    let plan = MICRO_ARENA_SPLIT;
    check_plan(&MICRO_GRAPH, &plan);
    assert_eq!(plan.size, MICRO_ARENA_BYTES);
    assert_eq!(plan.split, MICRO_ARENA_FIRST_BYTES);
    assert_eq!(plan.size - plan.split, MICRO_ARENA_SECOND_BYTES);
    for b in 0..MICRO_GRAPH.buffer_count() {
        let (start, len) = (plan.offsets[b], MICRO_GRAPH.buffer_bytes(b as u16));
        if MICRO_GRAPH.lifetime(b as u16).is_some() && len > 0 {
            assert!(
                start + len <= plan.split || start >= plan.split,
                "buffer {b} crosses the split"
            );
        }
    }
    // A plan in one region has no second region.
    assert_eq!(MICRO_ARENA.split, MICRO_ARENA.size);
}
