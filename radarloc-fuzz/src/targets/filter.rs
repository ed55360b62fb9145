//! The pose filter under any sequence of calls with any f32 bit patterns:
//! no panic, and after every call a finite state in [−π, π] yaw with a
//! symmetric, bounded, positive definite covariance.
//!
//! Input: records of one opcode byte and a payload of f32s (little-endian
//! raw bits, so NaN, ±inf, subnormals and 3.4e38 all occur):
//! `0` predict (dx, dy, dyaw, 9 covariance entries), `1` update (local
//! n, e, d, q w, x, y, z; origin 0 or 1 by the last byte), `2` init
//! (n, e, yaw, 9 covariance entries), `3` a new filter (along, across, yaw
//! σ, gate, max position σ; max rejections from the last byte).

use radarloc_core::filter::{
    FilterConfig, FixNoise, Mat3, Odometry, PlanarPose, PoseFilter, MAX_VARIANCE, MIN_VARIANCE,
};
use radarloc_core::Pose;

use crate::Outcome;

fn f32s<const N: usize>(b: &[u8]) -> [f32; N] {
    let mut out = [0.0f32; N];
    for (o, c) in out.iter_mut().zip(b.chunks_exact(4)) {
        *o = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    }
    out
}

fn mat(v: &[f32]) -> Mat3 {
    [[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]]
}

const ORIGINS: [[f32; 3]; 2] = [[5_735_600.0, 620_400.0, 0.0], [0.0, 0.0, 0.0]];

fn check(f: &PoseFilter) {
    let s = f.state();
    let p = s.pose;
    assert!(
        p.northing.is_finite()
            && p.easting.is_finite()
            && (-core::f32::consts::PI..=core::f32::consts::PI).contains(&p.yaw),
        "{s:?}"
    );
    assert!(
        s.down_m.is_finite() && s.roll.is_finite() && s.pitch.is_finite(),
        "{s:?}"
    );
    let c = s.covariance;
    for (i, row) in c.iter().enumerate() {
        assert!(
            row.get(i)
                .is_some_and(|v| (MIN_VARIANCE..=MAX_VARIANCE).contains(v))
                || s.status == radarloc_core::filter::Status::Initializing,
            "{s:?}"
        );
        for (j, v) in row.iter().enumerate() {
            assert_eq!(v.to_bits(), c[j][i].to_bits(), "asymmetric {s:?}");
        }
    }
    if s.status != radarloc_core::filter::Status::Initializing {
        // Positive definite: the leading minors are positive (in f64).
        let e = |i: usize, j: usize| f64::from(c[i][j]);
        let m2 = e(0, 0) * e(1, 1) - e(0, 1) * e(1, 0);
        let m3 = e(0, 0) * (e(1, 1) * e(2, 2) - e(1, 2) * e(2, 1))
            - e(0, 1) * (e(1, 0) * e(2, 2) - e(1, 2) * e(2, 0))
            + e(0, 2) * (e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0));
        assert!(
            e(0, 0) > 0.0 && m2 > 0.0 && m3 > 0.0,
            "not positive definite {s:?}"
        );
    }
}

/// Runs one input.
pub fn run(data: &[u8]) -> Outcome {
    let noise = FixNoise {
        along_m: 4.0,
        across_m: 2.0,
        yaw_rad: 0.02,
    };
    let Ok(mut f) = PoseFilter::new(FilterConfig::new(noise)) else {
        panic!("the default filter is valid");
    };
    let mut rest = data;
    let mut last = "empty".to_string();
    while let Some((&op, tail)) = rest.split_first() {
        let len = match op % 4 {
            0 | 2 => 48,
            1 => 29,
            _ => 21,
        };
        let Some(payload) = tail.get(..len) else {
            break;
        };
        rest = &tail[len..];
        let result = match op % 4 {
            0 => {
                let v: [f32; 12] = f32s(payload);
                let o = Odometry {
                    dx_m: v[0],
                    dy_m: v[1],
                    dyaw_rad: v[2],
                };
                f.predict(o, &mat(&v[3..]))
                    .map(|()| "predicted".to_string())
            }
            1 => {
                let v: [f32; 7] = f32s(payload);
                let origin = ORIGINS[usize::from(payload[28] & 1)];
                let pose = Pose {
                    translation: nalgebra::Vector3::new(v[0], v[1], v[2]),
                    rotation: nalgebra::UnitQuaternion::identity(),
                    p_norm: [0.0; 3],
                    log_q: [0.0; 3],
                    q: [v[3], v[4], v[5], v[6]],
                    local: [v[0], v[1], v[2]],
                    origin,
                };
                f.update(&pose).map(|s| format!("{s:?}"))
            }
            2 => {
                let v: [f32; 12] = f32s(payload);
                let p = PlanarPose {
                    northing: v[0],
                    easting: v[1],
                    yaw: v[2],
                };
                f.init(ORIGINS[0], p, &mat(&v[3..]))
                    .map(|()| "initialized".to_string())
            }
            _ => {
                let v: [f32; 5] = f32s(payload);
                let cfg = FilterConfig {
                    fix_noise: FixNoise {
                        along_m: v[0],
                        across_m: v[1],
                        yaw_rad: v[2],
                    },
                    gate_chi2: v[3],
                    max_rejections: u16::from(payload[20]),
                    max_position_sigma_m: v[4],
                };
                PoseFilter::new(cfg).map(|g| {
                    f = g;
                    "configured".to_string()
                })
            }
        };
        check(&f);
        last = match result {
            Ok(s) => s,
            Err(e) => crate::variant_name(&e),
        };
    }
    last
}

fn record(op: u8, values: &[f32], extra: Option<u8>) -> Vec<u8> {
    let mut v = vec![op];
    for x in values {
        v.extend_from_slice(&x.to_le_bytes());
    }
    v.extend(extra);
    v
}

/// A drive: a fix, odometry steps and fixes, an outlier, a bad covariance.
pub fn seeds() -> Vec<Vec<u8>> {
    let q = [1e-3, 0.0, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.0, 1e-6];
    let fix = |n: f32, e: f32| record(1, &[n, e, 0.5, 1.0, 0.0, 0.0, 0.0], Some(0));
    let step = record(
        0,
        &[[0.4, 0.0, 0.01].as_slice(), q.as_slice()].concat(),
        None,
    );
    let mut drive = fix(0.0, 0.0);
    for k in 1..12 {
        drive.extend(&step);
        drive.extend(fix(0.4 * k as f32, 0.1));
    }
    drive.extend(fix(300.0, 0.0));
    let mut kidnap = record(
        2,
        &[[200.0, 0.0, 1.5].as_slice(), q.as_slice()].concat(),
        None,
    );
    for _ in 0..8 {
        kidnap.extend(fix(0.0, 0.0));
    }
    let config = record(3, &[4.0, 2.0, 0.02, 11.3, 50.0], Some(5));
    vec![drive, kidnap, [config, fix(1.0, 1.0)].concat()]
}
