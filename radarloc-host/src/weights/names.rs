//! The tensor-naming contract between training, the float reference and
//! `pack` (documented in ARCHITECTURE.md, "Tensor names").
//!
//! A module name plus `.weight` / `.bias` for convolutions and linear
//! layers; a BatchNorm module has `.weight` (γ), `.bias` (β),
//! `.running_mean`, `.running_var` (ε = 1e-5). Shapes are PyTorch's:
//! conv `[out, in, k, k]`, linear `[out, in]`.

use radarloc_core::model::graph::{Op, OpKind, Tag};

/// BatchNorm ε.
pub const BN_EPS: f32 = 1e-5;

/// Training-set translation mean, `[3]`.
pub const TRANSLATION_MEAN: &str = "normalization.translation_mean";
/// Training-set translation std, `[3]`.
pub const TRANSLATION_STD: &str = "normalization.translation_std";

/// The trained tensors of one op.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OpTensors {
    /// Weight tensor name and shape (conv, linear).
    pub weight: Option<(String, Vec<usize>)>,
    /// Bias tensor name and shape.
    pub bias: Option<(String, Vec<usize>)>,
    /// BatchNorm module name and its channel count.
    pub bn: Option<(String, usize)>,
}

fn dense_layer(b: u8, l: u8) -> String {
    format!("encoder.denseblock{}.denselayer{}", b + 1, l + 1)
}

fn res_block(s: u8, b: u8) -> String {
    format!("encoder.layer{}.{}", s + 1, b)
}

/// The one name of the layer `tag` marks, everywhere (`inspect`,
/// `run-reference`, the calibration report, the graph JSON): for a layer
/// with trained tensors, the module they belong to (its conv or linear, or
/// the BatchNorm of a pre-activation); `resnet` selects ResNet's stem
/// names (torchvision's: `conv1`, `maxpool`; DenseNet's `conv0`, `pool0`).
pub fn layer_name(tag: Tag, resnet: bool) -> String {
    match tag {
        Tag::Empty => "-".into(),
        Tag::Input => "input".into(),
        Tag::AttPool { i } => format!("attention.pool{i}"),
        Tag::AttNode { i, j } => format!("attention.x{i}_{j}"),
        Tag::AttUp { i, j } => format!("attention.up{i}_{j}"),
        Tag::AttMean => "attention.mean".into(),
        Tag::AttOut => "attention.out".into(),
        Tag::AttSigmoid => "attention.sigmoid".into(),
        Tag::AttMask => "attention.mask×input".into(),
        Tag::Stem if resnet => "encoder.conv1".into(),
        Tag::Stem => "encoder.conv0".into(),
        Tag::StemPool if resnet => "encoder.maxpool".into(),
        Tag::StemPool => "encoder.pool0".into(),
        Tag::DenseNorm { b, l } => format!("{}.norm1", dense_layer(b, l)),
        Tag::DenseBottleneck { b, l } => format!("{}.conv1", dense_layer(b, l)),
        Tag::DenseConv { b, l } => format!("{}.conv2", dense_layer(b, l)),
        Tag::TransitionNorm { b } => format!("encoder.transition{}.norm", b + 1),
        Tag::TransitionConv { b } => format!("encoder.transition{}.conv", b + 1),
        Tag::TransitionPool { b } => format!("encoder.transition{}.pool", b + 1),
        Tag::FinalNorm => "encoder.norm_final".into(),
        Tag::ResConv1 { s, b } => format!("{}.conv1", res_block(s, b)),
        Tag::ResConv2 { s, b } => format!("{}.conv2", res_block(s, b)),
        Tag::ResDown { s, b } => format!("{}.downsample", res_block(s, b)),
        Tag::ResAdd { s, b } => format!("{}.add", res_block(s, b)),
        Tag::Gap => "global_avg_pool".into(),
        Tag::Fc => "fc".into(),
        Tag::Head { branch, layer } => format!("head.{}.{layer}", branch.name()),
    }
}

/// Whether `cfg` names its layers as a ResNet (see [`layer_name`]).
pub fn is_resnet(cfg: &radarloc_core::model::ModelConfig) -> bool {
    matches!(cfg.encoder, radarloc_core::model::Encoder::ResNet(_))
}

