//! Odometry that is honest: a noise model for the simulator's exact
//! scan-to-scan odometry, and the per-step covariance a filter should
//! assume for it.
//!
//! The simulator composes `gt/radar_odometry.csv` from the INS (exact to
//! 0.12 mm), far better than any odometry a car has. [`OdometryNoise`]
//! degrades it the way real units err:
//!
//! - a **scale error** per traversal (tyre radius, pressure, load; drawn
//!   once from N(0, `scale_sigma`));
//! - a **yaw-rate bias** (drawn once from N(0, `yaw_bias_dps`)) that
//!   **random-walks** by `yaw_bias_walk_dps_per_sqrt_s` · √dt each step;
//! - **per-step white noise**: forward `step_fraction`·|dx| + `step_m`,
//!   lateral `lateral_m` (wheels do not observe side slip), yaw `yaw_step_deg`.
//!
//! Two presets, with the figures chosen from what such units achieve:
//!
//! | preset | scale | yaw bias | bias walk | forward | lateral | yaw/step |
//! | --- | --- | --- | --- | --- | --- | --- |
//! | `wheel-gyro` | 1 % | 0.1 °/s | 0.01 °/s/√s | 0.5 % + 1 cm | 2 cm | 0.05° |
//! | `radar` | 0.5 % | 0 | 0 | 2 % + 5 cm | 5 cm | 0.2° |
//!
//! `wheel-gyro` is a car's wheel-speed sensors (ABS ticks; 1 % scale is a
//! few millimetres of tyre radius) and an automotive MEMS yaw-rate sensor
//! (0.1 °/s uncalibrated bias, the range data sheets give before
//! standstill calibration). `radar` is a scan-matching radar odometry
//! pipeline (drift of the order of 2 % of distance travelled, no gyro
//! bias but noisier yaw per scan), as reported for the Oxford Radar
//! RobotCar dataset.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::dataset::oxford::{wrap_angle, OdometryRecord};

/// The noise an odometry unit adds to each scan-to-scan increment.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct OdometryNoise {
    /// σ of the per-traversal scale error (fraction).
    pub scale_sigma: f64,
    /// σ of the initial yaw-rate bias, °/s.
    pub yaw_bias_dps: f64,
    /// Random walk of the yaw-rate bias, °/s per √s.
    pub yaw_bias_walk_dps_per_sqrt_s: f64,
    /// Forward noise σ as a fraction of the step.
    pub step_fraction: f64,
    /// Forward noise σ floor, m.
    pub step_m: f64,
    /// Lateral noise σ, m.
    pub lateral_m: f64,
    /// Yaw noise σ per step, °.
    pub yaw_step_deg: f64,
}

impl OdometryNoise {
    /// Exact odometry.
    pub const NONE: Self = Self {
        scale_sigma: 0.0,
        yaw_bias_dps: 0.0,
        yaw_bias_walk_dps_per_sqrt_s: 0.0,
        step_fraction: 0.0,
        step_m: 0.0,
        lateral_m: 0.0,
        yaw_step_deg: 0.0,
    };
    /// Wheel odometry and an automotive MEMS gyro (the default).
    pub const WHEEL_GYRO: Self = Self {
        scale_sigma: 0.01,
        yaw_bias_dps: 0.1,
        yaw_bias_walk_dps_per_sqrt_s: 0.01,
        step_fraction: 0.005,
        step_m: 0.01,
        lateral_m: 0.02,
        yaw_step_deg: 0.05,
    };
    /// A radar scan-matching odometry pipeline.
    pub const RADAR: Self = Self {
        scale_sigma: 0.005,
        yaw_bias_dps: 0.0,
        yaw_bias_walk_dps_per_sqrt_s: 0.0,
        step_fraction: 0.02,
        step_m: 0.05,
        lateral_m: 0.05,
        yaw_step_deg: 0.2,
    };

