//! The front end as the host uses it: the core's converter with the right
//! table for a grid, and how its images compare with the float reference.

use std::time::{Duration, Instant};

use radarloc_core::polar::{builtin, polar_to_cartesian, LutEntry, PolarLut, TurnReport};
use radarloc_core::{CartesianGrid, ScanGeometry};

use crate::cartesian::{polar_to_cartesian_u8, Sampling};
use crate::oxford::RadarScan;

/// The built-in table for `grid` if there is one, else one built now (its
/// storage lives as long as the program: a host tool builds a handful).
pub fn lut_for(
    geometry: ScanGeometry,
    grid: CartesianGrid,
) -> Result<PolarLut<'static>, radarloc_core::Error> {
    let builtins = [
        builtin::OXFORD_512_0_25,
        builtin::GRID_256_0_5,
        builtin::GRID_224_0_5,
        builtin::GRID_128_1_0,
        builtin::GRID_64_1_5,
    ];
    if let Some(lut) = builtins
        .into_iter()
        .find(|l| *l.geometry() == geometry && *l.grid() == grid)
    {
        return Ok(lut);
    }
    let storage = vec![LutEntry::ZERO; PolarLut::capacity_for(&grid)].leak();
    PolarLut::build(geometry, grid, storage)
}

/// One scan through the core's whole-scan converter.
#[derive(Clone, Debug)]
pub struct Converted {
    /// The Cartesian image, row-major, row 0 forward.
    pub image: Vec<u8>,
    /// What the converter noticed about the rows.
    pub report: TurnReport,
    /// Wall time of the conversion.
    pub elapsed: Duration,
}

/// Converts `scan` with `lut`.
pub fn convert(
    lut: &PolarLut<'_>,
    scan: &RadarScan,
    crossover: bool,
) -> Result<Converted, radarloc_core::Error> {
    let mut image = vec![0; lut.grid().pixels()];
    let start = Instant::now();
    let report = polar_to_cartesian(lut, &scan.polar(), crossover, &mut image)?;
    Ok(Converted {
        image,
        report,
        elapsed: start.elapsed(),
    })
}

/// How two images agree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Agreement {
    /// Pixels compared.
    pub pixels: usize,
    /// Pixels with identical values.
    pub identical: usize,
    /// Largest |difference|.
    pub max_abs_diff: u8,
}

impl Agreement {
    /// Compares two equally sized images.
    pub fn of(a: &[u8], b: &[u8]) -> Self {
        let mut identical = 0;
        let mut max_abs_diff = 0;
        for (&x, &y) in a.iter().zip(b) {
            let d = x.abs_diff(y);
            identical += usize::from(d == 0);
            max_abs_diff = max_abs_diff.max(d);
        }
        Self {
            pixels: a.len().min(b.len()),
            identical,
            max_abs_diff,
        }
    }

    /// Share of identical pixels, 0..=1.
    pub fn identical_share(&self) -> f64 {
        if self.pixels == 0 {
            1.0
        } else {
            self.identical as f64 / self.pixels as f64
        }
    }

    /// Both agreements pooled.
    pub fn merge(self, other: Self) -> Self {
        Self {
            pixels: self.pixels + other.pixels,
            identical: self.identical + other.identical,
            max_abs_diff: self.max_abs_diff.max(other.max_abs_diff),
        }
    }
}

/// The core's image of `scan` against the float reference's.
pub fn compare_with_reference(
    scan: &RadarScan,
    grid: CartesianGrid,
    crossover: bool,
    sampling: Sampling,
) -> Result<Agreement, radarloc_core::Error> {
    let lut = lut_for(*scan.geometry(), grid)?;
    let core = convert(&lut, scan, crossover)?;
    let reference = polar_to_cartesian_u8(scan, &grid, crossover, sampling);
    Ok(Agreement::of(&core.image, &reference))
}

/// Simple statistics of a Cartesian image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageSummary {
    /// Mean pixel value.
    pub mean: f64,
    /// 99th percentile.
    pub p99: u8,
    /// Largest value.
    pub max: u8,
    /// Share of non-zero pixels.
    pub nonzero_share: f64,
}

impl ImageSummary {
    /// Summarises `image`.
    pub fn of(image: &[u8]) -> Self {
        let mut histogram = [0usize; 256];
        for &p in image {
            histogram[usize::from(p)] += 1;
        }
        let n = image.len().max(1);
        let mut seen = 0;
        let mut p99 = 0;
        for (v, &count) in histogram.iter().enumerate() {
            seen += count;
            if seen * 100 >= n * 99 {
                p99 = v as u8;
                break;
            }
        }
        Self {
            mean: image.iter().map(|&p| f64::from(p)).sum::<f64>() / n as f64,
            p99,
            max: image.iter().copied().max().unwrap_or(0),
            nonzero_share: (n - histogram[0]) as f64 / n as f64,
        }
    }
}

/// The network input for `cfg` from `scan`: the core's front end on the
/// model's grid, crossover on (what the target computes).
pub fn model_input(
    cfg: &radarloc_core::model::ModelConfig,
    scan: &RadarScan,
) -> Result<Vec<u8>, radarloc_core::Error> {
    let lut = lut_for(*scan.geometry(), cfg.input)?;
    Ok(convert(&lut, scan, true)?.image)
}
