//! The Navtech CTS350-X model: 400 azimuths per turn, 3768 bins of
//! 4.32 cm, each azimuth taken at its own pose; a Gaussian beam of 1.8°
//! (two-way) sampled by sub-rays, azimuth sidelobes, range-dependent loss,
//! occlusion and partial transmission by ray casting, specular multipath
//! ghosts, speckle, receiver noise, saturation, the near-range ring, and
//! weather. Power is computed in "units" of 0.5 dB (the dataset's u8 scale).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::geom::{Primitive, Shape, Vec2};
use super::scene::StaticIndex;
use super::sensor::{
    cell_uniform, correlated_speckle, BodyTilt, ScanDraws, SensorDay, BEAM_VERTICAL_DEG,
    PATCH_ELEVATION_DEG, VIEW_CELL_DEG,
};
use crate::dataset::oxford::{RadarScan, RowMeta};
use radarloc_core::ScanGeometry;

/// Weather of a traversal (what the radar feels of it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// Dry.
    Sun,
    /// Dry, slightly higher noise floor (humidity).
    Overcast,
    /// Attenuation, rain clutter near the sensor, higher noise floor.
    Rain,
}

impl Condition {
    /// The tag used in names and `world.json`.
    pub fn tag(self) -> &'static str {
        match self {
            Self::Sun => "sun",
            Self::Overcast => "overcast",
            Self::Rain => "rain",
        }
    }

    /// Extra receiver noise, units.
    fn floor_u(self) -> f64 {
        match self {
            Self::Sun => 0.0,
            Self::Overcast => 1.0,
            Self::Rain => 4.0,
        }
    }

    /// Two-way attenuation, dB per metre.
    fn attenuation_db_per_m(self) -> f64 {
        match self {
            Self::Rain => 0.03,
            _ => 0.0,
        }
    }

    /// Rain clutter near the sensor, units at range 0.
    fn clutter_u(self) -> f64 {
        match self {
            Self::Rain => 14.0,
            _ => 0.0,
        }
    }
}

/// Azimuths per network burst.
pub const BURST: u16 = 16;
/// Microseconds per turn (4 Hz nominal, 252.5 ms measured).
pub const TURN_US: i64 = 252_500;

/// Sub-ray offsets across the beam, degrees.
const SUB_RAYS: [f64; 7] = [-1.65, -1.1, -0.55, 0.0, 0.55, 1.1, 1.65];
/// Two-way beam width (FWHM), degrees.
const BEAM_DEG: f64 = 2.2;
/// Azimuth sidelobes: (azimuth offset, two-way gain dB).
const SIDELOBES: [(i32, f64); 6] = [
    (2, -27.0),
    (3, -31.0),
    (5, -35.0),
    (8, -38.0),
    (12, -41.0),
    (18, -44.0),
];
/// Calibration of reflectivities to the dataset's scale, dB.
const REFLECTIVITY_OFFSET_DB: f64 = 21.0;
/// Largest output value (the receiver saturates around here).
const SATURATION_U: f64 = 136.0;
/// Reach of the near-range ring, m.
const RING_M: f64 = 1.1;
/// Range the simulation casts to, m.
const MAX_RANGE: f64 = 165.0;

/// A per-scan view of what is in the world.
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// Static world.
    pub statics: &'a StaticIndex,
    /// Parked cars of this traversal and movers at this scan's time.
    pub dynamic: &'a [Primitive],
}

/// The sensor model.
#[derive(Clone, Debug)]
pub struct Radar {
    geometry: ScanGeometry,
    /// 20·log10(E), E ~ Exp(1), by inverse CDF: speckle in units.
    speckle: Vec<f32>,
}

impl Default for Radar {
    fn default() -> Self {
        Self::new(ScanGeometry::CTS350X)
    }
}

fn u_to_lin(u: f64) -> f64 {
    10f64.powf(u / 20.0)
}

impl Radar {
    /// A radar of `geometry`.
    pub fn new(geometry: ScanGeometry) -> Self {
        let speckle = (0..4096)
            .map(|i| {
                let q = (i as f64 + 0.5) / 4096.0;
                (20.0 * (-(1.0 - q).ln()).log10()) as f32
            })
            .collect();
        Self { geometry, speckle }
    }

