//! `radarloc`: the command-line tool of RadarLoc for embedded targets.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use radarloc_core::model::{preset, ModelConfig};
use radarloc_core::{CartesianGrid, ScanGeometry};
use radarloc_host::cartesian::Sampling;
use radarloc_host::eval::{ScanResult, Summary};
use radarloc_host::frontend::model_input;
use radarloc_host::frontend::{compare_with_reference, convert, lut_for, Agreement, ImageSummary};
use radarloc_host::nn::blob::{read_blob, write_blob};
use radarloc_host::nn::float_ref::FloatModel;
use radarloc_host::nn::inspect::{inspect, render, tag_name};
use radarloc_host::nn::int_ref::IntModel;
use radarloc_host::nn::ptq::{buffer_quantization, calibrate, quantize};
use radarloc_host::nn::weights::Weights;
use radarloc_host::oxford::{write_grey_png, RadarScan, Sequence};
use radarloc_host::pose::Target;

#[derive(Parser, Debug)]
#[command(
    name = "radarloc",
    version,
    about = "RadarLoc for embedded targets: host tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Convert polar scans (PNG files or sequence folders) to Cartesian PNGs
    /// through the no_std core, and print a summary of each.
    Convert {
        /// Scan PNGs or sequence folders (with radar.timestamps).
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output folder; images are written as <timestamp>.png.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        grid: GridArgs,
        /// Display gain of the written PNGs: pixel = clip(rint(gain·value))
        /// (the shared reference picture uses 2; 0.001 to 10⁶). The summary is of the raw image.
        #[arg(long, default_value_t = 1.0, value_parser = parse_gain)]
        gain: f64,
    },
    /// Put grey PNGs side by side (same height) into one picture.
    Montage {
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
        /// Input PNGs, left to right.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
    },
    /// Compare the core's images with the f64 reference, pixel by pixel.
    CompareReference {
        /// Scan PNGs or sequence folders.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        #[command(flatten)]
        grid: GridArgs,
        /// How the reference samples: as the SDK's OpenCV remap, or exactly.
        #[arg(long, value_enum, default_value_t = SamplingArg::Opencv)]
        sampling: SamplingArg,
        /// Compare with the dataset SDK's own output for the (one) scan
        /// instead: `radar_polar_to_cartesian`'s result as W × W
        /// little-endian float32.
        #[arg(long, conflicts_with = "sampling")]
        sdk: Option<PathBuf>,
    },
    /// Print the lookup-table size of a grid.
    Lut {
        #[command(flatten)]
        grid: GridArgs,
    },
    /// Per-layer MACs, parameters, activation/flash bytes and totals of a
    /// preset or a blob's configuration.
    Inspect {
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
    },
    /// Seeded random float weights (He init, non-trivial BatchNorm statistics).
    Init {
        /// Preset.
        #[arg(long)]
        preset: String,
        /// RNG seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output safetensors file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Post-training quantization and packing into an .rlm blob.
    Pack {
        /// Float weights (safetensors with the documented names).
        #[arg(long)]
        weights: PathBuf,
        /// Preset (default: the weights' `config` metadata).
        #[arg(long)]
        preset: Option<String>,
        /// Calibration scans: PNG files or sequence folders.
        #[arg(long, required = true, num_args = 1..)]
        calibrate: Vec<PathBuf>,
        /// Two-sided percentile of the activation ranges (100 = min/max).
        #[arg(long, default_value_t = 100.0)]
        percentile: f64,
        /// Output blob.
        #[arg(long)]
        out: PathBuf,
        /// Also write the calibration report here.
        #[arg(long)]
        report: Option<PathBuf>,
    },
    /// Run a blob through the integer reference, dumping every layer.
    RunReference {
        /// Packed model.
        #[arg(long)]
        model: PathBuf,
        /// One scan PNG.
        #[arg(long)]
        scan: PathBuf,
        /// Folder for the per-layer outputs and checksums.txt.
        #[arg(long)]
        dump: Option<PathBuf>,
    },
    /// Run the f32 reference on exported inputs (`export-inputs`); writes the
    /// raw outputs `p_norm`, `log_q` (f32 [N, 3]) as safetensors.
    ForwardFloat {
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
    },
    /// Localize scans with a packed model through the no_std core: poses,
    /// ground truth where the sequence has it, and time per stage.
    Localize {
        /// Packed model (.rlm).
        #[arg(long)]
        model: PathBuf,
        /// Scan PNGs or sequence folders.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
    },
    /// Golden vectors for on-target conformance: the scans cut to the bins the
    /// model reads (`scans.bin`) and every layer's CRC-32 plus the pose bits
    /// (`golden.bin`), checked core ≡ integer reference first.
    Golden {
        /// Packed model (.rlm, MICRO or PAPER).
        #[arg(long)]
        model: PathBuf,
        /// Scan PNGs or sequence folders.
        #[arg(long, required = true, num_args = 1..)]
        scans: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Simulate an Oxford-layout dataset: a procedural town, traversals of
    /// its closed route, a Navtech CTS350-X model (deterministic from the seed).
    Simulate {
        /// Output folder (one sequence folder per traversal, world.json, map.png).
        #[arg(long)]
        out: PathBuf,
        /// Seed of the town and the traversals.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Route length, km (at least).
        #[arg(long, default_value_t = 2.0)]
        route_km: f64,
        /// Traversals (the first half, rounded up, are training traversals).
        #[arg(long, default_value_t = 10)]
        traversals: usize,
        /// Validation traversals, appended after the others (the default
        /// dataset's traversals stay the same).
        #[arg(long, default_value_t = 0)]
        validation: usize,
        /// Further training traversals, appended after the validation ones.
        #[arg(long, default_value_t = 0)]
        extra_train: usize,
        /// Scans per traversal (default: one full loop of the route).
        #[arg(long)]
        scans: Option<usize>,
        /// Write only these traversals (by name; default: all).
        #[arg(long, num_args = 1..)]
        only: Vec<String>,
        /// Worker threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
    },
    /// Train a preset on Oxford-layout sequences (burn, flex CPU backend;
    /// build with `--features train`).
    #[cfg(feature = "train")]
    Train(TrainArgs),
    /// Localization errors per sequence (the paper's table) for the float
    /// weights and/or the int8 blob, with error CDFs and trajectory plots.
    Eval {
        /// Packed int8 model (.rlm), run through the no_std core.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Float weights (.safetensors), run through the f32 reference.
        #[arg(long)]
        weights: Option<PathBuf>,
        /// Dataset folder.
        #[arg(long)]
        data: PathBuf,
        /// Sequences (folder names under --data).
        #[arg(long, required = true, num_args = 1..)]
        seqs: Vec<String>,
        /// Evaluate every k-th scan only.
        #[arg(long, default_value_t = 1)]
        every: usize,
        /// Folder for the plots and results.json.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also the raw-pixel nearest-neighbour baseline, with these
        /// (training) sequences under --data as its database.
        #[arg(long, num_args = 1..)]
        baseline_db: Vec<String>,
    },
    /// Write each sequence's network inputs (the core's front end) and pose
    /// targets as `<OUT>/<sequence>.safetensors`, for the PyTorch trainer.
    ExportInputs {
        /// Dataset folder.
        #[arg(long)]
        data: PathBuf,
        /// Sequence folder names under it.
        #[arg(long, required = true, num_args = 1..)]
        seqs: Vec<String>,
        /// Preset whose input grid to use.
        #[arg(long, default_value = "MICRO")]
        preset: String,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Statistics of raw scans beside the real Oxford figures.
    ScanStats {
        /// Scan PNGs or sequence folders.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
    },
}

#[cfg(feature = "train")]
#[derive(clap::Args, Debug, Clone)]
struct TrainArgs {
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

#[derive(clap::Args, Debug, Clone, Copy)]
struct GridArgs {
    /// Cartesian width in pixels (1 to 512).
    #[arg(long, default_value_t = 256,
          value_parser = clap::value_parser!(u16).range(1..=i64::from(radarloc_core::MAX_GRID_WIDTH)))]
    width: u16,
    /// Metres per pixel (0.001 to 1000).
    #[arg(long, default_value_t = 0.5, value_parser = parse_resolution)]
    resolution: f64,
    /// Interpolate across the azimuth wrap (last row ↔ first row).
    #[arg(long)]
    crossover: bool,
}

/// A finite number in `lo..=hi`, or a message naming the range.
fn parse_in_range(s: &str, lo: f64, hi: f64) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|e| format!("{s:?} is not a number: {e}"))?;
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{s} is outside {lo}..={hi}"))
    }
}

