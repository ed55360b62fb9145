//! `radarloc`: the command-line tool of RadarLoc for embedded targets.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use radarloc_core::{CartesianGrid, ScanGeometry};
use radarloc_host::cartesian::Sampling;
use radarloc_host::fixtures::{write_fixture_sequence, FixtureSpec};
use radarloc_host::frontend::{compare_with_reference, convert, lut_for, Agreement, ImageSummary};
use radarloc_host::oxford::{write_grey_png, RadarScan, Sequence};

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
    },
    /// Print the lookup-table size of a grid.
    Lut {
        #[command(flatten)]
        grid: GridArgs,
    },
    /// Write the small deterministic fixture sequence (see fixtures/README.md).
    Fixtures {
        /// Sequence folder to write.
        #[arg(long)]
        out: PathBuf,
        /// RNG seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Number of scans.
        #[arg(long, default_value_t = 3)]
        scans: usize,
    },
}

#[derive(clap::Args, Debug, Clone, Copy)]
struct GridArgs {
    /// Cartesian width in pixels.
    #[arg(long, default_value_t = 256)]
    width: u16,
    /// Metres per pixel.
    #[arg(long, default_value_t = 0.5)]
    resolution: f64,
    /// Interpolate across the azimuth wrap (last row ↔ first row).
    #[arg(long)]
    crossover: bool,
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Convert { inputs, out, grid } => cmd_convert(&inputs, &out, grid),
        Command::CompareReference {
            inputs,
            grid,
            sampling,
        } => cmd_compare(&inputs, grid, sampling),
        Command::Lut { grid } => cmd_lut(grid),
        Command::Fixtures { out, seed, scans } => write_fixture_sequence(
            &out,
            &FixtureSpec {
                seed,
                scans,
                ..FixtureSpec::default()
            },
        )
        .map_err(Into::into),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("radarloc: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Every scan named by `inputs`: PNG files as they are, sequence folders in time order.
fn scan_paths(inputs: &[PathBuf]) -> AnyResult<Vec<PathBuf>> {
    let mut paths = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let seq = Sequence::open(input, ScanGeometry::CTS350X)?;
            paths.extend(seq.scan_timestamps().map(|ts| seq.scan_path(ts)));
        } else {
            paths.push(input.clone());
        }
    }
    Ok(paths)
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

fn cmd_convert(inputs: &[PathBuf], out: &Path, args: GridArgs) -> AnyResult<()> {
    let grid = args.grid();
    let lut = lut_for(ScanGeometry::CTS350X, grid)?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let paths = scan_paths(inputs)?;
    let bar = progress(paths.len());
    bar.suspend(|| {
        println!(
            "grid {} px × {} m, crossover {}, lookup table {} entries = {} bytes",
            grid.width,
            grid.resolution_m,
            args.crossover,
            lut.len(),
            lut.bytes()
        )
    });
    bar.suspend(|| {
        println!(
            "{:<18} {:>8} {:>4} {:>4} {:>8} {:>10}  rows",
            "timestamp", "mean", "p99", "max", "nonzero", "time"
        )
    });
    for path in &paths {
        let scan = RadarScan::read_png(path, ScanGeometry::CTS350X)?;
        let c = convert(&lut, &scan, args.crossover)?;
        let s = ImageSummary::of(&c.image);
        let ts = scan.timestamp_us();
        write_grey_png(
            &out.join(format!("{ts}.png")),
            &c.image,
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
            println!(
                "{ts:<18} {:>8.2} {:>4} {:>4} {:>7.1}% {:>8.2}ms  {rows}",
                s.mean,
                s.p99,
                s.max,
                100.0 * s.nonzero_share,
                c.elapsed.as_secs_f64() * 1e3
            )
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!(
        "wrote {} Cartesian images to {}",
        paths.len(),
        out.display()
    );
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
    println!(
        "W={} r={} crossover={} sampling={:?}: {} px, {:.4}% identical, max |diff| {} LSB",
        args.width,
        args.resolution,
        args.crossover,
        sampling,
        t.pixels,
        100.0 * t.identical_share(),
        t.max_abs_diff
    );
    Ok(())
}

fn cmd_lut(args: GridArgs) -> AnyResult<()> {
    let grid = args.grid();
    let lut = lut_for(ScanGeometry::CTS350X, grid)?;
    println!(
        "W={} r={}: {} entries × 8 B = {} bytes (a full-grid table of the same entries: {} bytes)",
        grid.width,
        grid.resolution_m,
        lut.len(),
        lut.bytes(),
        grid.pixels() * 8
    );
    Ok(())
}
