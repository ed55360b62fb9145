//! The front end as the host uses it: the core's converter with the right
//! table for a grid, and how its images compare with the float reference.

use std::time::{Duration, Instant};

use radarloc_core::polar::{builtin, polar_to_cartesian, LutEntry, PolarLut, TurnReport};
use radarloc_core::{CartesianGrid, ScanGeometry};

use crate::dataset::oxford::RadarScan;
use crate::reference::cartesian::{polar_to_cartesian_u8, Sampling};

/// Tables built for grids that are not built in, each once per process.
type BuiltTables = Vec<(ScanGeometry, CartesianGrid, PolarLut<'static>)>;

/// The built-in table for `grid` if there is one, else the one built for
/// this geometry and grid: built on the first call and kept in a
/// process-wide cache, so a table's storage is allocated once per distinct
/// grid however often it is asked for (a host tool uses a handful).
pub fn lut_for(
    geometry: ScanGeometry,
    grid: CartesianGrid,
) -> Result<PolarLut<'static>, radarloc_core::Error> {
    static BUILT: std::sync::Mutex<BuiltTables> = std::sync::Mutex::new(Vec::new());
    if let Some(lut) = builtin::find(&geometry, &grid) {
        return Ok(*lut);
    }
    // A poisoned lock still holds valid tables: each is pushed whole.
    let mut built = BUILT
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some((_, _, lut)) = built.iter().find(|(g, c, _)| *g == geometry && *c == grid) {
        return Ok(*lut);
    }
    let mut storage = vec![LutEntry::ZERO; PolarLut::capacity_for(&grid)];
    // Built into owned storage first: a grid the core refuses leaks nothing.
    PolarLut::build(geometry, grid, &mut storage)?;
    let lut = PolarLut::build(geometry, grid, storage.leak())?;
    built.push((geometry, grid, lut));
    Ok(lut)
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

impl Converted {
    /// "nominal", or how many rows were off-encoder, invalid or out of
    /// time order.
    pub fn rows_summary(&self) -> String {
        let r = &self.report;
        if r.is_nominal() {
            "nominal".to_string()
        } else {
            format!(
                "{} off-encoder, {} invalid, {} out of time order",
                r.encoder_mismatch.len(),
                r.invalid.len(),
                r.time_regression.len()
            )
        }
    }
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

/// One pixel where the core and the SDK differ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelDiff {
    /// Image row (0 = forward).
    pub row: usize,
    /// Image column.
    pub col: usize,
    /// The core's value.
    pub core: u8,
    /// The SDK's value as u8 (`clip(rint(255·x))`).
    pub sdk: u8,
    /// How close the SDK's coordinates (as this machine computes them) sit
    /// to a 1/32 rounding boundary, in float32 ULPs (the nearer of u and v).
    pub boundary_ulps: f32,
}

/// A conversion against the SDK's own float output.
#[derive(Clone, Debug, PartialEq)]
pub struct SdkComparison {
    /// Identical pixels, largest |difference|.
    pub agreement: Agreement,
    /// Pixels more than 1 LSB apart.
    pub over_one_lsb: usize,
    /// The centre pixel of an odd grid: (core, SDK).
    pub centre: Option<(u8, u8)>,
    /// Every pixel more than 1 LSB apart, then the largest others, largest first (at most 20 in all).
    pub largest: Vec<PixelDiff>,
}

/// The u8 image of an SDK output: `clip(rint(255·x), 0, 255)`.
pub fn sdk_to_u8(values: &[f32]) -> Vec<u8> {
    values
        .iter()
        .map(|&x| (255.0 * x).round_ties_even().clamp(0.0, 255.0) as u8)
        .collect()
}

/// Reads an SDK output file: `W × W` little-endian float32, row-major.
pub fn read_sdk_f32(path: &std::path::Path, width: u16) -> Result<Vec<f32>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let expected = 4 * usize::from(width) * usize::from(width);
    if bytes.len() != expected {
        return Err(format!(
            "{}: {} bytes, expected {expected} ({width} × {width} float32)",
            path.display(),
            bytes.len()
        ));
    }
    Ok(bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}

/// The core's conversion of `scan` against `sdk`, the SDK's float output
/// for it on `grid`.
pub fn compare_with_sdk(
    scan: &RadarScan,
    grid: CartesianGrid,
    crossover: bool,
    sdk: &[f32],
) -> Result<SdkComparison, radarloc_core::Error> {
    let lut = lut_for(*scan.geometry(), grid)?;
    let core = convert(&lut, scan, crossover)?.image;
    let sdk = sdk_to_u8(sdk);
    let w = usize::from(grid.width);
    let coords = crate::reference::cartesian::sdk_coordinates(scan, &grid, crossover);
    let mut diffs: Vec<PixelDiff> = core
        .iter()
        .zip(&sdk)
        .enumerate()
        .filter(|(_, (a, b))| a != b)
        .map(|(i, (&c, &s))| {
            let (u, v) = coords.get(i).copied().unwrap_or_default();
            PixelDiff {
                row: i / w,
                col: i % w,
                core: c,
                sdk: s,
                boundary_ulps: crate::reference::cartesian::ulps_from_rounding_boundary(u)
                    .min(crate::reference::cartesian::ulps_from_rounding_boundary(v)),
            }
        })
        .collect();
    diffs.sort_by_key(|d| std::cmp::Reverse(d.core.abs_diff(d.sdk)));
    let over_one_lsb = diffs.iter().filter(|d| d.core.abs_diff(d.sdk) > 1).count();
    diffs.truncate(over_one_lsb.max(20));
    let centre = (w % 2 == 1).then(|| {
        let c = (w / 2) * w + w / 2;
        (core[c], sdk[c])
    });
    Ok(SdkComparison {
        agreement: Agreement::of(&core, &sdk),
        over_one_lsb,
        centre,
        largest: diffs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_custom_grid_is_built_once_and_shared() {
        let grid = CartesianGrid::new(48, 1.25);
        let a = lut_for(ScanGeometry::CTS350X, grid).unwrap();
        let b = lut_for(ScanGeometry::CTS350X, grid).unwrap();
        assert!(std::ptr::eq(a.entries(), b.entries()), "the cached table");
        let other = lut_for(ScanGeometry::CTS350X, CartesianGrid::new(48, 1.5)).unwrap();
        assert!(!std::ptr::eq(a.entries(), other.entries()));
        // A built-in grid is the built-in table.
        let builtin = lut_for(ScanGeometry::CTS350X, CartesianGrid::new(256, 0.5)).unwrap();
        assert!(std::ptr::eq(
            builtin.entries(),
            builtin::GRID_256_0_5.entries()
        ));
    }
}
