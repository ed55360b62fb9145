//! A small deterministic generator of Oxford-format radar sequences for the
//! committed fixtures: a straight street with walls (with gaps), a facade
//! across the road and point targets (poles) at known places, a vehicle
//! driving north through it, speckle and receiver noise, and the real timing
//! pattern (bursts of 16 azimuths, ~252 ms per turn, encoder 13 + 14·k).
//! The full world simulator replaces it; this one is kept small on purpose.

use std::f64::consts::TAU;
use std::path::Path;

use radarloc_core::ScanGeometry;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::oxford::{
    write_csv, write_timestamps, GpsRecord, InsRecord, OdometryRecord, OxfordError, RadarScan,
    Result, RowMeta, ScanTimestamp, Sequence,
};

/// What to generate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixtureSpec {
    /// RNG seed (speckle, noise).
    pub seed: u64,
    /// Scans to write.
    pub scans: usize,
    /// Timestamp of the first scan, UNIX µs.
    pub start_us: i64,
    /// Vehicle speed, m/s.
    pub speed_mps: f64,
}

impl Default for FixtureSpec {
    fn default() -> Self {
        Self {
            seed: 1,
            scans: 3,
            start_us: 1_547_131_046_353_776,
            speed_mps: 8.0,
        }
    }
}

/// Microseconds per turn (4 Hz nominal, 252.5 ms measured).
pub const TURN_US: i64 = 252_500;
/// Azimuths per network burst.
pub const BURST: u16 = 16;

/// A wall from (n0, e0) to (n1, e1) in world metres, and its reflectivity.
const WALLS: &[(f64, f64, f64, f64, f64)] = &[
    (-60.0, -12.0, 20.0, -12.0, 90.0),
    (28.0, -12.0, 140.0, -12.0, 80.0),
    (-60.0, 11.0, 55.0, 11.0, 100.0),
    (62.0, 11.0, 140.0, 11.0, 85.0),
    (95.0, -40.0, 95.0, -14.0, 110.0), // a facade across a side street
    (150.0, -30.0, 150.0, 30.0, 120.0), // the end of the street
];

/// Point targets (northing, easting, amplitude): poles and signs.
pub const POINTS: &[(f64, f64, f64)] = &[
    (15.0, 6.0, 160.0),
    (40.0, -7.5, 140.0),
    (70.0, 5.0, 150.0),
    (-25.0, -6.0, 130.0),
];

/// Vehicle pose at `t` seconds after the first scan: north along the street
/// with a slight weave; z, roll, pitch small but not zero.
pub fn vehicle_pose(spec: &FixtureSpec, t: f64) -> [f64; 6] {
    let northing = spec.speed_mps * t;
    let easting = 0.3 * (0.7 * t).sin();
    let yaw = 0.3 * 0.7 * (0.7 * t).cos() / spec.speed_mps;
    [
        northing,
        easting,
        -0.02 * (1.3 * t).sin(),
        0.003 * (2.0 * t).sin(),
        0.002 * (1.7 * t).cos(),
        yaw,
    ]
}

/// Range (m) along a ray from (n, e) at heading `az` to the first wall, and its reflectivity.
fn first_wall(n: f64, e: f64, az: f64) -> Option<(f64, f64)> {
    let (dn, de) = (az.cos(), az.sin());
    let mut best: Option<(f64, f64)> = None;
    for &(n0, e0, n1, e1, refl) in WALLS {
        let (sn, se) = (n1 - n0, e1 - e0);
        let denom = dn * se - de * sn;
        if denom.abs() < 1e-12 {
            continue;
        }
        let (qn, qe) = (n0 - n, e0 - e);
        let t = (qn * se - qe * sn) / denom;
        let s = (qn * de - qe * dn) / denom;
        if t > 0.5 && (0.0..=1.0).contains(&s) && best.is_none_or(|(b, _)| t < b) {
            best = Some((t, refl));
        }
    }
    best
}