    /// The preset called `name` (`none`, `wheel-gyro`, `radar`).
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "none" => Some(Self::NONE),
            "wheel-gyro" => Some(Self::WHEEL_GYRO),
            "radar" => Some(Self::RADAR),
            _ => None,
        }
    }

    /// Preset names.
    pub const PRESETS: [&'static str; 3] = ["none", "wheel-gyro", "radar"];

    /// `records` (consecutive scan-to-scan increments, in time order) with
    /// this noise, reproducibly from `seed`.
    pub fn apply(&self, records: &[OdometryRecord], seed: u64) -> Vec<OdometryRecord> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut normal = move || -> f64 { rng.sample(StandardNormal) };
        let scale = 1.0 + self.scale_sigma * normal();
        let mut bias = (self.yaw_bias_dps * normal()).to_radians();
        records
            .iter()
            .map(|r| {
                let dt = (r.source_timestamp - r.destination_timestamp).abs() as f64 * 1e-6;
                bias += (self.yaw_bias_walk_dps_per_sqrt_s * dt.sqrt() * normal()).to_radians();
                let forward = self.step_fraction * r.x.abs() + self.step_m;
                OdometryRecord {
                    x: r.x * scale + forward * normal(),
                    y: r.y + self.lateral_m * normal(),
                    yaw: wrap_angle(r.yaw + bias * dt + self.yaw_step_deg.to_radians() * normal()),
                    ..r.clone()
                }
            })
            .collect()
    }

    /// The covariance (forward m², right m², yaw rad²) a filter should give
    /// the increment `r` under this model: the white terms plus the scale
    /// and bias terms as if white (their 1-σ effect on this step).
    pub fn covariance(&self, r: &OdometryRecord) -> [[f32; 3]; 3] {
        let dt = (r.source_timestamp - r.destination_timestamp).abs() as f64 * 1e-6;
        let fwd = self.step_fraction * r.x.abs() + self.step_m + self.scale_sigma * r.x.abs();
        let yaw = self.yaw_step_deg.to_radians() + self.yaw_bias_dps.to_radians() * dt;
        let v = [fwd * fwd, self.lateral_m * self.lateral_m, yaw * yaw].map(|v| v as f32);
        [[v[0], 0.0, 0.0], [0.0, v[1], 0.0], [0.0, 0.0, v[2]]]
    }
}

/// The increment from scan `from` to scan `to` (UNIX µs, `from` < `to`):
/// the consecutive records between them composed on SE(2) (x forward,
/// y right, yaw), with the summed time. `None` if a link is missing.
pub fn compose(records: &[OdometryRecord], from: i64, to: i64) -> Option<OdometryRecord> {
    let start = records
        .iter()
        .position(|r| r.destination_timestamp == from)?;
    let (mut x, mut y, mut yaw) = (0.0f64, 0.0f64, 0.0f64);
    let mut at = from;
    for r in records.get(start..)? {
        if at == to {
            break;
        }
        if r.destination_timestamp != at {
            return None;
        }
        let (s, c) = yaw.sin_cos();
        x += c * r.x - s * r.y;
        y += s * r.x + c * r.y;
        yaw = wrap_angle(yaw + r.yaw);
        at = r.source_timestamp;
    }
    (at == to).then_some(OdometryRecord {
        source_timestamp: to,
        destination_timestamp: from,
        x,
        y,
        z: 0.0,
        roll: 0.0,
        pitch: 0.0,
        yaw,
        source_radar_timestamp: to,
        destination_radar_timestamp: from,
    })
}