    /// Receiver floor by range, units (before speckle).
    fn floor_u(r: f64, c: Condition) -> f64 {
        5.6 + 5.0 * (-r / 30.0).exp()
            + 3.0 * (-r / 12.0).exp()
            + c.floor_u()
            + c.clutter_u() * (-r / 25.0).exp()
    }

    /// One scan: azimuth `k` is captured at `t0 + k·Δt` with the vehicle at
    /// `pose(t)` = [northing, easting, down, roll, pitch, yaw]; rows are
    /// stamped in bursts of 16 from `start_us`.
    pub fn scan(
        &self,
        scene: Scene<'_>,
        pose: &dyn Fn(f64) -> [f64; 6],
        t0: f64,
        start_us: i64,
        condition: Condition,
        seed: u64,
    ) -> RadarScan {
        self.scan_with(scene, pose, t0, start_us, condition, seed, &SensorDay::V1)
    }

    /// [`Self::scan`] with the sensor effects of `sensor` (`v2`): gain,
    /// interference streaks, encoder jitter, aspect-dependent texture.
    /// With [`SensorDay::V1`] the scan is bit for bit the `v1` one.
    #[allow(clippy::too_many_arguments)]
    pub fn scan_with(
        &self,
        scene: Scene<'_>,
        pose: &dyn Fn(f64) -> [f64; 6],
        t0: f64,
        start_us: i64,
        condition: Condition,
        seed: u64,
        sensor: &SensorDay,
    ) -> RadarScan {
        let g = self.geometry;
        let (n, bins) = (usize::from(g.azimuths), usize::from(g.range_bins));
        let rb = g.range_resolution_m;
        let az_dt = TURN_US as f64 / n as f64 * 1e-6;
        let mut signal = vec![0f32; n * bins];
        let mut meta = Vec::with_capacity(n);
        let draws = (!sensor.is_v1()).then(|| ScanDraws::draw(sensor, seed, n, bins));
        for k in 0..n {
            let t = t0 + k as f64 * az_dt;
            let burst = k as u16 / BURST;
            meta.push(RowMeta {
                timestamp_us: start_us
                    + (f64::from(burst * BURST) * az_dt * 1e6).round() as i64
                    + i64::from(k as u16 % BURST) * 2,
                encoder: g.nominal_encoder(k as u16) as u16,
                valid_flag: 255,
            });
            let [pn, pe, _, _, _, yaw] = pose(t);
            let mut beam = yaw + g.first_azimuth_rad() + k as f64 * g.azimuth_step_rad();
            if let Some(d) = &draws {
                beam += d.jitter_rad.get(k).copied().unwrap_or(0.0);
            }
            let row = &mut signal[k * bins..(k + 1) * bins];
            let texture = Texture {
                view_share: sensor.view_texture,
                ground_rho: sensor.ground_reflection,
                tilt_rad: sensor
                    .body
                    .tilt(t, g.first_azimuth_rad() + k as f64 * g.azimuth_step_rad()),
                elevation: sensor.body != BodyTilt::NONE,
            };
            self.azimuth(
                scene,
                (Vec2::new(pn, pe), beam),
                condition,
                rb,
                texture,
                row,
            );
        }
        self.add_sidelobes(&mut signal, n, bins);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let floor: Vec<f64> = (0..bins)
            .map(|b| Self::floor_u((b as f64 + 0.5) * rb, condition))
            .collect();
        let floor_lin: Vec<f64> = floor.iter().map(|&u| u_to_lin(u)).collect();
        if let Some(d) = &draws {
            add_interference(&mut signal, &d.streaks, &floor, n, bins);
        }
        let gain_u = 2.0 * sensor.gain_db;
        let mut power = vec![0u8; n * bins];
        let mut row_speckle = vec![0f32; if draws.is_some() { bins } else { 0 }];
        for (row_out, row_sig) in power.chunks_exact_mut(bins).zip(signal.chunks_exact(bins)) {
            if draws.is_some() {
                correlated_speckle(&mut rng, &mut row_speckle);
            }
            for (b, (out, &s)) in row_out.iter_mut().zip(row_sig).enumerate() {
                let base = if s > 0.0 {
                    20.0 * (floor_lin[b] + f64::from(s)).log10()
                } else {
                    floor[b]
                };
                // White speckle (`v1`), or correlated along range (`v2`).
                let speckle = match row_speckle.get(b) {
                    Some(&v) => v,
                    None => self.speckle[(rng.random::<u32>() >> 20) as usize],
                };
                let u = base + f64::from(speckle) + gain_u;
                // Soft saturation towards SATURATION_U.
                let u = if u > 110.0 {
                    110.0 + (SATURATION_U - 110.0) * ((u - 110.0) / (SATURATION_U - 110.0)).tanh()
                } else {
                    u
                };
                *out = u.round().clamp(0.0, 255.0) as u8;
            }
            // The near-range ring (antenna coupling): deterministic, bright.
            for (b, out) in row_out.iter_mut().enumerate().take((RING_M / rb) as usize) {
                let r = (b as f64 + 0.5) * rb;
                let ring = 45.0 + 30.0 * (1.0 - r / RING_M) + 6.0 * (r * 12.0).sin();
                *out = (*out).max(ring.round() as u8);
            }
        }
        match RadarScan::from_parts(g, &meta, &power) {
            Ok(scan) => scan,
            Err(e) => unreachable!("sizes are the geometry's: {e}"),
        }
    }

