//! The reference of the polar→Cartesian front end: the Oxford SDK's
//! `radar_polar_to_cartesian`, one pixel at a time over the whole grid, in
//! the SDK's own float32 arithmetic (ARCHITECTURE.md §3, `docs/frontend.md`) —
//! written from the SDK's description, deliberately not sharing code with
//! the core (which uses symmetry and a fixed-point table).

use radarloc_core::CartesianGrid;

use crate::dataset::oxford::RadarScan;

/// How the reference places its samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// As the SDK's OpenCV `remap` does: coordinates rounded (half to even)
    /// to 1/32 pixel, float32 bilinear interpolation.
    OpenCv,
    /// Exact bilinear interpolation at the unrounded coordinates.
    Exact,
}

/// numpy's `linspace(−m, m, W, dtype=float32)`: computed in f64, cast.
fn sdk_coords(grid: &CartesianGrid) -> Vec<f32> {
    let w = usize::from(grid.width);
    let r = grid.resolution_m;
    let m = if w % 2 == 0 {
        (w as f64 / 2.0 - 0.5) * r
    } else {
        (w / 2) as f64 * r
    };
    if w == 1 {
        return vec![0.0];
    }
    let step = (m - -m) / (w - 1) as f64;
    (0..w)
        .map(|k| if k + 1 == w { m } else { k as f64 * step + -m })
        .map(|v| v as f32)
        .collect()
}

/// The SDK's sample coordinates `(u, v)` of every pixel (row-major),
/// unrounded, in its float32 arithmetic: `u` in range bins, `v` in rows of
/// the (crossover-extended, with `crossover`) polar image.
pub fn sdk_coordinates(scan: &RadarScan, grid: &CartesianGrid, crossover: bool) -> Vec<(f32, f32)> {
    let g = scan.geometry();
    // SDK: azimuths = (encoder / size · 2 · π) in f64, cast to float32.
    let az = |k: u16| -> f32 {
        let encoder = scan.row(k).map_or(0.0, |r| f64::from(r.encoder));
        (encoder / f64::from(g.encoder_size) * 2.0 * std::f64::consts::PI) as f32
    };
    let (a0, a1) = (az(0), az(1));
    let step = a1 - a0;
    let res = g.range_resolution_m as f32;
    let two_pi = (2.0 * std::f64::consts::PI) as f32;
    let coords = sdk_coords(grid);
    let mut out = Vec::with_capacity(coords.len() * coords.len());
    for &ci in &coords {
        let x: f32 = -ci; // X = −coords: row 0 looks forward
        for &y in &coords {
            let rho = (y * y + x * x).sqrt();
            let mut theta = (f64::from(y).atan2(f64::from(x))) as f32;
            if theta < 0.0 {
                theta += two_pi;
            }
            let u = ((rho - res / 2.0) / res).max(0.0);
            let mut v = (theta - a0) / step;
            if crossover {
                v += 1.0;
            }
            out.push((u, v));
        }
    }
    out
}

/// The Cartesian image of `scan` in u8 power units, before rounding: the
/// SDK's `radar_polar_to_cartesian` ([`sdk_coordinates`]), sampled as
/// OpenCV's `remap` does (coordinates rounded to 1/32, the float32
/// bilinear sum of `data / 255` in OpenCV's order, times 255), or exactly
/// bilinearly at the unrounded coordinates (`Exact`, in f64).
pub fn polar_to_cartesian(
    scan: &RadarScan,
    grid: &CartesianGrid,
    crossover: bool,
    sampling: Sampling,
) -> Vec<f64> {
    let rows: Vec<&[u8]> = scan.rows().map(|r| r.power).collect();
    let n = rows.len() as i64;
    // Data row `v` of the (crossover-extended) polar image, or None outside it.
    let row = |v: i64| -> Option<&[u8]> {
        let k = if crossover {
            match v {
                0 => n - 1,
                v if v == n + 1 => 0,
                v => v - 1,
            }
        } else {
            v
        };
        (0..n).contains(&k).then(|| rows[k as usize])
    };
    let pixel = |v: i64, u: i64| -> f64 {
        match row(v) {
            Some(r) if (0..r.len() as i64).contains(&u) => f64::from(r[u as usize]),
            _ => 0.0,
        }
    };
    let pixel32 = |v: i64, u: i64| -> f32 { (pixel(v, u) as f32) / 255.0 };
    sdk_coordinates(scan, grid, crossover)
        .into_iter()
        .map(|(u, v)| match sampling {
            Sampling::OpenCv => {
                // cvRound(32·x) (half to even, exact in f32), then OpenCV's
                // float bilinear in its order on data / 255.
                let (uq, vq) = ((u * 32.0).round_ties_even(), (v * 32.0).round_ties_even());
                let (u0, v0) = ((uq / 32.0).floor(), (vq / 32.0).floor());
                let (bx, by) = ((uq - 32.0 * u0) / 32.0, (vq - 32.0 * v0) / 32.0);
                let (ax, ay) = (1.0 - bx, 1.0 - by);
                let (u0, v0) = (u0 as i64, v0 as i64);
                let t: f32 = pixel32(v0, u0) * (ay * ax)
                    + pixel32(v0, u0 + 1) * (ay * bx)
                    + pixel32(v0 + 1, u0) * (by * ax)
                    + pixel32(v0 + 1, u0 + 1) * (by * bx);
                f64::from(255.0 * t)
            }
            Sampling::Exact => {
                let (u, v) = (f64::from(u), f64::from(v));
                let (u0, v0) = (u.floor(), v.floor());
                let (fu, fv) = (u - u0, v - v0);
                let (u0, v0) = (u0 as i64, v0 as i64);
                (1.0 - fv) * ((1.0 - fu) * pixel(v0, u0) + fu * pixel(v0, u0 + 1))
                    + fv * ((1.0 - fu) * pixel(v0 + 1, u0) + fu * pixel(v0 + 1, u0 + 1))
            }
        })
        .collect()
}

/// Units in the last place between `32·c` and the nearest 1/32-rounding
/// boundary (a half-integer of `32·c`), in float32 ULPs of `c`: how close a
/// coordinate is to rounding the other way.
pub fn ulps_from_rounding_boundary(c: f32) -> f32 {
    let scaled = c * 32.0;
    let boundary = scaled.floor() + 0.5;
    let ulp = (f32::from_bits(c.abs().to_bits() + 1) - c.abs()) * 32.0;
    (scaled - boundary).abs() / ulp
}

/// The reference image rounded to u8 (half to even, as `rint` rounds the
/// SDK's float output; saturating).
pub fn polar_to_cartesian_u8(
    scan: &RadarScan,
    grid: &CartesianGrid,
    crossover: bool,
    sampling: Sampling,
) -> Vec<u8> {
    polar_to_cartesian(scan, grid, crossover, sampling)
        .into_iter()
        .map(|v| v.round_ties_even().clamp(0.0, 255.0) as u8)
        .collect()
}