fn parse_resolution(s: &str) -> Result<f64, String> {
    parse_in_range(s, 1e-3, 1e3)
}

fn parse_gain(s: &str) -> Result<f64, String> {
    parse_in_range(s, 1e-3, 1e6)
}

impl GridArgs {
    fn grid(&self) -> CartesianGrid {
        CartesianGrid::new(self.width, self.resolution)
    }
}

#[derive(ValueEnum, Debug, Clone, Copy)]
enum SamplingArg {
    Opencv,
    Exact,
}

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

/// `println!` that returns the write error instead of panicking: a closed
/// pipe (`radarloc … | head -1`) or a full disk is the command's error, not
/// a crash.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

/// `print!` that returns the write error (see [`outln`]).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)
    }};
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Convert {
            inputs,
            out,
            grid,
            gain,
        } => cmd_convert(&inputs, &out, grid, gain),
        Command::Montage { out, inputs } => cmd_montage(&out, &inputs),
        Command::CompareReference {
            inputs,
            grid,
            sampling: _,
            sdk: Some(sdk),
        } => cmd_compare_sdk(&inputs, grid, &sdk),
        Command::CompareReference {
            inputs,
            grid,
            sampling,
            sdk: None,
        } => cmd_compare(&inputs, grid, sampling),
        Command::Lut { grid } => cmd_lut(grid),
        Command::Inspect {
            preset,
            model,
            summary,
            json,
            graph,
        } => cmd_inspect(preset.as_deref(), model.as_deref(), summary, json, graph),
        Command::Init { preset, seed, out } => cmd_init(&preset, seed, &out),
        Command::Pack {
            weights,
            preset,
            calibrate,
            percentile,
            out,
            report,
        } => cmd_pack(
            &weights,
            preset.as_deref(),
            &calibrate,
            percentile,
            &out,
            report.as_deref(),
        ),
        Command::RunReference { model, scan, dump } => {
            cmd_run_reference(&model, &scan, dump.as_deref())
        }
        Command::ForwardFloat {
            weights,
            inputs,
            limit,
            out,
        } => cmd_forward_float(&weights, &inputs, limit, &out),
        Command::Localize { model, inputs } => cmd_localize(&model, &inputs),
        Command::Golden { model, scans, out } => cmd_golden(&model, &scans, &out),
        Command::Simulate {
            out,
            seed,
            route_km,
            traversals,
            validation,
            extra_train,
            scans,
            only,
            threads,
        } => cmd_simulate(
            &radarloc_host::sim::SimConfig {
                seed,
                route_km,
                traversals,
                validation,
                extra_train,
                scans,
                only,
            },
            &out,
            threads,
        ),
        Command::ScanStats { inputs } => cmd_scan_stats(&inputs),
        Command::ExportInputs {
            data,
            seqs,
            preset,
            out,
        } => cmd_export_inputs(&data, &seqs, &preset, &out),
        Command::Eval {
            model,
            weights,
            data,
            seqs,
            every,
            out,
            baseline_db,
        } => cmd_eval(
            model.as_deref(),
            weights.as_deref(),
            &data,
            &seqs,
            every,
            out.as_deref(),
            &baseline_db,
        ),
        #[cfg(feature = "train")]
        Command::Train(args) => cmd_train(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader went away (`| head`): stop quietly, as a tool killed by
        // SIGPIPE would (status 128 + 13).
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::from(141)
        }
        Err(e) => {
            eprintln!("radarloc: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Every scan named by `inputs`: PNG files as they are, sequence folders in time order.
fn scan_paths(inputs: &[PathBuf]) -> AnyResult<Vec<PathBuf>> {
    Ok(scans_with_sequences(inputs)?
        .into_iter()
        .map(|(path, _)| path)
        .collect())
}

fn progress(len: usize) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{bar:30}] {pos}/{len} scans {elapsed_precise} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}

