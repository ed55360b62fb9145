//! What the sensor adds on top of the scene (simulator `v2`): scattering
//! that changes with the viewing angle, interference from other radars,
//! a receiver gain that differs per traversal, and encoder jitter. Motion
//! distortion (each azimuth seen from the pose at its own time) and
//! saturation are in the sensor model of both versions ([`super::radar`]).
//!
//! The per-traversal state ([`SensorDay`]) is drawn from the traversal's
//! seed; the per-scan draws (which azimuths are hit by interference, the
//! jitter of each azimuth) from the scan's seed with a stream of their
//! own, so the `v1` speckle sequence is untouched.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// The sensor's state on one traversal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SensorDay {
    /// Receiver gain offset, dB (added to every bin before saturation).
    pub gain_db: f64,
    /// Mean number of interference streaks a scan.
    pub interference_per_scan: f64,
    /// Standard deviation of each azimuth's true angle about its encoder
    /// count, degrees.
    pub encoder_jitter_deg: f64,
    /// Share (in amplitude) of a surface's texture that depends on the
    /// viewing angle; the rest is fixed to the surface.
    pub view_texture: f64,
    /// Amplitude reflection coefficient of the road for the two-ray
    /// ground bounce.
    pub ground_reflection: f64,
    /// Body pitch and roll about the car's static attitude (suspension:
    /// road roughness, braking, cornering), the antenna's fan beam tilting
    /// with it.
    pub body: BodyTilt,
}

/// Body pitch and roll as sums of sinusoids (the suspension's bounce and
/// pitch modes, 0.8–2.5 Hz): continuous in time, so azimuths of one sweep
/// see a smoothly changing tilt and scans 0.25 s apart partly different ones.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BodyTilt {
    /// Amplitudes, degrees (pitch ×3, roll ×3).
    pub amplitude_deg: [f64; 6],
    /// Frequencies, Hz.
    pub frequency_hz: [f64; 6],
    /// Phases, radians.
    pub phase: [f64; 6],
}

impl BodyTilt {
    /// No tilt (`v1`).
    pub const NONE: Self = Self {
        amplitude_deg: [0.0; 6],
        frequency_hz: [0.0; 6],
        phase: [0.0; 6],
    };

    /// (pitch, roll) at `t`, radians.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let term = |i: usize| {
            self.amplitude_deg[i].to_radians()
                * (std::f64::consts::TAU * self.frequency_hz[i] * t + self.phase[i]).sin()
        };
        (term(0) + term(1) + term(2), term(3) + term(4) + term(5))
    }

    /// The beam's elevation tilt at `t` for an azimuth `rel` radians
    /// clockwise from the car's forward axis.
    pub fn tilt(&self, t: f64, rel: f64) -> f64 {
        let (pitch, roll) = self.at(t);
        pitch * rel.cos() - roll * rel.sin()
    }
}

impl SensorDay {
    /// The `v1` sensor: none of these effects.
    pub const V1: Self = Self {
        gain_db: 0.0,
        interference_per_scan: 0.0,
        encoder_jitter_deg: 0.0,
        view_texture: 0.0,
        ground_reflection: 0.0,
        body: BodyTilt::NONE,
    };

    /// The sensor on traversal `seed`.
    pub fn draw(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5E_0507);
        Self {
            gain_db: rng.random_range(-GAIN_DB..GAIN_DB),
            // Most days see a few streaks; some days (another radar-equipped
            // vehicle nearby for a while) many.
            interference_per_scan: if rng.random_bool(0.25) {
                rng.random_range(2.0..6.0)
            } else {
                rng.random_range(0.0..1.0)
            },
            encoder_jitter_deg: ENCODER_JITTER_DEG,
            view_texture: VIEW_TEXTURE,
            ground_reflection: GROUND_REFLECTION,
            body: {
                let rms = BODY_TILT_RMS_DEG;
                // Three modes each for pitch and roll; each mode's amplitude
                // √(2/3)·rms so that each sum has the given RMS.
                let a = rms * (2.0f64 / 3.0).sqrt();
                let mut b = BodyTilt::NONE;
                for i in 0..6 {
                    b.amplitude_deg[i] = a * rng.random_range(0.6..1.4);
                    b.frequency_hz[i] = rng.random_range(0.8..2.5);
                    b.phase[i] = rng.random_range(0.0..std::f64::consts::TAU);
                }
                b
            },
        }
    }

    /// Whether any effect is on (a `v2` sensor).
    pub fn is_v1(&self) -> bool {
        *self == Self::V1
    }
}