    /// The linear signal of one azimuth (no floor, no speckle): the beam
    /// from `o` at heading `beam`.
    fn azimuth(
        &self,
        scene: Scene<'_>,
        (o, beam): (Vec2, f64),
        c: Condition,
        rb: f64,
        texture: Texture,
        row: &mut [f32],
    ) {
        for &off in &SUB_RAYS {
            let gain_db =
                -24.0 * (off / BEAM_DEG).powi(2) - 10.0 * (SUB_RAYS.len() as f64 / 2.5).log10();
            let d = Vec2::heading(beam + off.to_radians());
            let mut tau = 1.0f64;
            scene
                .statics
                .cast(o, d, MAX_RANGE, scene.dynamic, |hit, p| {
                    let m = p.material;
                    let cos = hit.cos_incidence.max(1e-3);
                    let incidence =
                        m.roughness * cos + (1.0 - m.roughness) * SPECULAR_GAIN * cos.powi(30);
                    let r = hit.t.max(0.5);
                    let hit_point = o.add(d.scale(hit.t));
                    let db = m.reflectivity_db
                        + REFLECTIVITY_OFFSET_DB
                        + gain_db
                        + 10.0 * (incidence * tau).log10()
                        + texture.db(hit_point, d)
                        + texture.lobing_db(hit_point, r)
                        + texture.elevation_db(hit_point)
                        - RANGE_LOSS_DB_PER_DECADE * (r / 10.0).max(0.1).log10()
                        - c.attenuation_db_per_m() * r;
                    // Oblique surfaces spread over range within the beam slice.
                    let spread =
                        (r * 0.55f64.to_radians() * (1.0 - cos * cos).sqrt() / cos.max(0.05) / rb)
                            .clamp(1.5, 40.0);
                    add_return(row, r / rb, u_to_lin(2.0 * db), spread);
                    // Specular multipath: the mirrored ray off a smooth surface seen
                    // near normal incidence; its echo appears further out on this azimuth.
                    if m.roughness < 0.6
                        && cos > 0.93
                        && matches!(p.shape, Shape::Segment { .. })
                        && tau > 0.5
                    {
                        let mirrored = d.sub(hit.normal.scale(2.0 * d.dot(hit.normal)));
                        let mut done = false;
                        scene.statics.cast(
                            hit_point.add(mirrored.scale(0.1)),
                            mirrored,
                            MAX_RANGE - r,
                            &[],
                            |h2, p2| {
                                if !done {
                                    let r2 = r + h2.t;
                                    let db2 = db + p2.material.reflectivity_db
                                        - 42.0
                                        - 15.0 * (r2 / r).log10();
                                    add_return(row, r2 / rb, u_to_lin(2.0 * db2), 3.0);
                                    done = true;
                                }
                                false
                            },
                        );
                    }
                    tau *= m.transmission;
                    tau > 0.03
                });
        }
    }