fn cmd_convert(inputs: &[PathBuf], out: &Path, args: GridArgs, gain: f64) -> AnyResult<()> {
    let grid = args.grid();
    let lut = lut_for(ScanGeometry::CTS350X, grid)?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let paths = scan_paths(inputs)?;
    let bar = progress(paths.len());
    bar.suspend(|| {
        outln!(
            "grid {} px × {} m, crossover {}, lookup table {} entries = {} bytes",
            grid.width,
            grid.resolution_m,
            args.crossover,
            lut.len(),
            lut.bytes()
        )
    })?;
    bar.suspend(|| {
        outln!(
            "{:<18} {:>8} {:>4} {:>4} {:>8} {:>10}  rows",
            "timestamp",
            "mean",
            "p99",
            "max",
            "nonzero",
            "time"
        )
    })?;
    for path in &paths {
        let scan = RadarScan::read_png(path, ScanGeometry::CTS350X)?;
        let c = convert(&lut, &scan, args.crossover)?;
        let s = ImageSummary::of(&c.image);
        let ts = scan.timestamp_us();
        let shown: Vec<u8> = c
            .image
            .iter()
            .map(|&v| (gain * f64::from(v)).round().clamp(0.0, 255.0) as u8)
            .collect();
        write_grey_png(
            &out.join(format!("{ts}.png")),
            &shown,
            u32::from(grid.width),
            u32::from(grid.width),
        )?;
        let rows = if c.report.is_nominal() {
            "nominal".to_string()
        } else {
            format!(
                "{} off-encoder, {} invalid, {} out of time order",
                c.report.encoder_mismatch.len(),
                c.report.invalid.len(),
                c.report.time_regression.len()
            )
        };
        bar.suspend(|| {
            outln!(
                "{ts:<18} {:>8.2} {:>4} {:>4} {:>7.1}% {:>8.2}ms  {rows}",
                s.mean,
                s.p99,
                s.max,
                100.0 * s.nonzero_share,
                c.elapsed.as_secs_f64() * 1e3
            )
        })?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    outln!(
        "wrote {} Cartesian images to {}",
        paths.len(),
        out.display()
    )?;
    Ok(())
}

fn cmd_compare(inputs: &[PathBuf], args: GridArgs, sampling: SamplingArg) -> AnyResult<()> {
    let sampling = match sampling {
        SamplingArg::Opencv => Sampling::OpenCv,
        SamplingArg::Exact => Sampling::Exact,
    };
    let mut total: Option<Agreement> = None;
    for path in scan_paths(inputs)? {
        let scan = RadarScan::read_png(&path, ScanGeometry::CTS350X)?;
        let a = compare_with_reference(&scan, args.grid(), args.crossover, sampling)?;
        total = Some(total.map_or(a, |t| t.merge(a)));
    }
    let t = total.ok_or("no scans")?;
    outln!(
        "W={} r={} crossover={} sampling={:?}: {} px, {:.4}% identical, max |diff| {} LSB",
        args.width,
        args.resolution,
        args.crossover,
        sampling,
        t.pixels,
        100.0 * t.identical_share(),
        t.max_abs_diff
    )?;
    Ok(())
}

fn cmd_compare_sdk(inputs: &[PathBuf], args: GridArgs, sdk: &Path) -> AnyResult<()> {
    let paths = scan_paths(inputs)?;
    let [path] = paths.as_slice() else {
        return Err(format!("--sdk compares one scan, got {}", paths.len()).into());
    };
    let scan = RadarScan::read_png(path, ScanGeometry::CTS350X)?;
    let values = radarloc_host::frontend::read_sdk_f32(sdk, args.width)?;
    let c = radarloc_host::frontend::compare_with_sdk(&scan, args.grid(), args.crossover, &values)?;
    let a = c.agreement;
    outln!(
        "W={} r={} crossover={} against {}: {} px, {:.4}% identical, max |diff| {} LSB, {} px ({:.4}%) more than 1 LSB off",
        args.width,
        args.resolution,
        args.crossover,
        sdk.display(),
        a.pixels,
        100.0 * a.identical_share(),
        a.max_abs_diff,
        c.over_one_lsb,
        100.0 * c.over_one_lsb as f64 / a.pixels.max(1) as f64
    )?;
    if let Some((core, sdk)) = c.centre {
        outln!("centre pixel: core {core}, SDK {sdk}")?;
    }
    if !c.largest.is_empty() {
        outln!("largest differences (row, col: core vs SDK; SDK coordinate's distance to a 1/32 rounding boundary):")?;
        for d in &c.largest {
            outln!(
                "  {:>4}, {:>4}: {:>3} vs {:>3}  ({:.1} ULP)",
                d.row,
                d.col,
                d.core,
                d.sdk,
                d.boundary_ulps
            )?;
        }
    }
    Ok(())
}

fn cmd_lut(args: GridArgs) -> AnyResult<()> {
    let grid = args.grid();
    let lut = lut_for(ScanGeometry::CTS350X, grid)?;
    outln!(
        "W={} r={}: {} entries × 8 B + {} exceptions × 16 B = {} bytes (a full-grid table of the same entries: {} bytes)",
        grid.width,
        grid.resolution_m,
        lut.len(),
        lut.exception_count(),
        lut.bytes(),
        grid.pixels() * 8
    )?;
    Ok(())
}

fn find_preset(name: &str) -> AnyResult<ModelConfig> {
    preset(name).ok_or_else(|| {
        let names: Vec<&str> = radarloc_core::model::PRESETS
            .iter()
            .map(|c| c.name)
            .collect();
        format!("unknown preset {name:?} (presets: {})", names.join(", ")).into()
    })
}

fn cmd_inspect(
    preset: Option<&str>,
    model: Option<&Path>,
    summary: bool,
    json: bool,
    graph: bool,
) -> AnyResult<()> {
    let cfg = match (preset, model) {
        (Some(p), _) => find_preset(p)?,
        (None, Some(m)) => {
            let bytes = std::fs::read(m).map_err(|e| format!("{}: {e}", m.display()))?;
            read_blob(&bytes)?.cfg
        }
        (None, None) => return Err("give --preset NAME or --model FILE".into()),
    };
    if graph {
        let desc = radarloc_host::nn::graph_desc::describe(&cfg);
        outln!("{}", serde_json::to_string_pretty(&desc)?)?;
        return Ok(());
    }
    let i = inspect(&cfg);
    if json {
        outln!("{}", serde_json::to_string_pretty(&i)?)?;
    } else {
        out!("{}", render(&i, !summary))?;
    }
    Ok(())
}

fn cmd_init(preset: &str, seed: u64, out: &Path) -> AnyResult<()> {
    let cfg = find_preset(preset)?;
    let w = Weights::init(&cfg, seed);
    w.save(out)?;
    outln!(
        "wrote {} tensors of {} (seed {seed}) to {}",
        w.names().count(),
        cfg.name,
        out.display()
    )?;
    Ok(())
}

/// The model input images of every scan named by `inputs`.
fn model_inputs(cfg: &ModelConfig, inputs: &[PathBuf]) -> AnyResult<Vec<Vec<u8>>> {
    let paths = scan_paths(inputs)?;
    let bar = progress(paths.len());
    let mut images = Vec::with_capacity(paths.len());
    for path in &paths {
        let scan = RadarScan::read_png(path, ScanGeometry::CTS350X)?;
        images.push(model_input(cfg, &scan)?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(images)
}

fn cmd_pack(
    weights: &Path,
    preset: Option<&str>,
    inputs: &[PathBuf],
    percentile: f64,
    out: &Path,
    report: Option<&Path>,
) -> AnyResult<()> {
    let w = Weights::load(weights)?;
    let name = preset
        .map(str::to_string)
        .or_else(|| w.config.clone())
        .ok_or("the weights carry no `config` metadata: give --preset")?;
    let cfg = find_preset(&name)?;
    let model = FloatModel::new(cfg, w)?;
    let images = model_inputs(&cfg, inputs)?;
    eprintln!(
        "calibrating {} on {} images (percentile {percentile})",
        cfg.name,
        images.len()
    );
    let ranges = calibrate(&model, &images, percentile)?;
    let q = quantize(&model, &ranges, ScanGeometry::CTS350X)?;
    let blob = write_blob(&q)?;
    std::fs::write(out, &blob).map_err(|e| format!("{}: {e}", out.display()))?;
    // The calibration report: one line per quantization group.
    let g = model.graph();
    let quant = buffer_quantization(g, &ranges);
    let mut text = format!(
        "{:>5}  {:<34} {:>12} {:>12} {:>12} {:>5} {:>10}\n",
        "group", "first producer", "min", "max", "scale", "zp", "clipped %"
    );
    let int8 = |id: usize| g.buffers()[id].kind == radarloc_core::model::BufferKind::Int8;
    for (id, r) in ranges
        .iter()
        .enumerate()
        .filter(|&(id, r)| r.count > 0 && int8(id))
    {
        let producer = g
            .ops()
            .iter()
            .find(|op| usize::from(g.buffers()[usize::from(op.output.buffer)].group) == id)
            .map_or_else(String::new, |op| tag_name(op.tag));
        text.push_str(&format!(
            "{id:>5}  {producer:<34} {:>12.5} {:>12.5} {:>12.6} {:>5} {:>10.4}\n",
            r.min,
            r.max,
            quant[id].scale,
            quant[id].zero_point,
            100.0 * r.clipped as f64 / r.count as f64
        ));
    }
    if let Some(path) = report {
        std::fs::write(path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
    } else {
        out!("{text}")?;
    }
    outln!(
        "wrote {} ({} bytes, fingerprint {:#018x})",
        out.display(),
        blob.len(),
        cfg.fingerprint()
    )?;
    Ok(())
}

fn cmd_forward_float(
    weights: &Path,
    inputs: &Path,
    limit: Option<usize>,
    out: &Path,
) -> AnyResult<()> {
    let w = Weights::load(weights)?;
    let name = w.config.clone().ok_or("weights carry no config metadata")?;
    let model = FloatModel::new(find_preset(&name)?, w)?;
    let images = radarloc_host::inputs::read_exported_images(inputs)?;
    let n = limit.unwrap_or(images.len()).min(images.len());
    let mut res = Weights::default();
    let (mut p, mut q) = (Vec::with_capacity(3 * n), Vec::with_capacity(3 * n));
    for image in &images[..n] {
        let raw = model.forward(image)?;
        p.extend(raw.p_norm);
        q.extend(raw.log_q);
    }
    res.insert("p_norm", vec![n, 3], p);
    res.insert("log_q", vec![n, 3], q);
    res.save(out)?;
    outln!("{}: {n} images", out.display())?;
    Ok(())
}

fn cmd_run_reference(model: &Path, scan: &Path, dump: Option<&Path>) -> AnyResult<()> {
    let bytes = std::fs::read(model).map_err(|e| format!("{}: {e}", model.display()))?;
    let int = IntModel::new(read_blob(&bytes)?);
    let cfg = int.model().cfg;
    let scan = RadarScan::read_png(scan, ScanGeometry::CTS350X)?;
    let image = model_input(&cfg, &scan)?;
    if let Some(dir) = dump {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let mut lines = String::new();
    let mut failure: Option<String> = None;
    let raw = int.forward_with(&image, &mut |index, op, out| {
        let name = tag_name(op.tag);
        let bytes = out.to_bytes();
        lines.push_str(&format!(
            "{index:>4} {name:<34} {:>8} {:#010x}\n",
            bytes.len(),
            out.checksum()
        ));
        if let Some(dir) = dump {
            let path = dir.join(format!("{index:03}_{name}.bin"));
            if let Err(e) = std::fs::write(&path, &bytes) {
                failure.get_or_insert(format!("{}: {e}", path.display()));
            }
        }
    })?;
    if let Some(f) = failure {
        return Err(f.into());
    }
    let q = int.model();
    let p: Vec<f32> = (0..3)
        .map(|k| raw.p_norm[k] * q.translation_std[k] + q.translation_mean[k])
        .collect();
    if let Some(dir) = dump {
        let path = dir.join("checksums.txt");
        std::fs::write(&path, &lines).map_err(|e| format!("{}: {e}", path.display()))?;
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

/// Every scan named by `inputs`, with its sequence when it came from one.
fn scans_with_sequences(
    inputs: &[PathBuf],
) -> AnyResult<Vec<(PathBuf, Option<std::rc::Rc<Sequence>>)>> {
    let mut out = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let seq = std::rc::Rc::new(Sequence::open(input, ScanGeometry::CTS350X)?);
            out.extend(
                seq.scan_timestamps()
                    .map(|ts| (seq.scan_path(ts), Some(seq.clone()))),
            );
        } else {
            out.push((input.clone(), None));
        }
    }
    Ok(out)
}

fn cmd_golden(model: &Path, inputs: &[PathBuf], out: &Path) -> AnyResult<()> {
    let blob = std::fs::read(model).map_err(|e| format!("{}: {e}", model.display()))?;
    let scans = scan_paths(inputs)?
        .iter()
        .map(|p| RadarScan::read_png(p, ScanGeometry::CTS350X))
        .collect::<Result<Vec<_>, _>>()?;
    let golden = radarloc_host::golden::make(&blob, &scans)?;
    golden.write(out)?;
    outln!(
        "{} scans, {} ops each, rows cut after bin {} of {}: {}/scans.bin ({} bytes), {}/golden.bin (blob CRC {:08x})",
        golden.scans.len(),
        golden.scans.first().map_or(0, |s| s.layers.len()),
        golden.stored_bins,
        golden.geometry.range_bins,
        out.display(),
        golden.scans_bin().len(),
        out.display(),
        golden.blob_crc,
    )?;
    Ok(())
}

fn cmd_localize(model: &Path, inputs: &[PathBuf]) -> AnyResult<()> {
    let bytes = std::fs::read(model).map_err(|e| format!("{}: {e}", model.display()))?;
    let mut loc =
        radarloc_host::localize::open(&bytes).map_err(|e| format!("{}: {e}", model.display()))?;
    let scans = scans_with_sequences(inputs)?;
    outln!(
        "{} ({} bytes, {}) through the no_std core, {} scans",
        model.display(),
        bytes.len(),
        loc.name(),
        scans.len()
    )?;
    outln!(
        "{:<18} {:>12} {:>12} {:>7} {:>8}  {:>12} {:>12} {:>8}  {:>6} {:>6} {:>6} {:>6} {:>7}",
        "timestamp",
        "northing",
        "easting",
        "down",
        "yaw°",
        "gt northing",
        "gt easting",
        "gt yaw°",
        "front",
        "att",
        "enc",
        "head",
        "ms"
    )?;
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let mut total = radarloc_host::localize::StageTimes::default();
    // Per sequence (in input order): the int8 errors against the ground truth.
    let mut errors: Vec<(String, Vec<ScanResult>)> = Vec::new();
    for (path, seq) in &scans {
        let scan = RadarScan::read_png(path, ScanGeometry::CTS350X)?;
        let r = loc.localize(&scan)?;
        if let Some(s) = seq {
            let truth = Target::from(&s.pose_at(scan.timestamp_us())?);
            let result = ScanResult::of_pose(truth, &r.pose);
            match errors.last_mut() {
                Some((name, v)) if *name == s.name() => v.push(result),
                _ => errors.push((s.name(), vec![result])),
            }
        }
        let t = r.pose.translation;
        let (_, _, yaw) = r.pose.rotation.euler_angles();
        let truth = seq
            .as_ref()
            .and_then(|s| s.pose_at(scan.timestamp_us()).ok())
            .map_or_else(
                || format!("{:>12} {:>12} {:>8}", "-", "-", "-"),
                |g| {
                    format!(
                        "{:>12.2} {:>12.2} {:>8.2}",
                        g.northing,
                        g.easting,
                        g.yaw.to_degrees()
                    )
                },
            );
        outln!(
            "{:<18} {:>12.2} {:>12.2} {:>7.2} {:>8.2}  {truth}  {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>7.2}{}",
            scan.timestamp_us(),
            t.x,
            t.y,
            t.z,
            yaw.to_degrees(),
            ms(r.times.front_end),
            ms(r.times.attention),
            ms(r.times.encoder),
            ms(r.times.head),
            ms(r.times.total()),
            if r.report.is_nominal() { "" } else { "  (off-nominal rows)" }
        )?;
        total += r.times;
    }
    let n = scans.len().max(1) as f64;
    outln!(
        "mean per scan: front end {:.2} ms, attention {:.2} ms, encoder {:.2} ms, head {:.3} ms, total {:.2} ms",
        ms(total.front_end) / n,
        ms(total.attention) / n,
        ms(total.encoder) / n,
        ms(total.head) / n,
        ms(total.total()) / n
    )?;
    if !errors.is_empty() {
        let row = |name: &str, v: &[ScanResult]| radarloc_host::eval::Row {
            sequence: name.to_string(),
            float: None,
            int8: Some(Summary::of(v)),
            nn: None,
        };
        let mut rows: Vec<_> = errors.iter().map(|(name, v)| row(name, v)).collect();
        let all: Vec<ScanResult> = errors.iter().flat_map(|(_, v)| v.iter().copied()).collect();
        rows.push(row("all", &all));
        outln!(
            "\nerrors against gps/ins.csv (translation: Euclidean, rotation: 2·acos|<q, q̂>|)\n{}",
            radarloc_host::eval::table(&rows)
        )?;
    }
    Ok(())
}

fn cmd_simulate(cfg: &radarloc_host::sim::SimConfig, out: &Path, threads: usize) -> AnyResult<()> {
    let bar = progress(0);
    let start = std::time::Instant::now();
    let dirs = radarloc_host::sim::simulate(cfg, out, threads, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    let mut total = 0;
    for d in &dirs {
        let seq = Sequence::open(d, ScanGeometry::CTS350X)?;
        outln!("{:<32} {:>6} scans", d.display(), seq.len())?;
        total += seq.len();
    }
    outln!(
        "wrote {total} scans in {} traversals to {} in {secs:.1} s ({:.1} scans/s on {threads} threads); world.json, map.png",
        dirs.len(),
        out.display(),
        total as f64 / secs
    )?;
    Ok(())
}

fn cmd_export_inputs(data: &Path, seqs: &[String], preset: &str, out: &Path) -> AnyResult<()> {
    use radarloc_host::inputs::{export, load_sequence};
    let cfg = find_preset(preset)?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    for name in seqs {
        let dir = data.join(name);
        let n = Sequence::open(&dir, ScanGeometry::CTS350X)?.len();
        let bar = progress(n);
        bar.set_message(name.clone());
        let d = load_sequence(&dir, &cfg, &|| bar.inc(1))?;
        bar.finish_and_clear();
        let path = out.join(format!("{name}.safetensors"));
        export(&d, &cfg, &path)?;
        outln!("{}: {} scans", path.display(), d.images.len())?;
    }
    Ok(())
}

fn cmd_scan_stats(inputs: &[PathBuf]) -> AnyResult<()> {
    let scans = scan_paths(inputs)?
        .iter()
        .map(|p| RadarScan::read_png(p, ScanGeometry::CTS350X))
        .collect::<Result<Vec<_>, _>>()?;
    let stats = radarloc_host::sim::stats::ScanStats::of(&scans);
    out!(
        "{}",
        stats.table(
            "these",
            &radarloc_host::sim::stats::ScanStats::REAL,
            "real (shared/reference)"
        )
    )?;
    Ok(())
}

fn cmd_montage(out: &Path, inputs: &[PathBuf]) -> AnyResult<()> {
    let mut images = Vec::new();
    for p in inputs {
        let file = std::fs::File::open(p).map_err(|e| format!("{}: {e}", p.display()))?;
        let mut dec = png::Decoder::new(std::io::BufReader::new(file));
        dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        let mut reader = dec
            .read_info()
            .map_err(|e| format!("{}: {e}", p.display()))?;
        let mut buf = vec![0; reader.output_buffer_size().ok_or("image too large")?];
        let info = reader
            .next_frame(&mut buf)
            .map_err(|e| format!("{}: {e}", p.display()))?;
        if info.color_type != png::ColorType::Grayscale {
            return Err(format!("{}: not a grey PNG", p.display()).into());
        }
        images.push((info.width as usize, info.height as usize, buf));
    }
    let h = images.iter().map(|i| i.1).max().ok_or("no inputs")?;
    let gap = 8;
    let w: usize = images.iter().map(|i| i.0).sum::<usize>() + gap * (images.len() - 1);
    let mut pixels = vec![255u8; w * h];
    let mut x0 = 0;
    for (iw, ih, buf) in &images {
        for y in 0..*ih {
            pixels[y * w + x0..y * w + x0 + iw].copy_from_slice(&buf[y * iw..(y + 1) * iw]);
        }
        x0 += iw + gap;
    }
    write_grey_png(out, &pixels, w as u32, h as u32)?;
    outln!("wrote {} ({w}×{h})", out.display())?;
    Ok(())
}

#[cfg(feature = "train")]
fn cmd_train(a: &TrainArgs) -> AnyResult<()> {
    use radarloc_host::train::data::load_sequence;
    use radarloc_host::train::{TrainConfig, TrainEvent, Trainer};
    let name = match (a.attention.as_str(), a.encoder.as_str()) {
        ("unet++", "densenet") => a.preset.clone(),
        ("unet", "densenet") => format!("{}-UNET", a.preset),
        ("none", "densenet") => format!("{}-NOATT", a.preset),
        ("unet++", "resnet") => format!("{}-RESNET", a.preset),
        (att, enc) => {
            return Err(format!(
            "no preset with attention {att} and encoder {enc}: the ablations vary one at a time"
        )
            .into())
        }
    };
    let model = find_preset(&name)?;
    let load = |seq: &str| -> AnyResult<_> {
        let dir = a.data.join(seq);
        let n = Sequence::open(&dir, ScanGeometry::CTS350X)?.len();
        let bar = progress(n);
        bar.set_message(seq.to_string());
        let d = load_sequence(&dir, &model, &|| bar.inc(1))?;
        bar.finish_and_clear();
        Ok(d)
    };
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

/// One line per epoch: loss, β, γ, validation errors, time.
#[cfg(feature = "train")]
fn epoch_line(e: &radarloc_host::train::EpochRecord) -> String {
    let val = match (e.val_translation_m, e.val_rotation_deg) {
        (Some(t), Some(r)) => format!("val {t:.2} m / {r:.2}°"),
        _ => "no validation".to_string(),
    };
    format!(
        "epoch {:>3}: loss {:.4}, β {:.3}, γ {:.3}, {val}, {:.0} s",
        e.epoch, e.loss, e.weights[0], e.weights[1], e.seconds
    )
}

fn cmd_eval(
    model: Option<&Path>,
    weights: Option<&Path>,
    data: &Path,
    seqs: &[String],
    every: usize,
    out: Option<&Path>,
    baseline_db: &[String],
) -> AnyResult<()> {
    use radarloc_host::eval::{eval_sequence, table, Row, ScanResult, SequenceResults};
    if model.is_none() && weights.is_none() {
        return Err("give --model M.rlm and/or --weights W.safetensors".into());
    }
    let blob = model
        .map(|m| std::fs::read(m).map_err(|e| format!("{}: {e}", m.display())))
        .transpose()?;
    let mut int8 = blob
        .as_deref()
        .map(radarloc_host::localize::open)
        .transpose()?;
    let float = match weights {
        Some(w) => {
            let w = Weights::load(w)?;
            let name = w
                .config
                .clone()
                .ok_or("the weights carry no `config` metadata")?;
            Some(FloatModel::new(find_preset(&name)?, w)?)
        }
        None => None,
    };
    let cfg = match (&float, &blob) {
        (Some(f), _) => *f.config(),
        (None, Some(b)) => read_blob(b)?.cfg,
        (None, None) => return Err("give --model M.rlm and/or --weights W.safetensors".into()),
    };
    let nn = if baseline_db.is_empty() {
        None
    } else {
        let db = baseline_db
            .iter()
            .map(|s| {
                let dir = data.join(s);
                let n = Sequence::open(&dir, ScanGeometry::CTS350X)?.len();
                let bar = progress(n);
                bar.set_message(format!("database {s}"));
                let d = radarloc_host::inputs::load_sequence(&dir, &cfg, &|| bar.inc(1))?;
                bar.finish_and_clear();
                Ok(d)
            })
            .collect::<AnyResult<Vec<_>>>()?;
        Some(radarloc_host::baseline::NearestNeighbour::new(&db))
    };
    let mut rows = Vec::new();
    let mut all = SequenceResults::default();
    let extend = |all: &mut Option<Vec<ScanResult>>, r: &Option<Vec<ScanResult>>| {
        if let Some(r) = r {
            all.get_or_insert_with(Vec::new).extend_from_slice(r);
        }
    };
    for name in seqs {
        let dir = data.join(name);
        let seq = radarloc_host::eval::open(&dir)?;
        let seq = if every > 1 { seq.every(every) } else { seq };
        let bar = progress(seq.len());
        bar.set_message(name.clone());
        let r = eval_sequence(
            float.as_ref(),
            int8.as_deref_mut()
                .map(|l| l as &mut dyn radarloc_host::localize::Localize),
            nn.as_ref().map(|db| (db, cfg)),
            &seq,
            &|| bar.inc(1),
        )?;
        bar.finish_and_clear();
        if let Some(dir) = out {
            std::fs::create_dir_all(dir)?;
            radarloc_host::plots::trajectory(
                &dir.join(format!("trajectory-{name}.png")),
                name,
                &result_sets(&r),
            )?;
        }
        rows.push(Row::of(name.clone(), &r));
        extend(&mut all.float, &r.float);
        extend(&mut all.int8, &r.int8);
        extend(&mut all.nn, &r.nn);
    }
    rows.push(Row::of("all", &all));
    out!("{}", table(&rows))?;
    let cost = nn.as_ref().map(|db| db.cost());
    if let Some(c) = cost {
        let i = inspect(&cfg);
        outln!(
            "NN baseline: {} database images ({:.1} MiB: u8 image + pose each), {:.1} M MACs per query; \
             {} ({:.1} KiB of weights, {:.2} M MACs per scan, the same whatever the route length)",
            c.images,
            c.database_bytes as f64 / (1024.0 * 1024.0),
            c.macs as f64 / 1e6,
            cfg.name,
            i.weight_flash_bytes as f64 / 1024.0,
            i.total_macs as f64 / 1e6
        )?;
    }
    if let Some(dir) = out {
        radarloc_host::plots::error_cdfs(&dir.join("error-cdf.png"), &result_sets(&all))?;
        let summary = serde_json::json!({"rows": rows, "nn_baseline_cost": cost});
        std::fs::write(
            dir.join("results.json"),
            serde_json::to_string_pretty(&summary)?,
        )?;
        outln!("plots and results.json in {}", dir.display())?;
    }
    Ok(())
}

/// The labelled result sets of `r` for the plots.
fn result_sets(
    r: &radarloc_host::eval::SequenceResults,
) -> Vec<(&'static str, &[radarloc_host::eval::ScanResult])> {
    [
        ("float", &r.float),
        ("int8 (core)", &r.int8),
        ("NN baseline", &r.nn),
    ]
    .into_iter()
    .filter_map(|(label, v)| v.as_deref().map(|v| (label, v)))
    .collect()
}
