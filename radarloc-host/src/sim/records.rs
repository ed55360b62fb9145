//! Ground truth in the dataset's records: INS (50 Hz), GPS (5 Hz) and radar
//! odometry between consecutive scans, from a pose function.

use crate::dataset::oxford::{wrap_angle, GpsRecord, InsRecord, OdometryRecord};

/// UTM-like offset of the town's origin (Oxford, zone 30U).
pub const ORIGIN_NORTHING: f64 = 5_735_000.0;
/// UTM-like offset of the town's origin.
pub const ORIGIN_EASTING: f64 = 620_000.0;

/// A pose function of seconds: [northing, easting, down, roll, pitch, yaw] in the town frame.
pub type PoseFn<'a> = dyn Fn(f64) -> [f64; 6] + 'a;

fn lat_lon(northing: f64, easting: f64) -> (f64, f64) {
    let lat = 51.7600 + northing / 111_320.0;
    (
        lat,
        -1.2600 + easting / (111_320.0 * lat.to_radians().cos()),
    )
}

/// The INS record at `t` seconds (UNIX µs `start_us + t`).
pub fn ins_record(pose: &PoseFn<'_>, start_us: i64, t: f64) -> InsRecord {
    let [n, e, d, roll, pitch, yaw] = pose(t);
    let (lat, lon) = lat_lon(n, e);
    let dt = 1e-3;
    let [n2, e2, d2, ..] = pose(t + dt);
    InsRecord {
        timestamp: start_us + (t * 1e6).round() as i64,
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

/// The GPS record at `t`.
pub fn gps_record(pose: &PoseFn<'_>, start_us: i64, t: f64) -> GpsRecord {
    let [n, e, d, ..] = pose(t);
    let (lat, lon) = lat_lon(n, e);
    GpsRecord {
        timestamp: start_us + (t * 1e6).round() as i64,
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

/// The pose of scan `source` in the frame of scan `destination` (planar x
/// forward, y right, yaw; z, roll and pitch as differences), as the
/// dataset's `radar_odometry.csv` gives consecutive scans.
pub fn odometry_record(
    pose: &PoseFn<'_>,
    start_us: i64,
    source: i64,
    destination: i64,
) -> OdometryRecord {
    let seconds = |ts: i64| (ts - start_us) as f64 * 1e-6;
    let [sn, se, sd, sr, sp, sy] = pose(seconds(source));
    let [dn, de, dd, dr, dp, dy] = pose(seconds(destination));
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
        yaw: wrap_angle(sy - dy),
        source_radar_timestamp: source,
        destination_radar_timestamp: destination,
    }
}
