//! The float reference of the polar→Cartesian front end: f64, one pixel at
//! a time, written from DESIGN §3 and the Oxford SDK's
//! `radar_polar_to_cartesian` — deliberately not sharing code with the core.

use std::f64::consts::TAU;

use radarloc_core::CartesianGrid;

use crate::oxford::RadarScan;

/// How the reference places its samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// As the SDK's OpenCV `remap` does: coordinates rounded (half to even)
    /// to 1/32 pixel before bilinear interpolation.
    OpenCv,
    /// Exact bilinear interpolation at the unrounded coordinates.
    Exact,
}

/// The Cartesian image of `scan` in u8 power units, before rounding.
pub fn polar_to_cartesian_f64(
    scan: &RadarScan,
    grid: &CartesianGrid,
    crossover: bool,
    sampling: Sampling,
) -> Vec<f64> {
    let g = scan.geometry();
    let rows: Vec<&[u8]> = scan.rows().map(|r| r.power).collect();
    let n = rows.len() as i64;
    let encoder = |k: u16| scan.row(k).map_or(0.0, |r| f64::from(r.encoder));
    // SDK: azimuths = encoder·2π/size; θ₀ = azimuths[0], Δθ = azimuths[1] − azimuths[0].
    let a0 = encoder(0) * TAU / f64::from(g.encoder_size);
    let a1 = encoder(1) * TAU / f64::from(g.encoder_size);
    let step = a1 - a0;
    let rb = g.range_resolution_m;
    let w = usize::from(grid.width);
    let r = grid.resolution_m;
    let c = (w as f64 - 1.0) / 2.0;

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

    let mut out = Vec::with_capacity(w * w);
    for i in 0..w {
        let x = (c - i as f64) * r;
        for j in 0..w {
            let y = (j as f64 - c) * r;
            let rho = (x * x + y * y).sqrt();
            let mut theta = y.atan2(x);
            if theta < 0.0 {
                theta += TAU;
            }
            let mut u = (rho - rb / 2.0) / rb;
            if u < 0.0 {
                u = 0.0;
            }
            let mut v = (theta - a0) / step;
            if crossover {
                v += 1.0;
            }
            if sampling == Sampling::OpenCv {
                u = (u * 32.0).round_ties_even() / 32.0;
                v = (v * 32.0).round_ties_even() / 32.0;
            }
            let (u0, v0) = (u.floor(), v.floor());
            let (fu, fv) = (u - u0, v - v0);
            let (u0, v0) = (u0 as i64, v0 as i64);
            let value = (1.0 - fv) * ((1.0 - fu) * pixel(v0, u0) + fu * pixel(v0, u0 + 1))
                + fv * ((1.0 - fu) * pixel(v0 + 1, u0) + fu * pixel(v0 + 1, u0 + 1));
            out.push(value);
        }
    }
    out
}

/// The reference image rounded to u8 (half away from zero, saturating).
pub fn polar_to_cartesian_u8(
    scan: &RadarScan,
    grid: &CartesianGrid,
    crossover: bool,
    sampling: Sampling,
) -> Vec<u8> {
    polar_to_cartesian_f64(scan, grid, crossover, sampling)
        .into_iter()
        .map(|v| v.round().clamp(0.0, 255.0) as u8)
        .collect()
}