    /// Spreads strong returns onto neighbouring azimuths at sidelobe level.
    fn add_sidelobes(&self, signal: &mut [f32], n: usize, bins: usize) {
        let threshold = u_to_lin(40.0) as f32;
        let strong: Vec<(usize, usize, f32)> = signal
            .chunks_exact(bins)
            .enumerate()
            .flat_map(|(k, row)| {
                row.iter()
                    .enumerate()
                    .filter(|(_, &s)| s > threshold)
                    .map(move |(b, &s)| (k, b, s))
            })
            .collect();
        for (k, b, s) in strong {
            for &(dk, db) in &SIDELOBES {
                let g = u_to_lin(2.0 * db) as f32;
                for kk in [(k + n - dk as usize) % n, (k + dk as usize) % n] {
                    signal[kk * bins + b] += s * g;
                }
            }
        }
    }
}

/// Range loss after the radar's range compensation, dB per decade.
const RANGE_LOSS_DB_PER_DECADE: f64 = 7.0;
/// Strength of the specular glint of smooth surfaces seen face on, linear.
const SPECULAR_GAIN: f64 = 6.0;
/// Spread of the surface texture, dB.
const TEXTURE_DB: f64 = 8.0;

/// Deterministic surface texture: the scatterers of a surface patch (30 cm
/// cells) are the same in every scan and traversal, so a facade looks the
/// same each time it is seen, but varies along its length.
fn texture_db(p: Vec2) -> f64 {
    let (i, j) = ((p.x / 0.3).floor() as i64, (p.y / 0.3).floor() as i64);
    let mut h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h ^= h >> 31;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 29;
    // Uniform in [0, 1) → log of an exponential variate (Rayleigh fading), centred.
    let u = (h >> 11) as f64 / (1u64 << 53) as f64;
    fading_db(u)
}

/// A uniform in [0, 1) as the centred log of an exponential variate
/// (Rayleigh fading), scaled to [`TEXTURE_DB`].
fn fading_db(u: f64) -> f64 {
    let e = (-(1.0 - u).ln()).max(1e-6);
    (TEXTURE_DB / 5.6) * (10.0 * e.log10() + 2.5)
}

/// How a surface's texture is drawn: fixed to the surface (`v1`), or with
/// a share that depends on the direction it is seen from (`v2`). A patch
/// of many scatterers a few wavelengths apart interferes differently from
/// every viewing angle (its pattern decorrelates over about λ / 2L: 0.4°
/// for a 30 cm patch at 3.9 mm), while its dominant scatterers (edges,
/// corners) keep their return.
#[derive(Clone, Copy, Debug)]
struct Texture {
    /// Share (amplitude) of the view-dependent part.
    view_share: f64,
    /// Amplitude reflection coefficient of the road for the ground bounce
    /// (0: none, `v1`).
    ground_rho: f64,
    /// The fan beam's elevation tilt on this azimuth, radians.
    tilt_rad: f64,
    /// Whether the elevation pattern is modelled (`v2`).
    elevation: bool,
}

/// Cell of the aspect-dependent fading, m (about the beam's footprint
/// across range at 30 m).
const VIEW_PATCH_M: f64 = 1.0;
/// Height of the antenna above the road, m (roof mount).
const ANTENNA_HEIGHT_M: f64 = 1.9;
/// Wavelength at 76.5 GHz, m.
const WAVELENGTH_M: f64 = 0.003_92;

impl Texture {
    /// Two-ray lobing: the road reflects part of the wave, so a scatterer
    /// at height h and range r is lit by the direct and the bounced ray
    /// with a path difference 2·H·h / r; their phases add up or cancel,
    /// both ways. Its gain, dB, normalized to a mean of 1 over the phase.
    /// The phase turns many times per metre at short range, so it changes
    /// between scans a quarter-second apart and between lanes.
    fn elevation_db(self, p: Vec2) -> f64 {
        if !self.elevation {
            return 0.0;
        }
        // Each patch sits at its own elevation about the untilted beam;
        // the gain is the change of the two-way pattern as the body tilts.
        let (i, j) = ((p.x / 0.3).floor() as i64, (p.y / 0.3).floor() as i64);
        let e = PATCH_ELEVATION_DEG * (2.0 * cell_uniform(i, j, -2) - 1.0);
        let tau = self.tilt_rad.to_degrees();
        -24.0 * ((e - tau).powi(2) - e * e) / (BEAM_VERTICAL_DEG * BEAM_VERTICAL_DEG)
    }

