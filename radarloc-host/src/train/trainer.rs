//! The training loop: samples of N consecutive scans, Adam, checkpoints
//! every epoch (resumable), a validation sequence's mean errors per epoch.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use radarloc_core::model::ModelConfig;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::data::SequenceData;
use super::loss::{total_loss, LossWeights};
use super::net::{export, forward, BurnNet, NetParams};
use crate::error::ModelError;
use crate::graph::HostGraph;
use crate::pose::{exp_quaternion, rotation_error_deg, Target};
use crate::reference::float::FloatModel;
use crate::weights::Weights;

/// Everything the optimizer updates.
#[derive(Module, Debug)]
pub struct TrainModule {
    /// The network.
    pub net: NetParams,
    /// β, γ of the loss.
    pub loss: LossWeights,
}

/// How to train.
#[derive(Clone, Debug)]
pub struct TrainConfig {
    /// The network.
    pub model: ModelConfig,
    /// Epochs to run (in all, counting resumed ones).
    pub epochs: usize,
    /// Samples per step (each of `scans_per_sample` scans).
    pub batch: usize,
    /// Scans per sample (the paper's N = 4).
    pub scans_per_sample: usize,
    /// Scans between consecutive scans of a sample.
    pub skip: usize,
    /// Adam learning rate (the paper's 1e-4).
    pub learning_rate: f64,
    /// L_gp + L_rp (true) or L_gp only.
    pub geometric: bool,
    /// Seed of the initial weights and the sampling.
    pub seed: u64,
    /// Steps per epoch at most (`None`: every sample once).
    pub max_steps: Option<usize>,
}

/// Persisted with every checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TrainState {
    /// Preset name.
    pub preset: String,
    /// Epochs completed.
    pub epoch: usize,
    /// Steps taken.
    pub step: usize,
    /// Translation normalization.
    pub mean: [f32; 3],
    /// Translation normalization.
    pub std: [f32; 3],
    /// Per epoch: mean loss, β, γ, validation mean errors (m, °).
    pub history: Vec<EpochRecord>,
}

/// One epoch's figures.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct EpochRecord {
    /// Epoch (1-based).
    pub epoch: usize,
    /// Mean training loss.
    pub loss: f32,
    /// β, γ, β_rel, γ_rel at the end of the epoch.
    pub weights: [f32; 4],
    /// Validation mean translation error, m (none without a validation sequence).
    pub val_translation_m: Option<f64>,
    /// Validation mean rotation error, degrees.
    pub val_rotation_deg: Option<f64>,
    /// Seconds.
    pub seconds: f64,
}

/// What a step reports.
#[derive(Clone, Copy, Debug)]
pub struct StepReport {
    /// Epoch (1-based).
    pub epoch: usize,
    /// Step within the epoch.
    pub step: usize,
    /// Steps in the epoch.
    pub steps: usize,
    /// Loss.
    pub loss: f32,
    /// β, γ, β_rel, γ_rel.
    pub weights: [f32; 4],
}

/// What [`Trainer::run`] reports as it goes.
#[derive(Clone, Copy, Debug)]
pub enum TrainEvent<'a> {
    /// An optimizer step was taken.
    Step(StepReport),
    /// An epoch ended (validated and checkpointed).
    Epoch(&'a EpochRecord),
}

/// A training run.
pub struct Trainer {
    cfg: TrainConfig,
    graph: Box<HostGraph>,
    module: Option<TrainModule>,
    optim: ModuleOptimizer,
    device: Device,
    state: TrainState,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("state", &self.state)
            .finish_non_exhaustive()
    }
}

fn err(m: impl std::fmt::Display) -> ModelError {
    ModelError::Config {
        name: "train".into(),
        message: m.to_string(),
    }
}

