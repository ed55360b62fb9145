//! `train` (feature `train`): the burn trainer on Oxford-layout sequences.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use radarloc_host::train::{ablation_preset, EpochRecord, TrainConfig, TrainEvent, Trainer};

use crate::common::{find_preset, load_inputs, outln, AnyResult};

#[derive(clap::Args, Debug, Clone)]
pub struct Train {
    /// Dataset folder holding the sequence folders.
    #[arg(long)]
    data: PathBuf,
    /// Training sequences (folder names under --data).
    #[arg(long, required = true, num_args = 1..)]
    train: Vec<String>,
    /// Validation sequence (mean errors reported per epoch).
    #[arg(long)]
    val: Option<String>,
    /// Base preset (MICRO or PAPER).
    #[arg(long, default_value = "MICRO")]
    preset: String,
    /// Attention module (the paper's Table II ablation).
    #[arg(long, default_value = "unet++", value_parser = ["none", "unet", "unet++"])]
    attention: String,
    /// Encoder (Table II ablation).
    #[arg(long, default_value = "densenet", value_parser = ["densenet", "resnet"])]
    encoder: String,
    /// Train with L_gp only (no relative-pose term).
    #[arg(long)]
    no_geometric: bool,
    /// Epochs in all (a resumed run continues up to this).
    #[arg(long, default_value_t = 10)]
    epochs: usize,
    /// Samples per step (each of 4 consecutive scans).
    #[arg(long, default_value_t = 8)]
    batch: usize,
    /// Scans between consecutive scans of a sample.
    #[arg(long, default_value_t = 2)]
    skip: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 1e-4)]
    lr: f64,
    /// At most this many steps per epoch.
    #[arg(long)]
    max_steps: Option<usize>,
    /// Seed of the initial weights and the sampling.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Checkpoint folder (weights.safetensors, epoch-E.safetensors, state.json, …).
    #[arg(long)]
    out: PathBuf,
    /// Continue the run checkpointed in --out.
    #[arg(long)]
    resume: bool,
}

impl Train {
    pub fn run(self) -> AnyResult<()> {
        let a = self;
        let model = find_preset(&ablation_preset(&a.preset, &a.attention, &a.encoder)?)?;
        let load = |seq: &str| load_inputs(&a.data.join(seq), &model, seq.to_string());
        let train = a
            .train
            .iter()
            .map(|s| load(s))
            .collect::<AnyResult<Vec<_>>>()?;
        let val = a.val.as_deref().map(load).transpose()?;
        let cfg = TrainConfig {
            model,
            epochs: a.epochs,
            batch: a.batch,
            scans_per_sample: 4,
            skip: a.skip,
            learning_rate: a.lr,
            geometric: !a.no_geometric,
            seed: a.seed,
            max_steps: a.max_steps,
        };
        let mut t = if a.resume {
            Trainer::resume(cfg, &train, &a.out)?
        } else {
            Trainer::new(cfg, &train)?
        };
        outln!(
            "training {} on {} scans of {} sequences ({} epochs, batch {}×4, lr {})",
            model.name,
            train.iter().map(|d| d.images.len()).sum::<usize>(),
            train.len(),
            a.epochs,
            a.batch,
            a.lr
        )?;
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template(
                "epoch {prefix} [{bar:30}] {pos}/{len} {msg} {elapsed_precise} eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        let start = std::time::Instant::now();
        t.run(&train, val.as_ref(), &a.out, &mut |event| match event {
            TrainEvent::Step(r) => {
                bar.set_length(r.steps as u64);
                bar.set_position(r.step as u64);
                bar.set_prefix(r.epoch.to_string());
                bar.set_message(format!(
                    "loss {:.4} β {:.3} γ {:.3}",
                    r.loss, r.weights[0], r.weights[1]
                ));
            }
            // Printed as each epoch ends, above the bar, so a log file (where
            // the bar is hidden) shows the run's progress too.
            // (A write error here cannot stop the run; the checkpoint is the record.)
            TrainEvent::Epoch(e) => bar.suspend(|| {
                let _ = outln!("{}", epoch_line(e));
            }),
        })?;
        bar.finish_and_clear();
        outln!(
            "{:.0} s; weights in {}",
            start.elapsed().as_secs_f64(),
            a.out.join("weights.safetensors").display()
        )?;
        Ok(())
    }
}

/// One line per epoch: loss, β, γ, validation errors, time.
fn epoch_line(e: &EpochRecord) -> String {
    let val = match (e.val_translation_m, e.val_rotation_deg) {
        (Some(t), Some(r)) => format!("val {t:.2} m / {r:.2}°"),
        _ => "no validation".to_string(),
    };
    format!(
        "epoch {:>3}: loss {:.4}, β {:.3}, γ {:.3}, {val}, {:.0} s",
        e.epoch, e.loss, e.weights[0], e.weights[1], e.seconds
    )
}
