//! Training data: Oxford-layout sequences turned into the network's input
//! by the core's front end (exactly what the target computes), cached next
//! to the sequence, with each scan's global pose from `gps/ins.csv`.

use std::path::{Path, PathBuf};

use radarloc_core::model::ModelConfig;
use radarloc_core::ScanGeometry;

use crate::frontend::model_input;
use crate::nn::ModelError;
use crate::oxford::Sequence;
use crate::pose::Target;

/// One sequence's network inputs and targets.
#[derive(Clone, Debug)]
pub struct SequenceData {
    /// Folder name.
    pub name: String,
    /// Cartesian input images (W² bytes each), in time order.
    pub images: Vec<Vec<u8>>,
    /// Targets, one per image.
    pub targets: Vec<Target>,
}

fn err(dir: &Path, m: impl std::fmt::Display) -> ModelError {
    ModelError::Config {
        name: dir.display().to_string(),
        message: m.to_string(),
    }
}

/// The cache file of `dir` for `cfg`'s grid.
fn cache_path(dir: &Path, cfg: &ModelConfig) -> PathBuf {
    dir.join(format!(
        ".radarloc-cache-{}px-{}m.bin",
        cfg.input.width, cfg.input.resolution_m
    ))
}

/// Loads `dir`, converting every scan through the core's front end (or
/// reading the cache written by an earlier run); `tick` after each scan.
pub fn load_sequence(
    dir: &Path,
    cfg: &ModelConfig,
    tick: &dyn Fn(),
) -> Result<SequenceData, ModelError> {
    let seq = Sequence::open(dir, ScanGeometry::CTS350X).map_err(|e| err(dir, e))?;
    let stamps: Vec<i64> = seq.scan_timestamps().collect();
    let targets = stamps
        .iter()
        .map(|&ts| seq.pose_at(ts).map(|g| Target::from(&g)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| err(dir, e))?;
    let pixels = cfg.input.pixels();
    let cache = cache_path(dir, cfg);
    let images = match std::fs::read(&cache) {
        Ok(bytes) if bytes.len() == pixels * stamps.len() => {
            bytes.chunks_exact(pixels).map(<[u8]>::to_vec).collect()
        }
        _ => {
            let mut images = Vec::with_capacity(stamps.len());
            for i in 0..stamps.len() {
                let scan = seq.read_scan(i).map_err(|e| err(dir, e))?;
                images.push(model_input(cfg, &scan).map_err(|e| err(dir, e))?);
                tick();
            }
            // A cache that cannot be written only costs the next run time.
            let _ = std::fs::write(&cache, images.concat());
            images
        }
    };
    Ok(SequenceData {
        name: seq.name(),
        images,
        targets,
    })
}