/// One scan whose first azimuth is captured at `t0` seconds.
pub fn synth_scan(
    spec: &FixtureSpec,
    geometry: &ScanGeometry,
    t0: f64,
    rng: &mut ChaCha8Rng,
) -> RadarScan {
    let bins = usize::from(geometry.range_bins);
    let rb = geometry.range_resolution_m;
    let n = geometry.azimuths;
    let mut meta = Vec::with_capacity(usize::from(n));
    let mut power = vec![0u8; usize::from(n) * bins];
    let az_dt = TURN_US as f64 / f64::from(n) * 1e-6;
    let start_us = spec.start_us + (t0 * 1e6).round() as i64;
    for k in 0..n {
        // Captured at its own time (motion during the turn) ...
        let t = t0 + f64::from(k) * az_dt;
        // ... but stamped in bursts of 16, as the logging PC received them.
        let burst = k / BURST;
        let stamp = start_us
            + (f64::from(burst * BURST) * az_dt * 1e6).round() as i64
            + i64::from(k % BURST) * 2;
        meta.push(RowMeta {
            timestamp_us: stamp,
            encoder: geometry.nominal_encoder(k) as u16,
            valid_flag: 255,
        });
        let [pn, pe, _, _, _, yaw] = vehicle_pose(spec, t);
        let beam = geometry.first_azimuth_rad() + f64::from(k) * geometry.azimuth_step_rad();
        let mut profile = vec![0.0f64; bins];
        // Walls seen through a beam of ~1.8°: five sub-rays, Gaussian weights.
        for (offset, weight) in [
            (-1.0, 0.25),
            (-0.5, 0.7),
            (0.0, 1.0),
            (0.5, 0.7),
            (1.0, 0.25),
        ] {
            let az = yaw + beam + offset * geometry.azimuth_step_rad();
            if let Some((range, refl)) = first_wall(pn, pe, az) {
                add_return(&mut profile, range / rb, refl * weight, 1.5);
            }
        }
        let hit = first_wall(pn, pe, yaw + beam).map_or(f64::INFINITY, |(r, _)| r);
        for &(tn, te, amp) in POINTS {
            let (dn, de) = (tn - pn, te - pe);
            let range = dn.hypot(de);
            let bearing = (de.atan2(dn) - yaw).rem_euclid(TAU);
            let mut d = (bearing - beam).rem_euclid(TAU);
            if d > TAU / 2.0 {
                d -= TAU;
            }
            let off = d / geometry.azimuth_step_rad();
            if off.abs() < 3.0 && range < hit {
                add_return(
                    &mut profile,
                    range / rb,
                    amp * (-off * off / 1.5).exp(),
                    1.0,
                );
            }
        }
        let row = &mut power[usize::from(k) * bins..][..bins];
        for (b, (out, &signal)) in row.iter_mut().zip(&profile).enumerate() {
            let range_m = (b as f64 + 0.5) * rb;
            // Noise floor falling with range, a bright ring near the sensor.
            let floor = 16.0 * (-range_m / 120.0).exp() + 3.0;
            let ring = if range_m < 2.0 {
                90.0 * (1.0 - range_m / 2.0)
            } else {
                0.0
            };
            // Speckle: exponential power fluctuation of everything received.
            let speckle = -(1.0 - rng.random::<f64>()).ln();
            let value = (floor + signal * (1.0 - 0.004 * range_m).max(0.3) + ring) * speckle;
            *out = value.round().clamp(0.0, 255.0) as u8;
        }
    }
    match RadarScan::from_parts(*geometry, &meta, &power) {
        Ok(scan) => scan,
        Err(e) => unreachable!("sizes are the geometry's: {e}"),
    }
}

fn add_return(profile: &mut [f64], bin: f64, amplitude: f64, width_bins: f64) {
    let centre = bin.round() as i64;
    for b in centre - 6..=centre + 6 {
        if let Some(p) = usize::try_from(b).ok().and_then(|b| profile.get_mut(b)) {
            let d = (b as f64 - bin) / width_bins;
            *p += amplitude * (-d * d).exp();
        }
    }
}

