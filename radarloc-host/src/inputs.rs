//! Training data: Oxford-layout sequences turned into the network's input
//! by the core's front end (exactly what the target computes), cached next
//! to the sequence, with each scan's global pose from `gps/ins.csv`; and
//! [`export`] of one sequence as safetensors for trainers outside Rust
//! (the PyTorch package in `python/`).

use std::path::{Path, PathBuf};

use radarloc_core::model::ModelConfig;

use crate::dataset::oxford::{Sequence, RADAR};
use crate::dataset::ScanSource;
use crate::error::ModelError;
use crate::frontend::model_input;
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
    /// Scan timestamps (UNIX µs), one per image.
    pub timestamps: Vec<i64>,
}

impl SequenceData {
    /// Every `k`-th scan (the first, the (k+1)-th, ...), images, targets and
    /// timestamps together.
    pub fn every(self, k: usize) -> Self {
        let k = k.max(1);
        fn pick<T>(v: Vec<T>, k: usize) -> Vec<T> {
            v.into_iter().step_by(k).collect()
        }
        Self {
            name: self.name,
            images: pick(self.images, k),
            targets: pick(self.targets, k),
            timestamps: pick(self.timestamps, k),
        }
    }
}

fn err(dir: &Path, m: impl std::fmt::Display) -> ModelError {
    ModelError::Config {
        name: dir.display().to_string(),
        message: m.to_string(),
    }
}

/// Revision of the front end's output, part of the cache file name: a
/// change that moves any pixel bumps it, so no stale cache is read.
/// 2: the SDK's float32 coordinates and float interpolation.
const FRONTEND_REVISION: u32 = 2;

/// The cache file of `dir` for `cfg`'s grid.
fn cache_path(dir: &Path, cfg: &ModelConfig) -> PathBuf {
    dir.join(format!(
        ".radarloc-cache-r{FRONTEND_REVISION}-{}px-{}m.bin",
        cfg.input.width, cfg.input.resolution_m
    ))
}

/// Loads the Oxford-layout sequence folder `dir` (see [`load_source`]).
pub fn load_sequence(
    dir: &Path,
    cfg: &ModelConfig,
    tick: &dyn Fn(),
) -> Result<SequenceData, ModelError> {
    let seq = Sequence::open(dir, RADAR).map_err(|e| err(dir, e))?;
    load_source(&seq, cfg, tick)
}

