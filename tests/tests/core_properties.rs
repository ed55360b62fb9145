//! Proptest: random small configurations — every attention variant (none,
//! U-Net, UNet++) and encoder (DenseNet with and without bottleneck,
//! ResNet), odd input sizes, stride-2 stems with padding, 1-channel stems —
//! with seeded weights and random images: the core's interpreter equals the
//! integer reference on every layer.

use proptest::prelude::*;
use radarloc_core::interpreter::Model;
use radarloc_core::model::{Attention, DenseNetConfig, Encoder, ModelConfig, ResNetConfig};
use radarloc_core::CartesianGrid;
use radarloc_host::graph::host_graph;
use radarloc_host::reference::int::IntModel;
use radarloc_host::tools::blob::write_blob;
use radarloc_tests::{assert_layers_equal, core_layers, reference_layers, seeded_quant_model};

fn leak<T: Clone>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

fn attention() -> impl Strategy<Value = Attention> {
    prop_oneof![
        Just(Attention::None),
        prop::collection::vec(1u16..5, 1..4).prop_map(|w| Attention::UNet { widths: leak(w) }),
        prop::collection::vec(1u16..5, 1..4)
            .prop_map(|w| Attention::UNetPlusPlus { widths: leak(w) }),
    ]
}

fn stem() -> impl Strategy<Value = (u16, u8, u8, bool)> {
    (
        1u16..6,
        prop_oneof![Just(1u8), Just(3), Just(5), Just(7)],
        1u8..3,
        any::<bool>(),
    )
}

fn encoder() -> impl Strategy<Value = Encoder> {
    prop_oneof![
        (
            stem(),
            prop::collection::vec(1u8..3, 1..4),
            1u16..5,
            0u16..7,
            prop_oneof![Just(50u8), Just(100)]
        )
            .prop_map(
                |((c, k, s, pool), blocks, growth, bottleneck, compression)| {
                    Encoder::DenseNet(DenseNetConfig {
                        stem_channels: c,
                        stem_kernel: k,
                        stem_stride: s,
                        stem_pool: pool,
                        blocks: leak(blocks),
                        growth,
                        bottleneck,
                        compression_percent: compression,
                    })
                }
            ),
        (stem(), prop::collection::vec((1u8..3, 1u16..6), 1..4)).prop_map(
            |((c, k, s, pool), stages)| {
                Encoder::ResNet(ResNetConfig {
                    stem_channels: c,
                    stem_kernel: k,
                    stem_stride: s,
                    stem_pool: pool,
                    stages: leak(stages.iter().map(|s| s.0).collect()),
                    widths: leak(stages.iter().map(|s| s.1).collect()),
                })
            }
        ),
    ]
}

fn config() -> impl Strategy<Value = ModelConfig> {
    (
        attention(),
        encoder(),
        9u16..40,
        1u16..9,
        prop::collection::vec(1u16..7, 0..3),
    )
        .prop_map(|(attention, encoder, width, features, head)| {
            let levels = match attention {
                Attention::None => 0,
                Attention::UNet { widths } | Attention::UNetPlusPlus { widths } => widths.len(),
            };
            // The attention levels need a width divisible by 2^(levels−1);
            // without attention (or with one level) odd widths stay odd.
            let step = 1u16 << levels.saturating_sub(1);
            let width = (width / step).max(1) * step;
            ModelConfig {
                name: "PROP",
                input: CartesianGrid::new(width, 1.0),
                attention,
                encoder,
                features,
                head_hidden: leak(head),
            }
        })
}

/// Deterministic radar-like images: sparse bright returns on a dark floor.
fn images(width: u16, seed: u64, n: usize) -> Vec<Vec<u8>> {
    let mut s = seed | 1;
    (0..n)
        .map(|_| {
            (0..usize::from(width) * usize::from(width))
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    let r = (s >> 40) as u8;
                    if r > 230 {
                        r
                    } else {
                        r / 8
                    }
                })
                .collect()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn core_equals_integer_reference_on_random_configurations(cfg in config(), seed in 0u64..1000) {
        prop_assume!(cfg.check().is_ok());
        let graph = host_graph(&cfg);
        prop_assume!(!graph.overflowed());
        // Configurations whose encoder pools the image away are not networks.
        prop_assume!(graph.buffers().iter().all(|b| b.shape.elems() > 0));
        let imgs = images(cfg.input.width, seed, 2);
        let q = seeded_quant_model(cfg, seed, &imgs);
        let blob = write_blob(&q).unwrap();
        let int = IntModel::new(q);
        let plan = graph.plan_arena();
        for (i, image) in imgs.iter().enumerate() {
            let model = Model::new(&cfg, graph.view(), plan.view(), &blob).unwrap();
            let (core, _) = core_layers(model, image);
            let reference = reference_layers(&int, image);
            assert_layers_equal(&*graph, &core, &reference, &format!("{cfg:?} image {i}"));
        }
    }
}
