//! The filter on a synthetic drive: a 2 km loop at 10 m/s, fixes with 5 m
//! noise and 5 % outliers 150 m off, wheel-gyro odometry.

use radarloc_core::filter::{FilterConfig, FixNoise};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::odometry::OdometryNoise;
use super::run::{kidnapped_start, scans_to_converge, stats, track, TrackConfig};
use crate::dataset::oxford::OdometryRecord;
use crate::eval::ScanResult;
use crate::pose::{log_quaternion, quaternion, Target};

fn drive() -> (Vec<ScanResult>, Vec<i64>, Vec<OdometryRecord>) {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 800;
    let radius = 2000.0 / std::f64::consts::TAU;
    let pose = |i: usize| {
        let a = i as f64 * 2.5 / radius;
        // Starting north, turning left (yaw decreasing, easting going negative).
        (radius * a.sin(), -radius * (1.0 - a.cos()), -a)
    };
    let ts: Vec<i64> = (0..n as i64).map(|i| 1_000_000 + i * 250_000).collect();
    let mut raw = Vec::new();
    for i in 0..n {
        let (pn, pe, yaw) = pose(i);
        let truth = Target {
            p: [pn, pe, 0.0],
            log_q: log_quaternion(quaternion(0.0, 0.0, yaw)),
        };
        let mut g = || -> f64 { rng.sample(StandardNormal) };
        let outlier = i % 20 == 7;
        // 5 m along-track, 2 m across (vehicle frame), as the filter assumes.
        let (along, across) = (5.0 * g(), 2.0 * g());
        let (s, c) = yaw.sin_cos();
        let (dn, de) = if outlier {
            (150.0, -40.0)
        } else {
            (c * along - s * across, s * along + c * across)
        };
        let p = [pn + dn, pe + de, 0.0];
        let q = quaternion(0.0, 0.0, yaw + 0.01 * g());
        raw.push(ScanResult::new(truth, p, q));
    }
    let odo = (1..n)
        .map(|i| {
            let (n0, e0, y0) = pose(i - 1);
            let (n1, e1, y1) = pose(i);
            let (s, c) = y0.sin_cos();
            OdometryRecord {
                source_timestamp: ts[i],
                destination_timestamp: ts[i - 1],
                x: c * (n1 - n0) + s * (e1 - e0),
                y: -s * (n1 - n0) + c * (e1 - e0),
                z: 0.0,
                roll: 0.0,
                pitch: 0.0,
                yaw: y1 - y0,
                source_radar_timestamp: ts[i],
                destination_radar_timestamp: ts[i - 1],
            }
        })
        .collect();
    (raw, ts, odo)
}

fn config() -> TrackConfig {
    TrackConfig {
        filter: FilterConfig::new(FixNoise {
            along_m: 5.0,
            across_m: 2.0,
            yaw_rad: 0.01,
        }),
        noise: OdometryNoise::WHEEL_GYRO,
        seed: 1,
        origin: [0.0; 3],
    }
}

#[test]
fn filtering_a_noisy_drive_quarters_the_error_and_rejects_the_outliers() {
    let (raw, ts, odo) = drive();
    let t = track(&raw, &ts, &odo, &config(), None).unwrap();
    let raw_e: Vec<f64> = raw.iter().map(|r| r.translation_m).collect();
    let f_e: Vec<f64> = t.filtered.iter().map(|r| r.translation_m).collect();
    let (r, f) = (stats(&raw_e), stats(&f_e));
    assert!(f[0] < r[0] / 4.0, "filtered {f:?} raw {r:?}");
    assert!(f[2] < r[1], "filtered p95 {} vs raw median {}", f[2], r[1]);
    // 40 outliers: every one rejected, few good fixes rejected.
    assert!(t.rejected >= 40 && t.rejected < 60, "{}", t.rejected);
    assert_eq!(t.reinitializations, 0);
}

#[test]
fn a_kidnapped_start_reconverges_within_ten_scans() {
    let (raw, ts, odo) = drive();
    let start = kidnapped_start(&raw[0], [0.0; 3], 200.0, 90.0);
    let t = track(&raw, &ts, &odo, &config(), Some(start)).unwrap();
    assert!(t.filtered[0].translation_m > 150.0);
    let n = scans_to_converge(&t.filtered, 10.0).unwrap();
    assert!(n <= 10, "{n}");
    assert!(t.reinitializations >= 1);
}

#[test]
fn the_table_has_a_row_per_sequence_and_all() {
    let (raw, ts, odo) = drive();
    let t = track(&raw, &ts, &odo, &config(), None).unwrap();
    let row = super::run::FilterRow::of("loop", &raw, &t, Some(4));
    assert_eq!(row.scans, raw.len());
    assert!(row.filtered_m[0] < row.raw_m[0]);
    let all = super::run::FilterRow {
        sequence: "all".into(),
        ..row.clone()
    };
    let text = super::run::filter_table(&[row], &all);
    assert_eq!(text.lines().count(), 4);
    assert!(
        text.contains("| loop | 800 |") && text.contains("| all | 800 |"),
        "{text}"
    );
}
