//! `radarloc-fuzz`: seed corpora for cargo-fuzz, and the stable-Rust
//! campaign runner.
//!
//! ```sh
//! radarloc-fuzz list                                   # the targets
//! radarloc-fuzz seed --out fuzz/corpus                 # seed corpora, one folder per target
//! radarloc-fuzz run all --iterations 20000 --seed 1    # a bounded campaign of every target
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use radarloc_fuzz::{campaign, target, Target, TARGETS};

#[derive(Parser, Debug)]
#[command(about = "RadarLoc's fuzz targets on stable Rust, and their seed corpora")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Lists the targets.
    List,
    /// Writes each target's seed corpus to OUT/<target>/seed-<i>.
    Seed {
        #[arg(long, default_value = "fuzz/corpus")]
        out: PathBuf,
    },
    /// Runs a seeded mutation campaign of a target (or `all`).
    Run {
        target: String,
        /// Mutated inputs per target (the seeds run too).
        #[arg(long, default_value_t = 10_000)]
        iterations: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Where crashing inputs are written.
        #[arg(long, default_value = "fuzz/artifacts")]
        artifacts: PathBuf,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode, String> {
    match cli.command {
        Command::List => {
            for t in TARGETS {
                println!("{:14} {}", t.name, t.about);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Seed { out } => {
            for t in TARGETS {
                let dir = out.join(t.name);
                std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                let seeds = (t.seeds)();
                for (i, s) in seeds.iter().enumerate() {
                    let path = dir.join(format!("seed-{i}"));
                    std::fs::write(&path, s).map_err(|e| format!("{}: {e}", path.display()))?;
                }
                println!("{}: {} seeds in {}", t.name, seeds.len(), dir.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Run {
            target: name,
            iterations,
            seed,
            artifacts,
        } => {
            let targets: Vec<&Target> = if name == "all" {
                TARGETS.iter().collect()
            } else {
                vec![target(&name).ok_or_else(|| {
                    let names: Vec<_> = TARGETS.iter().map(|t| t.name).collect();
                    format!("no target {name:?} (targets: {}, all)", names.join(", "))
                })?]
            };
            let mut failed = false;
            for t in targets {
                failed |= campaign_of(t, iterations, seed, &artifacts)?;
            }
            Ok(if failed {
                ExitCode::FAILURE
            } else {
                ExitCode::SUCCESS
            })
        }
    }
}

/// Runs one campaign with a progress bar; writes crashes; true if any.
fn campaign_of(
    t: &Target,
    iterations: u64,
    seed: u64,
    artifacts: &std::path::Path,
) -> Result<bool, String> {
    let bar = ProgressBar::new(iterations);
    bar.set_style(
        ProgressStyle::with_template("{prefix:14} {bar:30} {pos}/{len} {per_sec} eta {eta} {msg}")
            .map_err(|e| e.to_string())?,
    );
    bar.set_prefix(t.name);
    let report = campaign::run(t, iterations, seed, |r| {
        if r.executions % 256 == 0 {
            bar.set_position(r.executions);
            bar.set_message(format!(
                "{} outcomes, {} crashes",
                r.outcomes.len(),
                r.crash_count
            ));
        }
    });
    bar.finish_and_clear();
    let secs = report.elapsed.as_secs_f64();
    println!(
        "{}: {} executions in {:.1} s ({:.0}/s), {} outcomes, {} crashes",
        t.name,
        report.executions,
        secs,
        report.executions as f64 / secs.max(1e-9),
        report.outcomes.len(),
        report.crash_count
    );
    for (outcome, n) in &report.outcomes {
        println!("  {n:>10}  {outcome}");
    }
    if !report.crashes.is_empty() {
        let dir = artifacts.join(t.name);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for (i, c) in report.crashes.iter().enumerate() {
            let path = dir.join(format!("crash-seed{seed}-{i}"));
            std::fs::write(&path, &c.input).map_err(|e| format!("{}: {e}", path.display()))?;
            println!("  CRASH {}: {}", path.display(), c.message);
        }
    }
    Ok(report.crash_count > 0)
}
