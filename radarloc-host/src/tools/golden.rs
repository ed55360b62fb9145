//! Golden vectors for on-target conformance (`radarloc golden`).
//!
//! A firmware links the blob, the scans and these vectors from flash, runs
//! the whole chain (rows pushed one azimuth at a time → Cartesian →
//! inference → pose) and compares every layer's checksum and the pose bits.
//! The layer checksums come from the host's **integer reference** (code
//! independent of the core); the host core must agree with it on every
//! layer, or no vectors are written.
//!
//! The format of `scans.bin` and `golden.bin` is defined once, in the
//! no_std crate `radarloc-golden` (which the firmware reads them with).

use std::path::{Path, PathBuf};

use radarloc_core::interpreter::{Interpreter, Model, COMPILED_PRESETS};
use radarloc_core::polar::{
    stream_image_buffer_len, stream_row_buffer_len, PolarLut, StreamingConverter,
};
use radarloc_core::{Pose, ScanGeometry, ROW_META_BYTES};

use crate::dataset::oxford::RadarScan;
use crate::frontend::{lut_for, model_input};
use crate::reference::int::IntModel;
use crate::tools::blob::read_blob;

pub use radarloc_golden::POSE_WORDS;

/// Why no vectors were written.
#[derive(Debug, thiserror::Error)]
pub enum GoldenError {
    /// The core rejected the blob or a scan.
    #[error("core: {0}")]
    Core(#[from] radarloc_core::Error),
    /// The host reader or integer reference failed.
    #[error("host model: {0}")]
    Model(#[from] crate::error::ModelError),
    /// Only the presets with compile-time graphs run on a target.
    #[error("golden vectors are for MICRO or PAPER blobs, not {0}")]
    Preset(String),
    /// The core and the integer reference differ: a bug, not a tolerance.
    #[error("scan {scan}: core and integer reference differ at op {op}")]
    Diverged {
        /// Scan index.
        scan: usize,
        /// First diverging op.
        op: usize,
    },
    /// Cutting the rows changed the network input.
    #[error("scan {scan}: cutting rows after bin {bins} changes the input image")]
    Cut {
        /// Scan index.
        scan: usize,
        /// Stored bins.
        bins: usize,
    },
    /// The rows did not complete a turn.
    #[error("scan {0}: the rows do not complete a turn")]
    Incomplete(usize),
    /// Reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// One scan's expected outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct GoldenScan {
    /// CRC-32 of every op's output, in graph order.
    pub layers: Vec<u32>,
    /// The pose as the core computes it.
    pub pose: Pose,
    /// The pose filter after this scan: its digest and status word
    /// (`radarloc_golden::filter_digest`).
    pub filter: [u32; 2],
}

impl GoldenScan {
    /// The 16 pose words of `golden.bin`.
    pub fn pose_bits(&self) -> [u32; POSE_WORDS] {
        let mut w = [0u32; POSE_WORDS];
        for (slot, bits) in w.iter_mut().zip(self.pose.bits()) {
            *slot = bits;
        }
        w[radarloc_golden::FILTER_DIGEST_WORD] = self.filter[0];
        w[radarloc_golden::FILTER_STATUS_WORD] = self.filter[1];
        w
    }
}

/// Vectors for a set of scans.
#[derive(Clone, Debug)]
pub struct Golden {
    /// The blob's own CRC-32 (its last four bytes), which names it. (The
    /// CRC of the *whole* blob would not: a message followed by its CRC
    /// always has the CRC-32 residue 0x2144DF1C.)
    pub blob_crc: u32,
    /// Geometry of the scans.
    pub geometry: ScanGeometry,
    /// Range bins stored per row.
    pub stored_bins: usize,
    /// The rows, cut after `stored_bins`, scan after scan.
    pub rows: Vec<u8>,
    /// Expected outputs per scan.
    pub scans: Vec<GoldenScan>,
}

/// The blob's own CRC-32: CRC of all but its last four bytes.
pub fn blob_id(blob: &[u8]) -> u32 {
    crc32fast::hash(&blob[..blob.len().saturating_sub(4)])
}

/// Range bins a grid's table can read: the half-diagonal of the grid, plus
/// one bin for the bilinear neighbour and one of margin.
pub fn bins_read(geometry: &ScanGeometry, grid: &radarloc_core::CartesianGrid) -> usize {
    let half_diagonal = f64::from(grid.width) * grid.resolution_m * std::f64::consts::SQRT_2 / 2.0;
    let bins = (half_diagonal / geometry.range_resolution_m).ceil() as usize + 2;
    bins.min(usize::from(geometry.range_bins))
}

/// `scan` with every row's power cut after `bins` and zero-filled again.
fn cut(scan: &RadarScan, bins: usize) -> Result<RadarScan, radarloc_core::Error> {
    let mut raw = scan.raw().to_vec();
    let row = scan.geometry().row_bytes();
    for r in raw.chunks_exact_mut(row) {
        if let Some(tail) = r.get_mut(ROW_META_BYTES + bins..) {
            tail.fill(0);
        }
    }
    RadarScan::from_raw(raw, *scan.geometry())
}

/// Pushes `scan` row by row through the core, CRC-ing every op's output.
fn core_vectors(
    model: Model<'_, '_>,
    lut: PolarLut<'_>,
    scan: &RadarScan,
    index: usize,
) -> Result<GoldenScan, GoldenError> {
    let mut arena = vec![0i8; model.arena_bytes()];
    let mut net = Interpreter::new(model, &mut arena)?;
    let mut rows = vec![0u8; stream_row_buffer_len(lut.geometry())];
    let mut image = vec![0u8; stream_image_buffer_len(lut.grid())];
    let mut conv = StreamingConverter::new(lut, true, &mut rows, &mut image)?;
    let mut layers = Vec::new();
    let mut pose = None;
    for row in scan.rows() {
        pose = net.push_row_with(&mut conv, row, |_, _, out| {
            layers.push(crate::reference::int::LayerOutput::from(out).checksum());
        })?;
    }
    let pose = pose.ok_or(GoldenError::Incomplete(index))?;
    Ok(GoldenScan {
        layers,
        pose,
        filter: [0; 2],
    })
}

/// Vectors for `scans` under `blob`: the core (rows pushed one at a time)
/// must equal the integer reference on every layer, and the cut rows must
/// give the same input image as the full ones.
pub fn make(blob: &[u8], scans: &[RadarScan]) -> Result<Golden, GoldenError> {
    let quant = read_blob(blob)?;
    let cfg = quant.cfg;
    let reference = IntModel::new(quant);
    let geometry = scans
        .first()
        .map_or(ScanGeometry::CTS350X, |s| *s.geometry());
    let lut = lut_for(geometry, cfg.input)?;
    // The core validates the blob once (a preset compiled into the core:
    // the firmware runs those); each scan runs a copy of the model.
    let core = COMPILED_PRESETS
        .iter()
        .any(|p| *p.config == cfg)
        .then(|| Model::open(blob))
        .transpose()?;
    let stored_bins = bins_read(&geometry, &cfg.input);
    let mut golden = Golden {
        blob_crc: blob_id(blob),
        geometry,
        stored_bins,
        rows: Vec::new(),
        scans: Vec::new(),
    };
    let mut filter = golden_filter(core.as_ref())?;
    for (index, full) in scans.iter().enumerate() {
        let scan = cut(full, stored_bins)?;
        let image = model_input(&cfg, &scan)?;
        if image != model_input(&cfg, full)? {
            return Err(GoldenError::Cut {
                scan: index,
                bins: stored_bins,
            });
        }
        let Some(core) = core else {
            return Err(GoldenError::Preset(cfg.name.into()));
        };
        let mut expected = core_vectors(core, lut, &scan, index)?;
        expected.filter = filter_step(&mut filter, index, &expected.pose)?;
        let mut reference_layers = Vec::new();
        reference.forward_with(&image, &mut |_, _, out| {
            reference_layers.push(out.checksum());
        })?;
        if let Some(op) = (0..expected.layers.len().max(reference_layers.len()))
            .find(|&k| expected.layers.get(k) != reference_layers.get(k))
        {
            return Err(GoldenError::Diverged { scan: index, op });
        }
        let row = geometry.row_bytes();
        for r in scan.raw().chunks_exact(row) {
            golden
                .rows
                .extend_from_slice(&r[..ROW_META_BYTES + stored_bins]);
        }
        golden.scans.push(expected);
    }
    Ok(golden)
}

/// The golden run's pose filter: the blob's fix noise, or the fallback.
fn golden_filter(
    model: Option<&Model<'_, '_>>,
) -> Result<radarloc_core::filter::PoseFilter, radarloc_core::Error> {
    use radarloc_core::filter::{FilterConfig, FixNoise, PoseFilter};
    let [along_m, across_m, yaw_rad] = radarloc_golden::FILTER_FALLBACK_NOISE;
    let noise = model.and_then(Model::fix_noise).unwrap_or(FixNoise {
        along_m,
        across_m,
        yaw_rad,
    });
    PoseFilter::new(FilterConfig::new(noise))
}

/// One golden scan's filter step (the fixed odometry before every scan
/// but the first, then the pose): the digest and status word.
pub fn filter_step(
    filter: &mut radarloc_core::filter::PoseFilter,
    index: usize,
    pose: &Pose,
) -> Result<[u32; 2], radarloc_core::Error> {
    let [dx_m, dy_m, dyaw_rad] = radarloc_golden::FILTER_ODOMETRY;
    let [a, b, c, d, e, f, g, h, i] = radarloc_golden::FILTER_Q;
    let odometry = radarloc_core::filter::Odometry {
        dx_m,
        dy_m,
        dyaw_rad,
    };
    let q = [[a, b, c], [d, e, f], [g, h, i]];
    filter.step((index > 0).then_some((odometry, &q)), pose)?;
    let bits = filter.bits();
    Ok([radarloc_golden::filter_digest(&bits), bits[15]])
}

impl Golden {
    /// The bytes of `scans.bin`.
    pub fn scans_bin(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(radarloc_golden::HEADER_BYTES + self.rows.len());
        b.extend_from_slice(&radarloc_golden::scans_header(
            self.scans.len() as u16,
            self.geometry.azimuths,
            self.geometry.range_bins,
            self.stored_bins as u16,
        ));
        b.extend_from_slice(&self.rows);
        b
    }

    /// The bytes of `golden.bin`.
    pub fn golden_bin(&self) -> Vec<u8> {
        let ops = self.scans.first().map_or(0, |s| s.layers.len());
        let mut b = Vec::new();
        b.extend_from_slice(&radarloc_golden::golden_header(
            self.scans.len() as u16,
            ops as u16,
            self.blob_crc,
        ));
        for s in &self.scans {
            for w in s.layers.iter().copied().chain(s.pose_bits()) {
                b.extend_from_slice(&w.to_le_bytes());
            }
        }
        b
    }

    /// Writes `scans.bin` and `golden.bin` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), GoldenError> {
        let io = |path: PathBuf| move |source| GoldenError::Io { path, source };
        std::fs::create_dir_all(dir).map_err(io(dir.into()))?;
        for (name, bytes) in [
            ("scans.bin", self.scans_bin()),
            ("golden.bin", self.golden_bin()),
        ] {
            let path = dir.join(name);
            std::fs::write(&path, bytes).map_err(io(path.clone()))?;
        }
        Ok(())
    }
}