/// Amplitude reflection coefficient of asphalt at grazing incidence.
pub const GROUND_REFLECTION: f64 = 0.5;

/// RMS body pitch (and roll) about the static attitude, degrees.
pub const BODY_TILT_RMS_DEG: f64 = 0.7;
/// Spread of the elevation of surface patches about the beam's axis,
/// ± degrees (their heights against their ranges).
pub const PATCH_ELEVATION_DEG: f64 = 1.2;
/// Two-way vertical beam width (FWHM) of the fan beam, degrees (CTS350-X:
/// 1.8° one way).
pub const BEAM_VERTICAL_DEG: f64 = 1.8;

/// Receiver gain spread between traversals, ± dB.
pub const GAIN_DB: f64 = 1.5;
/// Encoder jitter, degrees (σ): below one encoder count (0.064°), so the
/// reported count stays the nominal one.
pub const ENCODER_JITTER_DEG: f64 = 0.02;
/// Aspect-dependent share of the surface texture.
pub const VIEW_TEXTURE: f64 = 0.5;
/// Angular cell of the aspect-dependent texture, degrees.
pub const VIEW_CELL_DEG: f64 = 0.2;

/// One interference streak: azimuths `first..first + width`, bins from
/// `from_bin` outwards, `level_u` units above the receiver floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Streak {
    /// First azimuth.
    pub first: usize,
    /// Azimuths wide.
    pub width: usize,
    /// First range bin.
    pub from_bin: usize,
    /// Level above the floor, units (0.5 dB).
    pub level_u: f64,
}

/// The per-scan draws of a `v2` sensor.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanDraws {
    /// Interference streaks.
    pub streaks: Vec<Streak>,
    /// Each azimuth's angle error, radians.
    pub jitter_rad: Vec<f64>,
}

impl ScanDraws {
    /// Draws for a scan of `azimuths` × `bins` seeded by `seed`.
    pub fn draw(day: &SensorDay, seed: u64, azimuths: usize, bins: usize) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x1_27E2_FE2E);
        let mut streaks = Vec::new();
        // Poisson count by inversion (λ is small).
        let (mut k, mut p, u) = (0, (-day.interference_per_scan).exp(), rng.random::<f64>());
        let mut cdf = p;
        while u > cdf && k < 32 {
            k += 1;
            p *= day.interference_per_scan / f64::from(k);
            cdf += p;
        }
        for _ in 0..k {
            streaks.push(Streak {
                first: rng.random_range(0..azimuths),
                width: rng.random_range(1..=2),
                from_bin: rng.random_range(0..bins / 2),
                level_u: rng.random_range(8.0..30.0),
            });
        }
        let sigma = day.encoder_jitter_deg.to_radians();
        let jitter_rad = (0..azimuths)
            .map(|_| {
                // Box–Muller.
                let (u1, u2) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
                sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            })
            .collect();
        Self {
            streaks,
            jitter_rad,
        }
    }
}