impl Trainer {
    /// A fresh run: seeded He initialization, normalization from `train`.
    pub fn new(cfg: TrainConfig, train: &[SequenceData]) -> Result<Self, ModelError> {
        let targets: Vec<Target> = train
            .iter()
            .flat_map(|s| s.targets.iter().copied())
            .collect();
        let (mean, std) = crate::pose::normalization(&targets);
        let mut w = Weights::init(&cfg.model, cfg.seed);
        w.insert(
            crate::weights::names::TRANSLATION_MEAN,
            vec![3],
            mean.to_vec(),
        );
        w.insert(
            crate::weights::names::TRANSLATION_STD,
            vec![3],
            std.to_vec(),
        );
        let device = Device::flex().autodiff();
        let BurnNet { graph, params, .. } = BurnNet::from_weights(cfg.model, &w, &device)?;
        let state = TrainState {
            preset: cfg.model.name.into(),
            epoch: 0,
            step: 0,
            mean,
            std,
            history: Vec::new(),
        };
        let module = TrainModule {
            net: params,
            loss: LossWeights::new(&device),
        };
        Ok(Self {
            cfg,
            graph,
            module: Some(module),
            optim: AdamConfig::new().init(),
            device,
            state,
        })
    }

    /// Continues the run checkpointed in `dir`.
    pub fn resume(
        cfg: TrainConfig,
        train: &[SequenceData],
        dir: &Path,
    ) -> Result<Self, ModelError> {
        let state: TrainState =
            serde_json::from_slice(&std::fs::read(dir.join("state.json")).map_err(err)?)
                .map_err(err)?;
        if state.preset != cfg.model.name {
            return Err(err(format!(
                "checkpoint is {}, not {}",
                state.preset, cfg.model.name
            )));
        }
        let mut t = Self::new(cfg, train)?;
        let module = t.module.take().ok_or_else(|| err("no module"))?;
        let module = module
            .try_load_file(dir.join("checkpoint.bpk"))
            .map_err(err)?;
        let optim = AdamConfig::new().init();
        let bytes = std::fs::read(dir.join("optimizer.bpk")).map_err(err)?;
        t.optim = optim
            .from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))
            .map_err(err)?;
        t.module = Some(module);
        t.state = state;
        Ok(t)
    }

    /// The state (epochs done, history).
    pub fn state(&self) -> &TrainState {
        &self.state
    }

    /// The current float weights under their documented names.
    pub fn weights(&self) -> Weights {
        let Some(m) = &self.module else {
            return Weights::default();
        };
        export(
            &self.cfg.model,
            &self.graph,
            &m.net,
            (self.state.mean, self.state.std),
        )
    }

    /// The training samples: (sequence, first scan) with room for a whole sample.
    fn samples(&self, data: &[SequenceData]) -> Vec<(usize, usize)> {
        let span = (self.cfg.scans_per_sample - 1) * self.cfg.skip.max(1);
        data.iter()
            .enumerate()
            .flat_map(|(s, d)| (0..d.images.len().saturating_sub(span)).map(move |i| (s, i)))
            .collect()
    }

    /// One optimizer step on `batch`; the loss.
    pub fn step(
        &mut self,
        data: &[SequenceData],
        batch: &[(usize, usize)],
    ) -> Result<f32, ModelError> {
        let n = self.cfg.scans_per_sample;
        let skip = self.cfg.skip.max(1);
        let w = usize::from(self.cfg.model.input.width);
        let (mut pixels, mut p, mut q) = (Vec::new(), Vec::new(), Vec::new());
        for &(s, i) in batch {
            for k in 0..n {
                let j = i + k * skip;
                pixels.extend(data[s].images[j].iter().map(|&v| f32::from(v) / 255.0));
                let t = data[s].targets[j];
                for a in 0..3 {
                    p.push(
                        ((t.p[a] - f64::from(self.state.mean[a])) / f64::from(self.state.std[a]))
                            as f32,
                    );
                    q.push(t.log_q[a] as f32);
                }
            }
        }
        let rows = batch.len() * n;
        let images = Tensor::from_data(TensorData::new(pixels, [rows, 1, w, w]), &self.device);
        let p = Tensor::from_data(TensorData::new(p, [rows, 3]), &self.device);
        let q = Tensor::from_data(TensorData::new(q, [rows, 3]), &self.device);
        let module = self.module.take().ok_or_else(|| err("no module"))?;
        let (p_hat, q_hat) = forward(&self.graph, &module.net, images);
        let loss = total_loss(&module.loss, p_hat, q_hat, p, q, n, self.cfg.geometric);
        let value = loss.clone().into_scalar::<f32>();
        let grads = GradientsParams::from_grads(loss.backward(), &module);
        self.module = Some(self.optim.step(self.cfg.learning_rate, module, grads));
        self.state.step += 1;
        Ok(value)
    }

    /// β, γ, β_rel, γ_rel.
    pub fn loss_weights(&self) -> [f32; 4] {
        self.module.as_ref().map_or([0.0; 4], |m| m.loss.values())
    }

    /// Runs the remaining epochs, checkpointing into `out` after each and
    /// validating on `val` (if any).
    pub fn run(
        &mut self,
        train: &[SequenceData],
        val: Option<&SequenceData>,
        out: &Path,
        on_event: &mut dyn FnMut(TrainEvent<'_>),
    ) -> Result<(), ModelError> {
        std::fs::create_dir_all(out).map_err(err)?;
        let mut samples = self.samples(train);
        if samples.is_empty() {
            return Err(err(
                "no training sample: sequences are shorter than one sample",
            ));
        }
        while self.state.epoch < self.cfg.epochs {
            let start = std::time::Instant::now();
            let epoch = self.state.epoch + 1;
            let mut rng = ChaCha8Rng::seed_from_u64(self.cfg.seed ^ (epoch as u64) << 32);
            samples.shuffle(&mut rng);
            let batches: Vec<&[(usize, usize)]> = samples.chunks(self.cfg.batch.max(1)).collect();
            let steps = self
                .cfg
                .max_steps
                .map_or(batches.len(), |m| m.min(batches.len()));
            let mut total = 0.0;
            for (k, batch) in batches.iter().take(steps).enumerate() {
                let loss = self.step(train, batch)?;
                total += loss;
                on_event(TrainEvent::Step(StepReport {
                    epoch,
                    step: k + 1,
                    steps,
                    loss,
                    weights: self.loss_weights(),
                }));
            }
            let (val_t, val_r) = match val {
                Some(v) => {
                    let (t, r) = evaluate(&self.weights(), &self.cfg.model, v)?;
                    (Some(t), Some(r))
                }
                None => (None, None),
            };
            self.state.epoch = epoch;
            self.state.history.push(EpochRecord {
                epoch,
                loss: total / steps.max(1) as f32,
                weights: self.loss_weights(),
                val_translation_m: val_t,
                val_rotation_deg: val_r,
                seconds: start.elapsed().as_secs_f64(),
            });
            self.checkpoint(out)?;
            if let Some(record) = self.state.history.last() {
                on_event(TrainEvent::Epoch(record));
            }
        }
        Ok(())
    }

    /// Writes `weights.safetensors`, `epoch-E.safetensors`, the burn module,
    /// the optimizer state and `state.json` into `out`.
    pub fn checkpoint(&self, out: &Path) -> Result<(), ModelError> {
        let w = self.weights();
        w.save(&out.join("weights.safetensors"))?;
        w.save(&out.join(format!("epoch-{}.safetensors", self.state.epoch)))?;
        if let Some(m) = &self.module {
            m.clone()
                .save_file(out.join("checkpoint.bpk"))
                .map_err(err)?;
        }
        let bytes = self.optim.into_bytes().map_err(err)?;
        std::fs::write(out.join("optimizer.bpk"), &*bytes).map_err(err)?;
        let json = serde_json::to_string_pretty(&self.state).map_err(err)?;
        std::fs::write(out.join("state.json"), json).map_err(err)
    }
}

/// Mean translation (m) and rotation (°) errors of `weights` on `seq`, with
/// the float reference.
pub fn evaluate(
    weights: &Weights,
    cfg: &ModelConfig,
    seq: &SequenceData,
) -> Result<(f64, f64), ModelError> {
    let (mean, std) = weights.normalization();
    let model = FloatModel::new(*cfg, weights.clone())?;
    let (mut et, mut er) = (0.0, 0.0);
    for (image, t) in seq.images.iter().zip(&seq.targets) {
        let out = model.forward(image)?;
        let p: [f64; 3] = core::array::from_fn(|i| f64::from(out.p_norm[i] * std[i] + mean[i]));
        et += ((p[0] - t.p[0]).powi(2) + (p[1] - t.p[1]).powi(2) + (p[2] - t.p[2]).powi(2)).sqrt();
        er += rotation_error_deg(
            exp_quaternion(out.log_q.map(f64::from)),
            exp_quaternion(t.log_q),
        );
    }
    let n = seq.images.len().max(1) as f64;
    Ok((et / n, er / n))
}

/// Where a run keeps its checkpoints by default.
pub fn default_out(preset: &str) -> PathBuf {
    PathBuf::from(format!("out/train-{}", preset.to_lowercase()))
}