/// 64-bit FNV-1a of a sequence name: its odometry-noise seed, the same in
/// `pack` and `eval --filter`.
pub fn seed_of(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn straight(n: usize, step: f64) -> Vec<OdometryRecord> {
        (0..n as i64)
            .map(|i| OdometryRecord {
                source_timestamp: (i + 1) * 250_000,
                destination_timestamp: i * 250_000,
                x: step,
                y: 0.0,
                z: 0.0,
                roll: 0.0,
                pitch: 0.0,
                yaw: 0.0,
                source_radar_timestamp: (i + 1) * 250_000,
                destination_radar_timestamp: i * 250_000,
            })
            .collect()
    }

    #[test]
    fn no_noise_is_exact_and_noise_is_reproducible_and_sized() {
        let r = straight(4000, 2.5);
        assert_eq!(OdometryNoise::NONE.apply(&r, 7), r);
        let a = OdometryNoise::WHEEL_GYRO.apply(&r, 7);
        assert_eq!(a, OdometryNoise::WHEEL_GYRO.apply(&r, 7));
        assert_ne!(a, OdometryNoise::WHEEL_GYRO.apply(&r, 8));
        // 10 km: the distance error is dominated by the scale error
        // (1 % σ, so almost surely below 4 %), the heading wanders.
        let d: f64 = a.iter().map(|r| r.x).sum();
        assert!((d / 10_000.0 - 1.0).abs() < 0.04, "{d}");
        let lateral: Vec<f64> = a.iter().map(|r| r.y).collect();
        let rms = (lateral.iter().map(|v| v * v).sum::<f64>() / lateral.len() as f64).sqrt();
        assert!((rms - 0.02).abs() < 0.002, "{rms}");
        let heading: f64 = a.iter().map(|r| r.yaw).sum();
        assert!(heading.abs() > 1e-4 && heading.abs() < 1.0, "{heading}");
    }

    #[test]
    fn compose_chains_increments_and_needs_every_link() {
        let mut r = straight(3, 1.0);
        r[1].yaw = std::f64::consts::FRAC_PI_2;
        let c = compose(&r, 0, 750_000).unwrap();
        // 1 m forward, 1 m forward then turn left... right (yaw +90° turns right), 1 m.
        assert!(
            (c.x - 2.0).abs() < 1e-12 && (c.y - 1.0).abs() < 1e-12,
            "{c:?}"
        );
        assert!((c.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(compose(&r, 0, 600_000).is_none());
        r.remove(1);
        assert!(compose(&r, 0, 750_000).is_none());
    }

    #[test]
    fn covariance_grows_with_the_step() {
        let r = straight(2, 1.0);
        let mut big = r[0].clone();
        big.x = 10.0;
        let (a, b) = (
            OdometryNoise::WHEEL_GYRO.covariance(&r[0]),
            OdometryNoise::WHEEL_GYRO.covariance(&big),
        );
        assert!(b[0][0] > a[0][0] && a[0][0] > 0.0 && a[1][1] > 0.0 && a[2][2] > 0.0);
    }
}

/// The noisy odometry file a simulated sequence gets beside the exact one.
pub const NOISY_ODOMETRY: &str = "gt/radar_odometry_noisy.csv";

/// Writes `dir`'s odometry with `noise` (seeded by the sequence name, as
/// `eval --filter` draws it) to [`NOISY_ODOMETRY`], and the model's
/// parameters to `gt/odometry_noise.json`. Returns the records written.
pub fn write_noisy(
    dir: &std::path::Path,
    noise: &OdometryNoise,
) -> Result<usize, crate::dataset::oxford::OxfordError> {
    use crate::dataset::oxford::{write_csv, OxfordError, Sequence, RADAR};
    let seq = Sequence::open(dir, RADAR)?;
    let exact = seq.odometry().ok_or_else(|| {
        OxfordError::io(
            dir,
            std::io::Error::new(std::io::ErrorKind::NotFound, "no gt/radar_odometry.csv"),
        )
    })?;
    let noisy = noise.apply(exact, seed_of(&seq.name()));
    write_csv(&dir.join(NOISY_ODOMETRY), &noisy)?;
    let json = serde_json::to_string_pretty(noise).unwrap_or_default();
    std::fs::write(dir.join("gt/odometry_noise.json"), json)
        .map_err(|e| OxfordError::io(dir, e))?;
    Ok(noisy.len())
}

#[cfg(test)]
mod file_tests {
    use super::*;
    use crate::dataset::oxford::{read_csv, Sequence, RADAR};

    /// The file `simulate --odometry-noise` writes is what `eval --filter` draws.
    #[test]
    fn the_noisy_file_is_the_noise_eval_applies() {
        let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../fixtures/sim/2019-01-10-13-30-44");
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("2019-01-10-13-30-44");
        for sub in ["", "gt", "radar"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
            for e in std::fs::read_dir(src.join(sub)).unwrap() {
                let e = e.unwrap();
                if e.file_type().unwrap().is_file() {
                    std::fs::copy(e.path(), dir.join(sub).join(e.file_name())).unwrap();
                }
            }
        }
        let n = write_noisy(&dir, &OdometryNoise::WHEEL_GYRO).unwrap();
        let seq = Sequence::open(&dir, RADAR).unwrap();
        let exact = seq.odometry().unwrap();
        assert_eq!(n, exact.len());
        let written: Vec<OdometryRecord> = read_csv(&dir.join(NOISY_ODOMETRY)).unwrap();
        let drawn = OdometryNoise::WHEEL_GYRO.apply(exact, seed_of("2019-01-10-13-30-44"));
        assert_eq!(written, drawn);
        assert_ne!(written.as_slice(), exact);
    }
}
