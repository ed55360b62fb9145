//! Training-export conformance (burn ≡ the float reference on exported
//! weights), a smoke run whose loss falls, and resuming from a checkpoint.

use std::path::PathBuf;

use burn::prelude::*;
use radarloc_core::model::{preset, ModelConfig, MICRO};

use super::data::{load_sequence, SequenceData};
use super::net::BurnNet;
use super::trainer::{TrainConfig, TrainEvent, Trainer};
use crate::reference::float::FloatModel;
use crate::weights::Weights;

/// The first fixture traversal, loaded from a temporary copy (loading
/// writes a cache beside the sequence; the fixtures stay untouched).
fn fixture(cfg: &ModelConfig) -> SequenceData {
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures/sim/2019-01-10-13-30-44");
    let tmp = tempfile::tempdir().unwrap();
    copy_dir(&src, tmp.path());
    load_sequence(tmp.path(), cfg, &|| {}).unwrap()
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap();
        if name.to_string_lossy().starts_with('.') {
            continue;
        }
        if p.is_dir() {
            copy_dir(&p, &to.join(name));
        } else {
            std::fs::copy(&p, to.join(name)).unwrap();
        }
    }
}

#[test]
fn burn_forward_equals_the_float_reference_on_exported_weights() {
    for name in ["MICRO", "MICRO-UNET", "MICRO-NOATT", "MICRO-RESNET"] {
        let cfg = preset(name).unwrap();
        let weights = Weights::init(&cfg, 3);
        let device = Device::flex();
        let net = BurnNet::from_weights(cfg, &weights, &device).unwrap();
        assert_eq!(net.to_weights().names().count(), weights.names().count());
        for n in weights.names() {
            assert_eq!(
                net.to_weights().get(n),
                weights.get(n),
                "{name}: {n} round trip"
            );
        }
        let data = fixture(&cfg);
        let w = usize::from(cfg.input.width);
        let pixels: Vec<f32> = data
            .images
            .iter()
            .flatten()
            .map(|&v| f32::from(v) / 255.0)
            .collect();
        let images = Tensor::from_data(
            TensorData::new(pixels, [data.images.len(), 1, w, w]),
            &device,
        );
        let (p, q) = net.forward(images);
        let (p, q) = (
            p.into_data().try_to_vec::<f32>().unwrap(),
            q.into_data().try_to_vec::<f32>().unwrap(),
        );
        let float = FloatModel::new(cfg, net.to_weights()).unwrap();
        let mut worst = 0.0f32;
        for (i, image) in data.images.iter().enumerate() {
            let r = float.forward(image).unwrap();
            for k in 0..3 {
                worst = worst
                    .max((p[i * 3 + k] - r.p_norm[k]).abs())
                    .max((q[i * 3 + k] - r.log_q[k]).abs());
            }
        }
        println!("{name}: burn vs float reference, max |diff| {worst:e}");
        assert!(worst < 1e-4, "{name}: {worst}");
    }
}

fn smoke_config() -> TrainConfig {
    TrainConfig {
        model: MICRO,
        epochs: 1,
        batch: 1,
        scans_per_sample: 4,
        skip: 1,
        learning_rate: 1e-3,
        geometric: true,
        seed: 1,
        max_steps: None,
    }
}

#[test]
fn a_smoke_run_reduces_the_loss_and_resumes_exactly() {
    let data = vec![fixture(&MICRO)];
    let cfg = smoke_config();
    let mut t = Trainer::new(cfg.clone(), &data).unwrap();
    let batch = [(0usize, 0usize)];
    let losses: Vec<f32> = (0..12).map(|_| t.step(&data, &batch).unwrap()).collect();
    println!("smoke losses: {losses:?}");
    assert!(losses.iter().all(|l| l.is_finite()));
    assert!(
        losses[11] < losses[0] - 0.1,
        "loss did not fall: {losses:?}"
    );
    // A finished epoch without validation, then checkpoint, resume, and take
    // the same next step on both.
    let dir = tempfile::tempdir().unwrap();
    let (mut steps, mut epochs, before) = (0, Vec::new(), t.state().step);
    t.run(&data, None, dir.path(), &mut |e| match e {
        TrainEvent::Step(_) => steps += 1,
        TrainEvent::Epoch(r) => epochs.push(*r),
    })
    .unwrap();
    assert_eq!(t.state().history.len(), 1);
    // The epoch is reported once, after its steps, as it was recorded.
    assert!(steps > 0);
    assert_eq!(t.state().step - before, steps);
    assert_eq!(epochs, t.state().history);
    t.checkpoint(dir.path()).unwrap();
    let mut r = Trainer::resume(cfg, &data, dir.path()).unwrap();
    assert_eq!(r.state().step, t.state().step);
    assert_eq!(r.state().history, t.state().history);
    let (a, b) = (
        t.step(&data, &batch).unwrap(),
        r.step(&data, &batch).unwrap(),
    );
    assert!((a - b).abs() < 1e-5, "resumed step {b}, original {a}");
    assert!(dir.path().join("weights.safetensors").is_file());
    let exported = Weights::load(&dir.path().join("weights.safetensors")).unwrap();
    FloatModel::new(MICRO, exported).unwrap();
}