    fn lobing_db(self, p: Vec2, r: f64) -> f64 {
        let rho = self.ground_rho;
        if rho <= 0.0 {
            return 0.0;
        }
        // The dominant scatterer of each 30 cm patch sits at its own height.
        let (i, j) = ((p.x / 0.3).floor() as i64, (p.y / 0.3).floor() as i64);
        let h = 0.3 + 2.2 * cell_uniform(i, j, -1);
        let phase = 4.0 * std::f64::consts::PI * ANTENNA_HEIGHT_M * h / (WAVELENGTH_M * r.max(1.0));
        let one_way = 1.0 + rho * rho + 2.0 * rho * phase.cos();
        let mean = (1.0 + rho * rho).powi(2) + 2.0 * rho * rho;
        10.0 * (one_way * one_way / mean).max(1e-6).log10()
    }

    /// The texture of the surface at `p` seen along `d`, dB: the fixed
    /// texture of 30 cm patches (`v1`), plus, in `v2`, the fading of the
    /// patch the whole beam footprint lights (1 m cells, the same for
    /// every sub-ray of the beam) as seen from this direction, its share
    /// `view_share` of a full Rayleigh fading in amplitude.
    fn db(self, p: Vec2, d: Vec2) -> f64 {
        let fixed = texture_db(p);
        if self.view_share <= 0.0 {
            return fixed;
        }
        let (i, j) = (
            (p.x / VIEW_PATCH_M).floor() as i64,
            (p.y / VIEW_PATCH_M).floor() as i64,
        );
        // Angle cells of VIEW_CELL_DEG, blended so that the fading moves
        // continuously with the viewpoint.
        let a = d.y.atan2(d.x).to_degrees().rem_euclid(360.0) / VIEW_CELL_DEG;
        let (v, f) = (a.floor() as i64, a - a.floor());
        let fade = |v| {
            let e = (-(1.0 - cell_uniform(i, j, v)).ln()).max(1e-6);
            // Centred: E[10·log10 E] = −2.51 dB for E ~ Exp(1).
            10.0 * e.log10() + 2.507
        };
        let view = ((1.0 - f) * fade(v) + f * fade(v + 1)) / ((1.0 - f).powi(2) + f * f).sqrt();
        fixed + self.view_share * view
    }
}

/// Adds interference streaks: broadband power from another radar's chirps
/// crossing this one's, along whole azimuths from some range outwards.
fn add_interference(
    signal: &mut [f32],
    streaks: &[super::sensor::Streak],
    floor: &[f64],
    n: usize,
    bins: usize,
) {
    for s in streaks {
        for k in s.first..s.first + s.width {
            let row = (k % n) * bins;
            for (b, f) in floor.iter().enumerate().skip(s.from_bin) {
                if let Some(v) = signal.get_mut(row + b) {
                    *v += u_to_lin(f + s.level_u) as f32;
                }
            }
        }
    }
}

/// Adds a return of peak linear amplitude `amp` at fractional bin `bin`,
/// Gaussian in range with σ = `width` bins.
fn add_return(row: &mut [f32], bin: f64, amp: f64, width: f64) {
    let reach = (3.0 * width).ceil() as i64;
    let centre = bin.round() as i64;
    for b in centre - reach..=centre + reach {
        if let Some(p) = usize::try_from(b).ok().and_then(|b| row.get_mut(b)) {
            let x = (b as f64 - bin) / width;
            *p += (amp * (-0.5 * x * x).exp()) as f32;
        }
    }
    // FMCW range sidelobes of strong returns: a faint tail on both sides.
    if amp > RANGE_SIDELOBE_MIN {
        let tail = amp * u_to_lin(-2.0 * RANGE_SIDELOBE_DB);
        for d in (reach + 1)..RANGE_SIDELOBE_BINS {
            let a = (tail * (-(d as f64) / (RANGE_SIDELOBE_BINS as f64 / 3.0)).exp()) as f32;
            for b in [centre - d, centre + d] {
                if let Some(p) = usize::try_from(b).ok().and_then(|b| row.get_mut(b)) {
                    *p += a;
                }
            }
        }
    }
}

/// Returns stronger than this (linear) show range sidelobes.
const RANGE_SIDELOBE_MIN: f64 = 3000.0;
/// Range sidelobe level below the peak, dB.
const RANGE_SIDELOBE_DB: f64 = 30.0;
/// Range sidelobe reach, bins.
const RANGE_SIDELOBE_BINS: i64 = 150;
