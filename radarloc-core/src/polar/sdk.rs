//! The Oxford SDK's sample coordinates, in its own float32 arithmetic.
//!
//! `radar_polar_to_cartesian` (SDK `python/radar.py`) computes every
//! coordinate in numpy float32; the table builder reproduces each
//! operation, in the same order, so that its 1/32-px coordinates are the
//! SDK's own:
//!
//! - pixel coordinate `k`: `np.linspace(−m, m, W, dtype=float32)`, which
//!   numpy evaluates in f64 as `k·step + (−m)` (the last one `m` exactly)
//!   and casts; `m = (W/2 − ½)·r` for even `W`, `(W div 2)·r` for odd;
//! - the pixel at row `i`, column `j` has `x = −coord(i)` (forward, up the
//!   image), `y = coord(j)`; so the centre pixel of an odd grid is
//!   `atan2(+0, −0) = π`: it samples the azimuth behind the car;
//! - `ρ = sqrt(y² + x²)`, `θ = atan2(y, x)`, `+ f32(2π)` where negative;
//! - azimuths `f32(encoder / size · 2 · π)` (f64, then cast), resolution
//!   `f32(0.0432)`; `u = (ρ − res/2) / res` clamped at 0,
//!   `v = (θ − az₀) / (az₁ − az₀)`, `+ 1` in the crossover layout (the
//!   SDK's default; that float32 addition rounds for about one coordinate
//!   in 50 000, which then differs by 1/32 between the two layouts: the
//!   table carries those as exceptions of one layout);
//! - OpenCV's `remap` rounds `32·u`, `32·v` half to even.
//!
//! `atan2` is taken correctly rounded (f64 `atan2`, rounded once to f32).
//! numpy's own float32 `arctan2` is not: on AVX-512 machines its SIMD path
//! is up to 3 ULP off, which moves about 1 in 10 000 coordinates across a
//! 1/32 boundary. The SDK's output is CPU-dependent at that level; this is
//! the CPU-independent value.
//!
//! Compiled into `build.rs` too: depends on `core`, `libm` and
//! [`crate::geometry`] only.

use crate::geometry::{CartesianGrid, ScanGeometry};

/// Fractional bits of OpenCV's remap coordinates (`INTER_BITS`).
const Q5_SCALE: f32 = 32.0;

/// Pixel coordinate `k` (metres, the SDK's float32 `linspace`).
pub(crate) fn coord(grid: &CartesianGrid, k: u16) -> f32 {
    let w = grid.width;
    let r = grid.resolution_m;
    let m = if w.is_multiple_of(2) {
        (f64::from(w) / 2.0 - 0.5) * r
    } else {
        f64::from(w / 2) * r
    };
    if w == 1 {
        // numpy: div = 0, so linspace returns 0·Δ + (−0) = +0.
        return 0.0;
    }
    if k + 1 == w {
        return m as f32;
    }
    let step = (m - -m) / f64::from(w - 1);
    (f64::from(k) * step + -m) as f32
}

/// `(x, y)` in metres (float32) of the pixel at `row`, `col`.
pub(crate) fn pixel_xy(grid: &CartesianGrid, row: u16, col: u16) -> (f32, f32) {
    (-coord(grid, row), coord(grid, col))
}

/// The per-scan constants of the SDK's coordinate arithmetic.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SdkAxes {
    az0: f32,
    step: f32,
    res: f32,
    half_res: f32,
}

impl SdkAxes {
    /// The constants for `geometry`'s nominal first two azimuths.
    pub(crate) fn of(geometry: &ScanGeometry) -> Self {
        let azimuth = |encoder: u32| -> f32 {
            (f64::from(encoder) / f64::from(geometry.encoder_size) * 2.0 * core::f64::consts::PI)
                as f32
        };
        let e0 = u32::from(geometry.first_encoder);
        let az0 = azimuth(e0);
        let az1 = azimuth(e0 + u32::from(geometry.encoder_step));
        let res = geometry.range_resolution_m as f32;
        Self {
            az0,
            step: az1 - az0,
            res,
            half_res: res / 2.0,
        }
    }

    /// Range coordinate `u` in 1/32 bins (`round(32·max(0, (ρ − res/2)/res))`).
    pub(crate) fn range_q5(&self, x: f32, y: f32) -> f64 {
        let rho = libm::sqrtf(y * y + x * x);
        let u = (rho - self.half_res) / self.res;
        f64::from(libm::rintf(if u < 0.0 { 0.0 } else { u } * Q5_SCALE))
    }

    /// Azimuth coordinate `v` in 1/32 rows, row 0 at the first azimuth
    /// (with `crossover`, the SDK's coordinate minus the one row it prepends).
    pub(crate) fn azimuth_q5(&self, x: f32, y: f32, crossover: bool) -> f64 {
        let mut theta = libm::atan2(f64::from(y), f64::from(x)) as f32;
        if theta < 0.0 {
            theta += (2.0 * core::f64::consts::PI) as f32;
        }
        let v = (theta - self.az0) / self.step;
        if crossover {
            f64::from(libm::rintf((v + 1.0) * Q5_SCALE)) - f64::from(Q5_SCALE)
        } else {
            f64::from(libm::rintf(v * Q5_SCALE))
        }
    }
}
