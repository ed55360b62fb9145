//! The model commands: `inspect`, `init`, `pack`, `run-reference`,
//! `forward-float`, `golden`.

use std::path::PathBuf;

use radarloc_core::model::ModelConfig;
use radarloc_host::dataset::oxford::{RadarScan, RADAR};
use radarloc_host::frontend::model_input;
use radarloc_host::pose::denormalize;
use radarloc_host::reference::float::FloatModel;
use radarloc_host::reference::int::IntModel;
use radarloc_host::tools::blob::{read_blob, write_blob};
use radarloc_host::tools::inspect::{inspect, render};
use radarloc_host::tools::ptq::{calibration_report, pack, pack_trained, Packed};
use radarloc_host::tools::trained_ranges::TrainedRanges;
use radarloc_host::weights::names::{is_resnet, layer_name};
use radarloc_host::weights::Weights;

use crate::common::open_sequence;
use crate::common::{
    at, create_dir, find_preset, out, outln, progress, read, read_scans, scan_paths, write,
    AnyResult,
};

#[derive(clap::Args, Debug)]
pub struct Inspect {
    /// A preset (PAPER, MICRO, PAPER-UNET, …).
    #[arg(long, conflicts_with = "model")]
    preset: Option<String>,
    /// A packed model.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Print only the totals.
    #[arg(long)]
    summary: bool,
    /// Machine-readable JSON.
    #[arg(long)]
    json: bool,
    /// The lowered graph as JSON (ops, views, tensor names): what the
    /// PyTorch package builds the network from.
    #[arg(long, conflicts_with_all = ["json", "summary"])]
    graph: bool,
}