/// Hash of a surface cell and a view cell to a uniform in [0, 1).
pub fn cell_uniform(i: i64, j: i64, v: i64) -> f64 {
    let mut h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (v as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 31;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 29;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Width, bins, of each of the three box filters whose cascade correlates
/// speckle along range (σ = √(3·(w² − 1)/12) = 3.5 bins ≈ 15 cm: the
/// range resolution of the windowed FFT, wider than the 4.32 cm bins).
pub const SPECKLE_BOX_BINS: usize = 7;

/// Speckle correlated along range, units (20·log10 of an Exp(1) power, as
/// [`super::radar`]'s white speckle): a complex white Gaussian per bin
/// smoothed by the range impulse response, then its power normalized to
/// mean 1, so that each bin is still Rayleigh-faded but neighbouring bins
/// fade together, as in the real scans (the shared sample's far-range
/// autocorrelation along range is 0.95 at one bin, 0.69 at four).
pub fn correlated_speckle(rng: &mut ChaCha8Rng, out: &mut [f32]) {
    use rand_distr::{Distribution, StandardNormal};
    let w = SPECKLE_BOX_BINS;
    let pad = 3 * (w - 1);
    let n = out.len() + pad;
    let mut re: Vec<f64> = (0..n).map(|_| StandardNormal.sample(rng)).collect();
    let mut im: Vec<f64> = (0..n).map(|_| StandardNormal.sample(rng)).collect();
    for v in [&mut re, &mut im] {
        for _ in 0..3 {
            box_filter(v, w);
        }
    }
    // E|z|² of the cascade: the sum of its squared taps (both parts).
    let norm = 2.0 * cascade_energy(w);
    for (k, o) in out.iter_mut().enumerate() {
        let (a, b) = (re[k], im[k]);
        let e = ((a * a + b * b) / norm).max(1e-6);
        *o = (20.0 * e.log10()) as f32;
    }
}

/// In place: v[i] = sum of v[i..i + w] (the last w − 1 become partial).
fn box_filter(v: &mut [f64], w: usize) {
    let mut sum: f64 = v.iter().take(w).sum();
    for i in 0..v.len() {
        let next = v.get(i + w).copied().unwrap_or(0.0);
        let cur = v[i];
        v[i] = sum;
        sum += next - cur;
    }
}

/// Σ h² of three cascaded boxes of width `w`.
fn cascade_energy(w: usize) -> f64 {
    let mut h = vec![0.0; 3 * w];
    h[0] = 1.0;
    // Causal impulse response: filter a reversed impulse.
    let mut r: Vec<f64> = h.iter().rev().copied().collect();
    for _ in 0..3 {
        box_filter(&mut r, w);
    }
    r.iter().map(|x| x * x).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::geom::{Kind, Material, Primitive, Shape, Vec2};
    use crate::sim::radar::{Condition, Radar, Scene};
    use crate::sim::scene::StaticIndex;

    fn scan(
        prims: Vec<Primitive>,
        sensor: &SensorDay,
        seed: u64,
    ) -> crate::dataset::oxford::RadarScan {
        let index = StaticIndex::new(prims);
        let scene = Scene {
            statics: &index,
            dynamic: &[],
        };
        Radar::default().scan_with(
            scene,
            &|_| [0.0; 6],
            0.0,
            1_000_000,
            Condition::Sun,
            seed,
            sensor,
        )
    }

    fn far_mean(scan: &crate::dataset::oxford::RadarScan) -> f64 {
        let (sum, n) = scan
            .rows()
            .flat_map(|r| {
                r.power[2000..3700]
                    .iter()
                    .map(|&v| f64::from(v))
                    .collect::<Vec<_>>()
            })
            .fold((0.0, 0.0), |(s, n), v| (s + v, n + 1.0));
        sum / n
    }

    #[test]
    fn correlated_speckle_is_rayleigh_per_bin_and_smooth_along_range() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut u = vec![0f32; 200_000];
        correlated_speckle(&mut rng, &mut u);
        // Power 10^(u/20) is Exp(1): mean 1, and P(E > 1) = e^-1.
        let e: Vec<f64> = u.iter().map(|&v| 10f64.powf(f64::from(v) / 20.0)).collect();
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        let above = e.iter().filter(|&&x| x > 1.0).count() as f64 / e.len() as f64;
        assert!((mean - 1.0).abs() < 0.03, "{mean}");
        assert!((above - (-1f64).exp()).abs() < 0.01, "{above}");
        let corr = |lag: usize| {
            let m = e.iter().sum::<f64>() / e.len() as f64;
            let v = e.iter().map(|x| (x - m).powi(2)).sum::<f64>();
            e.windows(lag + 1)
                .map(|w| (w[0] - m) * (w[lag] - m))
                .sum::<f64>()
                / v
        };
        assert!(corr(1) > 0.9, "{}", corr(1));
        assert!(corr(12) < 0.1, "{}", corr(12));
    }

    #[test]
    fn gain_shifts_the_whole_scan() {
        let up = SensorDay {
            gain_db: 1.5,
            ..SensorDay::draw(1)
        };
        let down = SensorDay {
            gain_db: -1.5,
            ..up
        };
        let (a, b) = (
            far_mean(&scan(vec![], &up, 4)),
            far_mean(&scan(vec![], &down, 4)),
        );
        // 3 dB = 6 units on every bin; the mean moves less, as the clamp
        // at 0 takes off much of the floor's low tail.
        assert!((3.0..6.5).contains(&(a - b)), "{a} {b}");
        let median = |s: &crate::dataset::oxford::RadarScan| {
            let mut v: Vec<u8> = s
                .rows()
                .flat_map(|r| r.power[2000..3700].to_vec())
                .collect();
            v.sort_unstable();
            f64::from(v[v.len() / 2])
        };
        let (ma, mb) = (
            median(&scan(vec![], &up, 4)),
            median(&scan(vec![], &down, 4)),
        );
        assert!((5.0..=7.0).contains(&(ma - mb)), "medians {ma} {mb}");
    }

    #[test]
    fn interference_draws_radial_streaks() {
        let day = SensorDay {
            interference_per_scan: 3.0,
            ..SensorDay::draw(1)
        };
        let counts: Vec<usize> = (0..200)
            .map(|s| ScanDraws::draw(&day, s, 400, 3768).streaks.len())
            .collect();
        let mean = counts.iter().sum::<usize>() as f64 / counts.len() as f64;
        assert!((mean - 3.0).abs() < 0.4, "Poisson mean {mean}");
        let quiet = SensorDay {
            interference_per_scan: 0.0,
            ..day
        };
        let seed = (0..200)
            .find(|&s| !ScanDraws::draw(&day, s, 400, 3768).streaks.is_empty())
            .unwrap();
        let streak = ScanDraws::draw(&day, seed, 400, 3768).streaks[0];
        let (with, without) = (scan(vec![], &day, seed), scan(vec![], &quiet, seed));
        let row_mean = |s: &crate::dataset::oxford::RadarScan| {
            let r = s.row(streak.first as u16).unwrap();
            r.power[streak.from_bin..]
                .iter()
                .map(|&v| f64::from(v))
                .sum::<f64>()
                / (r.power.len() - streak.from_bin) as f64
        };
        assert!(row_mean(&with) > row_mean(&without) + streak.level_u * 0.5);
    }

    #[test]
    fn jitter_body_tilt_and_view_texture_are_what_they_say() {
        let day = SensorDay::draw(9);
        let d = ScanDraws::draw(&day, 1, 400, 3768);
        let rms = (d.jitter_rad.iter().map(|j| j * j).sum::<f64>() / 400.0)
            .sqrt()
            .to_degrees();
        assert!((rms - ENCODER_JITTER_DEG).abs() < 0.004, "{rms}");
        let n = 4000;
        let (p2, r2) = (0..n).fold((0.0, 0.0), |(p, r), i| {
            let (pitch, roll) = day.body.at(f64::from(i) * 0.05);
            (p + pitch * pitch, r + roll * roll)
        });
        for ms in [p2, r2] {
            let rms = (ms / f64::from(n)).sqrt().to_degrees();
            assert!((rms / BODY_TILT_RMS_DEG - 1.0).abs() < 0.45, "{rms}");
        }
        // The v2 sensor changes the scan of a still scene; v1 reproduces
        // the plain `scan`.
        let wall = Primitive {
            shape: Shape::Segment {
                a: Vec2::new(30.0, -20.0),
                b: Vec2::new(30.0, 20.0),
            },
            material: Material {
                reflectivity_db: 30.0,
                roughness: 0.6,
                transmission: 0.0,
            },
            kind: Kind::Wall,
        };
        let index = StaticIndex::new(vec![wall]);
        let scene = Scene {
            statics: &index,
            dynamic: &[],
        };
        let plain = Radar::default().scan(scene, &|_| [0.0; 6], 0.0, 1_000_000, Condition::Sun, 5);
        assert_eq!(scan(vec![wall], &SensorDay::V1, 5), plain);
        assert_ne!(scan(vec![wall], &day, 5), plain);
        // Encoders stay the nominal counts.
        let g = radarloc_core::ScanGeometry::CTS350X;
        for (k, r) in scan(vec![wall], &day, 5).rows().enumerate() {
            assert_eq!(u32::from(r.encoder), g.nominal_encoder(k as u16));
        }
    }
}