/// Writes a whole sequence folder: scans, `radar.timestamps`, INS, GPS, odometry.
pub fn write_fixture_sequence(dir: &Path, spec: &FixtureSpec) -> Result<()> {
    let geometry = ScanGeometry::CTS350X;
    let mkdir = |p: &Path| std::fs::create_dir_all(p).map_err(|e| OxfordError::io(p, e));
    for sub in [Sequence::RADAR_DIR, "gps", "gt"] {
        mkdir(&dir.join(sub))?;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut stamps = Vec::new();
    for s in 0..spec.scans {
        let t0 = s as f64 * TURN_US as f64 * 1e-6;
        let scan = synth_scan(spec, &geometry, t0, &mut rng);
        let ts = scan.timestamp_us();
        scan.write_png(&dir.join(Sequence::RADAR_DIR).join(format!("{ts}.png")))?;
        stamps.push(ScanTimestamp {
            timestamp: ts,
            flag: 1,
        });
    }
    write_timestamps(&dir.join(Sequence::TIMESTAMPS), &stamps)?;

    let seconds = |ts: i64| (ts - spec.start_us) as f64 * 1e-6;
    let end = spec.scans as f64 * TURN_US as f64 * 1e-6;
    let ins: Vec<InsRecord> = (-5..=((end * 50.0) as i64 + 5))
        .map(|i| ins_record(spec, i as f64 / 50.0))
        .collect();
    write_csv(&dir.join(Sequence::INS), &ins)?;
    let gps: Vec<GpsRecord> = (-1..=((end * 5.0) as i64 + 1))
        .map(|i| gps_record(spec, i as f64 / 5.0))
        .collect();
    write_csv(&dir.join(Sequence::GPS), &gps)?;
    let odometry: Vec<OdometryRecord> = stamps
        .windows(2)
        .map(|w| odometry_record(spec, w[1].timestamp, w[0].timestamp, seconds))
        .collect();
    write_csv(&dir.join(Sequence::ODOMETRY), &odometry)
}

const ORIGIN_NORTHING: f64 = 5_735_000.0;
const ORIGIN_EASTING: f64 = 620_000.0;

fn lat_lon(northing: f64, easting: f64) -> (f64, f64) {
    let lat = 51.7600 + northing / 111_320.0;
    (
        lat,
        -1.2600 + easting / (111_320.0 * lat.to_radians().cos()),
    )
}

fn ins_record(spec: &FixtureSpec, t: f64) -> InsRecord {
    let [n, e, d, roll, pitch, yaw] = vehicle_pose(spec, t);
    let (lat, lon) = lat_lon(n, e);
    let dt = 1e-3;
    let [n2, e2, d2, ..] = vehicle_pose(spec, t + dt);
    InsRecord {
        timestamp: spec.start_us + (t * 1e6).round() as i64,
        ins_status: "INS_SOLUTION_GOOD".into(),
        latitude: lat,
        longitude: lon,
        altitude: 110.0 - d,
        northing: ORIGIN_NORTHING + n,
        easting: ORIGIN_EASTING + e,
        down: d,
        utm_zone: "30U".into(),
        velocity_north: (n2 - n) / dt,
        velocity_east: (e2 - e) / dt,
        velocity_down: (d2 - d) / dt,
        roll,
        pitch,
        yaw,
    }
}

fn gps_record(spec: &FixtureSpec, t: f64) -> GpsRecord {
    let [n, e, d, ..] = vehicle_pose(spec, t);
    let (lat, lon) = lat_lon(n, e);
    GpsRecord {
        timestamp: spec.start_us + (t * 1e6).round() as i64,
        num_satellites: 9,
        latitude: lat,
        longitude: lon,
        altitude: 110.0 - d,
        latitude_sigma: 0.8,
        longitude_sigma: 0.8,
        altitude_sigma: 1.5,
        northing: ORIGIN_NORTHING + n,
        easting: ORIGIN_EASTING + e,
        down: d,
        utm_zone: "30U".into(),
    }
}

/// Planar pose of the source scan in the destination scan's frame.
fn odometry_record(
    spec: &FixtureSpec,
    source: i64,
    destination: i64,
    seconds: impl Fn(i64) -> f64,
) -> OdometryRecord {
    let [sn, se, sd, sr, sp, sy] = vehicle_pose(spec, seconds(source));
    let [dn, de, dd, dr, dp, dy] = vehicle_pose(spec, seconds(destination));
    let (c, s) = (dy.cos(), dy.sin());
    let (n, e) = (sn - dn, se - de);
    OdometryRecord {
        source_timestamp: source,
        destination_timestamp: destination,
        x: c * n + s * e,
        y: -s * n + c * e,
        z: sd - dd,
        roll: sr - dr,
        pitch: sp - dp,
        yaw: crate::oxford::wrap_angle(sy - dy),
        source_radar_timestamp: source,
        destination_radar_timestamp: destination,
    }
}