impl Inspect {
    pub fn run(self) -> AnyResult<()> {
        let cfg = match (&self.preset, &self.model) {
            (Some(p), _) => find_preset(p)?,
            (None, Some(m)) => read_blob(&read(m)?)?.cfg,
            (None, None) => return Err("give --preset NAME or --model FILE".into()),
        };
        if self.graph {
            let desc = radarloc_host::tools::graph_desc::describe(&cfg);
            outln!("{}", serde_json::to_string_pretty(&desc)?)?;
            return Ok(());
        }
        let i = inspect(&cfg);
        if self.json {
            outln!("{}", serde_json::to_string_pretty(&i)?)?;
        } else {
            out!("{}", render(&i, !self.summary))?;
        }
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub struct Init {
    /// Preset.
    #[arg(long)]
    preset: String,
    /// RNG seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output safetensors file.
    #[arg(long)]
    out: PathBuf,
}

impl Init {
    pub fn run(self) -> AnyResult<()> {
        let cfg = find_preset(&self.preset)?;
        let w = Weights::init(&cfg, self.seed);
        w.save(&self.out)?;
        outln!(
            "wrote {} tensors of {} (seed {}) to {}",
            w.names().count(),
            cfg.name,
            self.seed,
            self.out.display()
        )?;
        Ok(())
    }
}

/// The float model of `weights`, of the preset its `config` metadata
/// names (or `preset`).
pub fn float_model(weights: &std::path::Path, preset: Option<&str>) -> AnyResult<FloatModel> {
    let w = Weights::load(weights)?;
    let name = preset
        .map(str::to_string)
        .or_else(|| w.config.clone())
        .ok_or_else(|| {
            format!(
                "{}: no `config` metadata naming the preset",
                weights.display()
            )
        })?;
    Ok(FloatModel::new(find_preset(&name)?, w)?)
}

#[derive(clap::Args, Debug)]
pub struct Pack {
    /// Float weights (safetensors with the documented names).
    #[arg(long)]
    weights: PathBuf,
    /// Preset (default: the weights' `config` metadata).
    #[arg(long)]
    preset: Option<String>,
    /// Calibration scans: PNG files or sequence folders.
    #[arg(long, required_unless_present = "ranges", num_args = 1..)]
    calibrate: Vec<PathBuf>,
    /// Quantize with the activation ranges quantization-aware training
    /// learned (the trainer's `*.ranges.json` beside the weights) instead
    /// of calibrating: the int8 network is the one that was trained. No
    /// range equalization.
    #[arg(long, conflicts_with_all = ["calibrate", "no_equalize", "equalized_weights"])]
    ranges: Option<PathBuf>,
    /// Two-sided percentile of the activation ranges (100 = min/max).
    #[arg(long, default_value_t = 100.0)]
    percentile: f64,
    /// Quantize the weights as trained: no range equalization across the
    /// dense blocks' concatenations (`tools::equalize`).
    #[arg(long)]
    no_equalize: bool,
    /// Also write the float weights as quantized (after equalization; the
    /// same function as `--weights`): `quant-error`'s layer-by-layer reference.
    #[arg(long)]
    equalized_weights: Option<PathBuf>,
    /// Also write the calibrated activation ranges in the trained-ranges
    /// format: `pack --weights EQUALIZED --ranges FILE` (EQUALIZED from
    /// `--equalized-weights`, or the weights themselves with
    /// `--no-equalize`) makes the same blob again.
    #[arg(long, conflicts_with = "ranges")]
    write_ranges: Option<PathBuf>,
    /// Held-out sequence folders (with ground truth; the validation
    /// traversal, never a test one) to calibrate the fix noise the pose
    /// filter uses on, stored in the blob (`tracking::fix_noise`).
    #[arg(long, num_args = 1..)]
    fix_noise_data: Vec<PathBuf>,
    /// Output blob.
    #[arg(long)]
    out: PathBuf,
    /// Also write the calibration report here.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Sign the blob with this private key (PKCS#8 PEM, `radarloc keygen`):
    /// a version-4 blob, as `radarloc sign` makes it.
    #[arg(long, requires = "model_version")]
    sign_key: Option<PathBuf>,
    /// The model version to sign (with --sign-key).
    #[arg(long, requires = "sign_key")]
    model_version: Option<u32>,
}

impl Pack {
    pub fn run(self) -> AnyResult<()> {
        let model = float_model(&self.weights, self.preset.as_deref())?;
        let cfg = *model.config();
        let packed = match &self.ranges {
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(at(path))?;
                let trained =
                    TrainedRanges::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
                eprintln!(
                    "quantizing {} with the ranges trained in {} (percentile {})",
                    cfg.name,
                    path.display(),
                    trained.percentile
                );
                pack_trained(&model, &trained, RADAR)
                    .map_err(|e| format!("{}: {e}", path.display()))?
            }
            None => self.calibrated(&model)?,
        };
        let mut quant = packed.quant;
        if !self.fix_noise_data.is_empty() {
            let noise = calibrate_fix_noise(&write_blob(&quant)?, &self.fix_noise_data)?;
            eprintln!(
                "fix noise on {} held-out sequence(s): along {:.2} m, across {:.2} m, yaw {:.3}°",
                self.fix_noise_data.len(),
                noise.along_m,
                noise.across_m,
                noise.yaw_rad.to_degrees()
            );
            quant.fix_noise = [noise.along_m, noise.across_m, noise.yaw_rad];
        }
        let mut blob = write_blob(&quant)?;
        if let (Some(key), Some(version)) = (&self.sign_key, self.model_version) {
            let seed = radarloc_host::tools::signing::read_private_key(key)?;
            blob = radarloc_host::tools::signing::sign_blob(&blob, &seed, version)?;
            eprintln!("signed as model version {version} with {}", key.display());
        }
        write(&self.out, &blob)?;
        if let Some(path) = &self.equalized_weights {
            packed.float.weights().save(path).map_err(at(path))?;
        }
        if let Some(path) = &self.write_ranges {
            let ranges = TrainedRanges::of_calibrated(
                &cfg,
                packed.float.graph(),
                &packed.ranges,
                self.percentile,
            )
            .ok_or("a calibrated group saw no values: no range to write")?;
            write(path, ranges.to_text()?)?;
        }
        let text = calibration_report(&packed.float, &packed.ranges);
        match &self.report {
            Some(path) => write(path, &text)?,
            None => out!("{text}")?,
        }
        outln!(
            "wrote {} ({} bytes, fingerprint {:#018x})",
            self.out.display(),
            blob.len(),
            cfg.fingerprint()
        )?;
        Ok(())
    }
}

/// The network inputs of the scans at `paths` (the core's front end),
/// with a progress bar.
fn model_inputs(cfg: &ModelConfig, paths: &[PathBuf]) -> AnyResult<Vec<Vec<u8>>> {
    let bar = progress(paths.len());
    let mut images = Vec::with_capacity(paths.len());
    for path in paths {
        images.push(model_input(cfg, &RadarScan::read_png(path, RADAR)?)?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(images)
}

impl Pack {
    /// Calibrates on `--calibrate` (equalized unless `--no-equalize`).
    fn calibrated(&self, model: &FloatModel) -> AnyResult<Packed> {
        let cfg = *model.config();
        let paths = scan_paths(&self.calibrate)?;
        let images = model_inputs(&cfg, &paths)?;
        eprintln!(
            "calibrating {} on {} images (percentile {})",
            cfg.name,
            images.len(),
            self.percentile
        );
        let packed = pack(model, &images, self.percentile, !self.no_equalize, RADAR)?;
        for (group, n, k) in &packed.equalization.groups {
            eprintln!("equalized group {group}: {n} channels stretched, geometric mean ×{k:.2}");
        }
        Ok(packed)
    }
}

/// The int8 model of `blob` on every scan of `dirs`: its robust fix noise,
/// inflated by the factors the filter does best with there
/// (`tracking::fix_noise::tune`, wheel-gyro odometry).
fn calibrate_fix_noise(
    blob: &[u8],
    dirs: &[PathBuf],
) -> AnyResult<radarloc_core::filter::FixNoise> {
    use radarloc_host::tracking::fix_noise::{calibrate, tune, HeldOut};
    let mut loc = radarloc_host::localize::open(blob)?;
    let origin = radarloc_core::Model::open(blob)?
        .blob()
        .header
        .translation_mean;
    let mut held_out = Vec::new();
    for dir in dirs {
        let seq = open_sequence(dir)?;
        let bar = progress(seq.len());
        let r =
            radarloc_host::eval::eval_sequence(None, Some(&mut loc), [None, None], &seq, &|| {
                bar.inc(1)
            })?;
        bar.finish_and_clear();
        held_out.push(HeldOut {
            name: seq.name(),
            fixes: r.int8.unwrap_or_default(),
            timestamps: seq.scan_timestamps().collect(),
            odometry: seq.odometry().map(<[_]>::to_vec).unwrap_or_default(),
        });
    }
    let all: Vec<_> = held_out
        .iter()
        .flat_map(|h| h.fixes.iter().copied())
        .collect();
    let base = calibrate(&all).ok_or("fewer than 3 scans to calibrate the fix noise on")?;
    eprintln!(
        "per-scan fix σ: along {:.2} m, across {:.2} m, yaw {:.3}°",
        base.along_m,
        base.across_m,
        base.yaw_rad.to_degrees()
    );
    if held_out.iter().any(|h| h.odometry.is_empty()) {
        return Ok(base);
    }
    let (noise, [p, y]) = tune(
        &held_out,
        base,
        radarloc_host::tracking::odometry::OdometryNoise::WHEEL_GYRO,
        origin,
    )?;
    eprintln!("filter-tuned inflation: position ×{p}, yaw ×{y}");
    Ok(noise)
}

#[derive(clap::Args, Debug)]
pub struct RunReference {
    /// Packed model.
    #[arg(long)]
    model: PathBuf,
    /// One scan PNG.
    #[arg(long)]
    scan: PathBuf,
    /// Folder for the per-layer outputs and checksums.txt.
    #[arg(long)]
    dump: Option<PathBuf>,
}

impl RunReference {
    pub fn run(self) -> AnyResult<()> {
        let int = IntModel::new(read_blob(&read(&self.model)?)?);
        let cfg = int.model().cfg;
        let scan = RadarScan::read_png(&self.scan, RADAR)?;
        let image = model_input(&cfg, &scan)?;
        let dump = self.dump.as_deref();
        if let Some(dir) = dump {
            create_dir(dir)?;
        }
        let mut lines = String::new();
        let mut failure: Option<String> = None;
        let raw = int.forward_with(&image, &mut |index, op, out| {
            let name = layer_name(op.tag, is_resnet(&cfg));
            let bytes = out.to_bytes();
            lines.push_str(&format!(
                "{index:>4} {name:<34} {:>8} {:#010x}\n",
                bytes.len(),
                out.checksum()
            ));
            if let Some(dir) = dump {
                let path = dir.join(format!("{index:03}_{name}.bin"));
                if let Err(e) = std::fs::write(&path, &bytes) {
                    failure.get_or_insert_with(|| at(&path)(e));
                }
            }
        })?;
        if let Some(f) = failure {
            return Err(f.into());
        }
        let q = int.model();
        let p = denormalize(raw.p_norm, q.translation_mean, q.translation_std);
        if let Some(dir) = dump {
            write(&dir.join("checksums.txt"), &lines)?;
            outln!(
                "dumped {} layers to {}",
                int.graph().op_count(),
                dir.display()
            )?;
        } else {
            out!("{lines}")?;
        }
        outln!(
            "scan {}: p = {:?} m, log q = {:?}",
            scan.timestamp_us(),
            p,
            raw.log_q
        )?;
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub struct ForwardFloat {
    /// Float weights (.safetensors).
    #[arg(long)]
    weights: PathBuf,
    /// An `export-inputs` file.
    #[arg(long)]
    inputs: PathBuf,
    /// Only the first N images.
    #[arg(long)]
    limit: Option<usize>,
    /// Output file.
    #[arg(long)]
    out: PathBuf,
}

impl ForwardFloat {
    pub fn run(self) -> AnyResult<()> {
        let model = float_model(&self.weights, None)?;
        let images = radarloc_host::inputs::read_exported_images(&self.inputs)?;
        let n = self.limit.unwrap_or(images.len()).min(images.len());
        let mut res = Weights::default();
        let (mut p, mut q) = (Vec::with_capacity(3 * n), Vec::with_capacity(3 * n));
        for image in &images[..n] {
            let raw = model.forward(image)?;
            p.extend(raw.p_norm);
            q.extend(raw.log_q);
        }
        res.insert("p_norm", vec![n, 3], p);
        res.insert("log_q", vec![n, 3], q);
        res.save(&self.out)?;
        outln!("{}: {n} images", self.out.display())?;
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub struct Golden {
    /// Packed model (.rlm, MICRO or PAPER).
    #[arg(long)]
    model: PathBuf,
    /// Scan PNGs or sequence folders.
    #[arg(long, required = true, num_args = 1..)]
    scans: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
}

impl Golden {
    pub fn run(self) -> AnyResult<()> {
        let blob = read(&self.model)?;
        let golden = radarloc_host::tools::golden::make(&blob, &read_scans(&self.scans)?)?;
        golden.write(&self.out)?;
        outln!(
            "{} scans, {} ops each, rows cut after bin {} of {}: {}/scans.bin ({} bytes), {}/golden.bin (blob CRC {:08x})",
            golden.scans.len(),
            golden.scans.first().map_or(0, |s| s.layers.len()),
            golden.stored_bins,
            golden.geometry.range_bins,
            self.out.display(),
            golden.scans_bin().len(),
            self.out.display(),
            golden.blob_crc,
        )?;
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub struct QuantError {
    /// Float weights (.safetensors).
    #[arg(long)]
    weights: PathBuf,
    /// The packed int8 model of those weights (.rlm).
    #[arg(long)]
    model: PathBuf,
    /// Scan PNGs or sequence folders.
    #[arg(long, required = true, num_args = 1..)]
    scans: Vec<PathBuf>,
    /// Use every k-th scan only.
    #[arg(long, default_value_t = 1)]
    every: usize,
}

impl QuantError {
    pub fn run(self) -> AnyResult<()> {
        let float = float_model(&self.weights, None)?;
        let int = IntModel::new(read_blob(&read(&self.model)?)?);
        if int.model().cfg != *float.config() {
            return Err("the weights and the blob are different presets".into());
        }
        let cfg = *float.config();
        let paths: Vec<PathBuf> = scan_paths(&self.scans)?
            .into_iter()
            .step_by(self.every.max(1))
            .collect();
        let images = model_inputs(&cfg, &paths)?;
        let errors = radarloc_host::tools::quant_error::layer_errors(&float, &int, &images)?;
        outln!("{} images", images.len())?;
        out!("{}", radarloc_host::tools::quant_error::render(&errors))?;
        Ok(())
    }
}