/// Loads `src`, converting every scan through the core's front end (or
/// reading the cache an earlier run wrote in its cache folder); `tick`
/// after each scan converted.
pub fn load_source(
    src: &dyn ScanSource,
    cfg: &ModelConfig,
    tick: &dyn Fn(),
) -> Result<SequenceData, ModelError> {
    let name = src.name();
    let dir = Path::new(&name);
    let stamps: Vec<i64> = (0..src.len()).filter_map(|i| src.timestamp(i)).collect();
    let targets = stamps
        .iter()
        .map(|&ts| src.pose_at(ts).map(|g| Target::from(&g)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| err(dir, e))?;
    let pixels = cfg.input.pixels();
    let cache = src.cache_dir().map(|d| cache_path(d, cfg));
    let images = match cache.as_ref().map(std::fs::read) {
        Some(Ok(bytes)) if bytes.len() == pixels * stamps.len() => {
            bytes.chunks_exact(pixels).map(<[u8]>::to_vec).collect()
        }
        _ => {
            let mut images = Vec::with_capacity(stamps.len());
            for i in 0..stamps.len() {
                let scan = src.read_scan(i).map_err(|e| err(dir, e))?;
                images.push(model_input(cfg, &scan).map_err(|e| err(dir, e))?);
                tick();
            }
            // A cache that cannot be written only costs the next run time.
            if let Some(cache) = &cache {
                let _ = std::fs::write(cache, images.concat());
            }
            images
        }
    };
    Ok(SequenceData {
        name,
        images,
        targets,
        timestamps: stamps,
    })
}

/// Names of the exported tensors (`radarloc export-inputs`).
pub mod export_names {
    /// `u8 [N, W, W]`: Cartesian images, row 0 forward, as the core makes them.
    pub const IMAGES: &str = "images";
    /// `f64 [N, 3]`: northing, easting, down (m), from `gps/ins.csv`.
    pub const POSITION: &str = "position";
    /// `f64 [N, 3]`: log q of the NED attitude (hemisphere q₀ ≥ 0).
    pub const LOG_Q: &str = "log_q";
    /// `i64 [N]`: scan timestamps (UNIX µs).
    pub const TIMESTAMPS: &str = "timestamps";
}

/// Writes `data` as safetensors (tensors [`export_names`]; metadata
/// `sequence`, `width`, `resolution_m`) to `path`.
pub fn export(data: &SequenceData, cfg: &ModelConfig, path: &Path) -> Result<(), ModelError> {
    use safetensors::tensor::TensorView;
    use safetensors::Dtype;
    let n = data.images.len();
    let w = usize::from(cfg.input.width);
    let io = |e: safetensors::SafeTensorError| ModelError::Safetensors {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    if data.targets.len() != n || data.timestamps.len() != n {
        return Err(err(path, "images, targets and timestamps differ in count"));
    }
    let images = data.images.concat();
    let position: Vec<u8> = data
        .targets
        .iter()
        .flat_map(|t| t.p)
        .flat_map(f64::to_le_bytes)
        .collect();
    let log_q: Vec<u8> = data
        .targets
        .iter()
        .flat_map(|t| t.log_q)
        .flat_map(f64::to_le_bytes)
        .collect();
    let stamps: Vec<u8> = data
        .timestamps
        .iter()
        .flat_map(|t| t.to_le_bytes())
        .collect();
    let views = vec![
        (
            export_names::IMAGES,
            TensorView::new(Dtype::U8, vec![n, w, w], &images).map_err(io)?,
        ),
        (
            export_names::POSITION,
            TensorView::new(Dtype::F64, vec![n, 3], &position).map_err(io)?,
        ),
        (
            export_names::LOG_Q,
            TensorView::new(Dtype::F64, vec![n, 3], &log_q).map_err(io)?,
        ),
        (
            export_names::TIMESTAMPS,
            TensorView::new(Dtype::I64, vec![n], &stamps).map_err(io)?,
        ),
    ];
    let metadata = [
        ("sequence".to_string(), data.name.clone()),
        ("width".to_string(), w.to_string()),
        (
            "resolution_m".to_string(),
            cfg.input.resolution_m.to_string(),
        ),
    ]
    .into_iter()
    .collect();
    safetensors::serialize_to_file(views, Some(metadata), path).map_err(io)
}

/// A file [`export`] wrote, read and parsed once: its bytes and the error
/// that names it.
fn read_export_file(path: &Path) -> Result<Vec<u8>, ModelError> {
    std::fs::read(path).map_err(|source| ModelError::Io {
        path: path.display().to_string(),
        source,
    })
}

fn export_error(path: &Path, message: String) -> ModelError {
    ModelError::Safetensors {
        path: path.display().to_string(),
        message,
    }
}

/// The `images` tensor of a parsed export file: `[N, W, W]` u8 as N images.
fn images_of(st: &safetensors::SafeTensors<'_>, path: &Path) -> Result<Vec<Vec<u8>>, ModelError> {
    let bad = |m: String| export_error(path, m);
    let view = st
        .tensor(export_names::IMAGES)
        .map_err(|e| bad(e.to_string()))?;
    match (view.dtype(), view.shape()) {
        (safetensors::Dtype::U8, &[_, h, w]) if h == w && w > 0 => Ok(view
            .data()
            .chunks_exact(w * w)
            .map(<[u8]>::to_vec)
            .collect()),
        (dtype, shape) => Err(bad(format!(
            "{:?} is {dtype:?} {shape:?}, expected U8 [N, W, W]",
            export_names::IMAGES
        ))),
    }
}

/// The images of a file [`export`] wrote: `[N, W, W]` u8 as N images.
pub fn read_exported_images(path: &Path) -> Result<Vec<Vec<u8>>, ModelError> {
    let bytes = read_export_file(path)?;
    let st = safetensors::SafeTensors::deserialize(&bytes)
        .map_err(|e| export_error(path, e.to_string()))?;
    images_of(&st, path)
}

/// Reads back a whole file that [`export`] wrote (images, targets and
/// timestamps; named after the file): the same [`SequenceData`] the
/// sequence folder gives, without its raw scans.
pub fn read_exported(path: &Path) -> Result<SequenceData, ModelError> {
    let bytes = read_export_file(path)?;
    let bad = |m: String| export_error(path, m);
    let st = safetensors::SafeTensors::deserialize(&bytes).map_err(|e| bad(e.to_string()))?;
    let images = images_of(&st, path)?;
    let n = images.len();
    let column = |name: &str, dtype: safetensors::Dtype, width: usize| {
        let view = st.tensor(name).map_err(|e| bad(e.to_string()))?;
        let expected: &[usize] = if width == 1 { &[n] } else { &[n, width] };
        if view.dtype() != dtype || view.shape() != expected {
            return Err(bad(format!(
                "{name:?} is {:?} {:?}, expected {dtype:?} {expected:?}",
                view.dtype(),
                view.shape()
            )));
        }
        Ok(view
            .data()
            .chunks_exact(8)
            .map(|c| <[u8; 8]>::try_from(c).unwrap_or_default())
            .collect::<Vec<[u8; 8]>>())
    };
    let f64s = |name| -> Result<Vec<f64>, ModelError> {
        Ok(column(name, safetensors::Dtype::F64, 3)?
            .into_iter()
            .map(f64::from_le_bytes)
            .collect())
    };
    let (position, log_q) = (f64s(export_names::POSITION)?, f64s(export_names::LOG_Q)?);
    let timestamps = column(export_names::TIMESTAMPS, safetensors::Dtype::I64, 1)?
        .into_iter()
        .map(i64::from_le_bytes)
        .collect();
    let targets = position
        .chunks_exact(3)
        .zip(log_q.chunks_exact(3))
        .map(|(p, q)| Target {
            p: [p[0], p[1], p[2]],
            log_q: [q[0], q[1], q[2]],
        })
        .collect();
    Ok(SequenceData {
        name: path
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
        images,
        targets,
        timestamps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_keeps_images_targets_and_timestamps_together() {
        let n = 11;
        let data = SequenceData {
            name: "s".into(),
            images: (0..n).map(|i| vec![i as u8; 4]).collect(),
            targets: (0..n)
                .map(|i| Target {
                    p: [i as f64, 0.0, 0.0],
                    log_q: [0.0; 3],
                })
                .collect(),
            timestamps: (0..n as i64).collect(),
        };
        let e = data.every(5);
        assert_eq!(e.timestamps, [0, 5, 10]);
        assert_eq!(
            e.images.iter().map(|v| v[0]).collect::<Vec<_>>(),
            [0, 5, 10]
        );
        assert_eq!(
            e.targets.iter().map(|t| t.p[0]).collect::<Vec<_>>(),
            [0.0, 5.0, 10.0]
        );
    }

    #[test]
    fn read_exported_gives_back_what_export_wrote() {
        let cfg = radarloc_core::model::MICRO;
        let n = 3;
        let data = SequenceData {
            name: "2019-01-10-13-30-44".into(),
            images: (0..n).map(|i| vec![i as u8; cfg.input.pixels()]).collect(),
            targets: (0..n)
                .map(|i| Target {
                    p: [5.7e6 + i as f64, 6.2e5 - 0.5 * i as f64, 1.25],
                    log_q: [0.01, -0.02, 0.5 + i as f64],
                })
                .collect(),
            timestamps: (0..n as i64)
                .map(|i| 1_547_127_044_000_000 + 250_000 * i)
                .collect(),
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("2019-01-10-13-30-44.safetensors");
        export(&data, &cfg, &path).unwrap();
        let back = read_exported(&path).unwrap();
        assert_eq!(back.name, data.name);
        assert_eq!(back.images, data.images);
        assert_eq!(back.targets, data.targets);
        assert_eq!(back.timestamps, data.timestamps);
        std::fs::write(&path, b"not safetensors").unwrap();
        assert!(read_exported(&path).is_err());
    }
}