/// (conv/linear module, following BatchNorm module) of a tag.
fn modules(tag: Tag, resnet: bool) -> (Option<String>, Option<String>) {
    let both = |m: String, bn: String| (Some(m), Some(bn));
    match tag {
        Tag::AttNode { i, j } => both(
            format!("attention.x{i}_{j}.conv"),
            format!("attention.x{i}_{j}.bn"),
        ),
        Tag::AttOut => (Some("attention.out".into()), None),
        Tag::Stem if resnet => both("encoder.conv1".into(), "encoder.bn1".into()),
        Tag::Stem => both("encoder.conv0".into(), "encoder.norm0".into()),
        Tag::DenseNorm { b, l } => (None, Some(format!("{}.norm1", dense_layer(b, l)))),
        Tag::DenseBottleneck { b, l } => both(
            format!("{}.conv1", dense_layer(b, l)),
            format!("{}.norm2", dense_layer(b, l)),
        ),
        Tag::DenseConv { b, l } => (Some(format!("{}.conv2", dense_layer(b, l))), None),
        Tag::TransitionNorm { b } => (None, Some(format!("encoder.transition{}.norm", b + 1))),
        Tag::TransitionConv { b } => (Some(format!("encoder.transition{}.conv", b + 1)), None),
        Tag::FinalNorm => (None, Some("encoder.norm_final".into())),
        Tag::ResConv1 { s, b } => both(
            format!("{}.conv1", res_block(s, b)),
            format!("{}.bn1", res_block(s, b)),
        ),
        Tag::ResConv2 { s, b } => both(
            format!("{}.conv2", res_block(s, b)),
            format!("{}.bn2", res_block(s, b)),
        ),
        Tag::ResDown { s, b } => both(
            format!("{}.downsample.conv", res_block(s, b)),
            format!("{}.downsample.bn", res_block(s, b)),
        ),
        Tag::Fc => (Some("fc".into()), None),
        Tag::Head { branch, layer } => (Some(format!("head.{}.{layer}", branch.name())), None),
        _ => (None, None),
    }
}

/// The trained tensors `op` needs. `resnet` selects the ResNet stem names.
pub fn op_tensors(op: &Op, resnet: bool) -> OpTensors {
    let (module, bn) = modules(op.tag, resnet);
    let cout = usize::from(op.output.c);
    let cin = usize::from(op.in_channels());
    let mut t = OpTensors {
        weight: None,
        bias: None,
        bn: None,
    };
    match op.kind {
        OpKind::Conv {
            k,
            bn: has_bn,
            bias,
            broadcast,
            ..
        } => {
            if let Some(m) = module {
                let k = usize::from(k);
                t.weight = Some((
                    format!("{m}.weight"),
                    vec![cout, cin * usize::from(broadcast), k, k],
                ));
                if bias {
                    t.bias = Some((format!("{m}.bias"), vec![cout]));
                }
            }
            if has_bn {
                t.bn = bn.map(|b| (b, cout));
            }
        }
        OpKind::Affine { .. } => t.bn = bn.map(|b| (b, cin)),
        OpKind::FullyConnected { .. } => {
            if let Some(m) = module {
                t.weight = Some((format!("{m}.weight"), vec![cout, cin]));
                t.bias = Some((format!("{m}.bias"), vec![cout]));
            }
        }
        // No trained tensors.
        OpKind::Quantize
        | OpKind::MaxPool { .. }
        | OpKind::AvgPool { .. }
        | OpKind::Upsample2x
        | OpKind::Mean { .. }
        | OpKind::Sigmoid
        | OpKind::Mul
        | OpKind::Add { .. }
        | OpKind::GlobalAvgPool => {}
    }
    t
}

/// Every tensor name and shape a graph's ops need, in op order (BatchNorm
/// expanded to its four tensors), then the normalization statistics.
pub fn all_tensors<'a>(
    ops: impl IntoIterator<Item = &'a Op>,
    resnet: bool,
) -> Vec<(String, Vec<usize>)> {
    let mut out = Vec::new();
    for op in ops {
        let t = op_tensors(op, resnet);
        out.extend(t.weight);
        out.extend(t.bias);
        if let Some((bn, c)) = t.bn {
            for field in ["weight", "bias", "running_mean", "running_var"] {
                out.push((format!("{bn}.{field}"), vec![c]));
            }
        }
    }
    out.push((TRANSLATION_MEAN.into(), vec![3]));
    out.push((TRANSLATION_STD.into(), vec![3]));
    out
}

#[cfg(test)]
mod layer_name_tests {
    use super::*;
    use radarloc_core::model::PRESETS;

    /// One name per layer: every trained tensor of an op lives under the
    /// op's layer name (its conv/linear) or is the BatchNorm it names, and
    /// no two ops share a name.
    #[test]
    fn tensors_live_under_their_layer_name_and_names_are_unique() {
        for cfg in PRESETS {
            let g = crate::graph::host_graph(cfg);
            let resnet = is_resnet(cfg);
            let mut seen = std::collections::BTreeSet::new();
            for op in g.ops() {
                let name = layer_name(op.tag, resnet);
                assert!(seen.insert(name.clone()), "{}: {name} twice", cfg.name);
                let t = op_tensors(op, resnet);
                if let Some((w, _)) = &t.weight {
                    assert!(
                        w.starts_with(&format!("{name}.")),
                        "{}: {w} under {name}",
                        cfg.name
                    );
                } else if let Some((bn, _)) = &t.bn {
                    assert_eq!(bn, &name, "{}", cfg.name);
                }
            }
        }
    }
}
