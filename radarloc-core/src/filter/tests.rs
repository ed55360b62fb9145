use core::f32::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};

use super::linalg::cholesky;
use super::*;

const NOISE: FixNoise = FixNoise {
    along_m: 4.0,
    across_m: 2.0,
    yaw_rad: 0.02,
};

const ORIGIN: [f32; 3] = [5_735_600.0, 620_400.0, 0.0];

fn q_odo() -> Mat3 {
    diagonal([0.01, 0.01, 1e-5])
}

/// A network pose at (n, e) with yaw (and a little roll/pitch, down).
fn fix(n: f32, e: f32, yaw: f32) -> Pose {
    let r = UnitQuaternion::from_euler_angles(0.01, -0.02, yaw);
    let q = r.into_inner();
    Pose {
        translation: Vector3::new(n + ORIGIN[0], e + ORIGIN[1], 0.5 + ORIGIN[2]),
        rotation: r,
        p_norm: [0.0; 3],
        log_q: [0.0; 3],
        q: [q.w, q.i, q.j, q.k],
        local: [n, e, 0.5],
        origin: ORIGIN,
    }
}

fn filter() -> PoseFilter {
    PoseFilter::new(FilterConfig::new(NOISE)).unwrap()
}

fn assert_healthy(f: &PoseFilter) {
    let s = f.state();
    assert!(s.pose.vec().iter().all(|v| v.is_finite()), "{s:?}");
    assert!((-PI..=PI).contains(&s.pose.yaw), "{s:?}");
    let p = s.covariance;
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(p[i][j].to_bits(), p[j][i].to_bits(), "asymmetric {p:?}");
        }
        assert!((MIN_VARIANCE..=MAX_VARIANCE).contains(&p[i][i]), "{p:?}");
    }
    assert!(cholesky(&p).is_some(), "not positive definite {p:?}");
}

#[test]
fn first_fix_initializes_then_odometry_moves_the_state() {
    let mut f = filter();
    assert_eq!(f.state().status, Status::Initializing);
    // Before a fix, predict changes nothing.
    f.predict(
        Odometry {
            dx_m: 5.0,
            dy_m: 0.0,
            dyaw_rad: 0.0,
        },
        &q_odo(),
    )
    .unwrap();
    assert_eq!(f.state(), &FilterState::default());
    assert_eq!(
        f.update(&fix(100.0, 200.0, PI / 2.0)).unwrap(),
        Status::Reinitialized
    );
    assert_eq!(f.state().reinitializations, 0);
    assert!((f.state().down_m - 0.5).abs() < 1e-6 && (f.state().roll - 0.01).abs() < 1e-5);
    // Facing east (yaw π/2): 10 m forward, 1 m right is 10 m east, 1 m south.
    f.predict(
        Odometry {
            dx_m: 10.0,
            dy_m: 1.0,
            dyaw_rad: 0.1,
        },
        &q_odo(),
    )
    .unwrap();
    let s = f.state();
    assert!(
        (s.pose.northing - 99.0).abs() < 1e-3 && (s.pose.easting - 210.0).abs() < 1e-3,
        "{s:?}"
    );
    assert!((s.pose.yaw - (PI / 2.0 + 0.1)).abs() < 1e-5);
    assert_healthy(&f);
}

#[test]
fn noisy_fixes_on_a_straight_road_are_smoothed() {
    let mut f = filter();
    let mut raw = 0.0f32;
    let mut filtered = 0.0f32;
    let mut seed = 12345u32;
    let mut noise = || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (seed >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0
    };
    for k in 0..200 {
        let truth = 2.0 * k as f32;
        if k > 0 {
            f.predict(
                Odometry {
                    dx_m: 2.0,
                    dy_m: 0.0,
                    dyaw_rad: 0.0,
                },
                &q_odo(),
            )
            .unwrap();
        }
        let (dn, de) = (6.0 * noise(), 3.0 * noise());
        f.update(&fix(truth + dn, de, 0.0)).unwrap();
        if k >= 20 {
            raw += libm::sqrtf(dn * dn + de * de);
            let s = f.state();
            filtered += libm::hypotf(s.pose.northing - truth, s.pose.easting);
        }
        assert_healthy(&f);
    }
    assert!(filtered < raw / 3.0, "filtered {filtered} vs raw {raw}");
    assert_eq!(f.state().rejected, 0);
}

#[test]
fn an_outlier_is_gated_and_counted() {
    let mut f = filter();
    f.update(&fix(0.0, 0.0, 0.0)).unwrap();
    for _ in 0..5 {
        f.update(&fix(0.0, 0.0, 0.0)).unwrap();
    }
    let before = f.state().pose;
    assert_eq!(
        f.update(&fix(300.0, -50.0, 0.0)).unwrap(),
        Status::RejectedLastFix
    );
    let s = f.state();
    assert_eq!((s.rejected, s.consecutive_rejections), (1, 1));
    assert_eq!(s.pose, before);
    assert!(s.last_distance2 > CHI2_3DOF_99);
    assert_eq!(f.update(&fix(0.5, 0.0, 0.0)).unwrap(), Status::Tracking);
    assert_eq!(f.state().consecutive_rejections, 0);
}

#[test]
fn a_kidnapped_filter_reinitializes_after_max_rejections() {
    let mut f = filter();
    f.init(
        ORIGIN,
        PlanarPose {
            northing: 200.0,
            easting: 0.0,
            yaw: PI / 2.0,
        },
        &diagonal([1.0, 1.0, 1e-3]),
    )
    .unwrap();
    let k = f.config().max_rejections;
    for i in 1..k {
        assert_eq!(
            f.update(&fix(0.0, 0.0, 0.0)).unwrap(),
            Status::RejectedLastFix,
            "fix {i}"
        );
    }
    assert_eq!(
        f.update(&fix(0.0, 0.0, 0.0)).unwrap(),
        Status::Reinitialized
    );
    let s = f.state();
    assert_eq!(
        (s.pose.northing, s.pose.easting, s.pose.yaw),
        (0.0, 0.0, 0.0)
    );
    assert_eq!(s.reinitializations, 1);
    assert_healthy(&f);
}

#[test]
fn a_covariance_past_the_bound_reinitializes_at_the_next_fix() {
    let mut f = filter();
    f.update(&fix(0.0, 0.0, 0.0)).unwrap();
    // 1 km of σ in one step.
    f.predict(Odometry::default(), &diagonal([1e6, 1e6, 0.0]))
        .unwrap();
    assert_eq!(
        f.update(&fix(900.0, 900.0, 1.0)).unwrap(),
        Status::Reinitialized
    );
    assert_eq!(f.state().pose.northing, 900.0);
}

#[test]
fn yaw_wraps_across_the_seam() {
    let mut f = filter();
    f.update(&fix(0.0, 0.0, PI - 0.01)).unwrap();
    // A fix at −π + 0.01 is 0.02 rad away, not 2π − 0.02.
    assert_eq!(
        f.update(&fix(0.0, 0.0, -PI + 0.01)).unwrap(),
        Status::Tracking
    );
    let yaw = f.state().pose.yaw;
    assert!(yaw.abs() > PI - 0.02, "{yaw}");
    // Turning through the seam by odometry.
    f.predict(
        Odometry {
            dx_m: 1.0,
            dy_m: 0.0,
            dyaw_rad: 0.5,
        },
        &q_odo(),
    )
    .unwrap();
    assert!((f.state().pose.yaw - wrap_angle(yaw + 0.5)).abs() < 1e-6);
    assert!(f.state().pose.yaw < 0.0);
    assert_healthy(&f);
}

#[test]
fn bad_inputs_are_refused_and_leave_the_state_unchanged() {
    let mut f = filter();
    f.update(&fix(10.0, 20.0, 0.3)).unwrap();
    let before = *f.state();
    let nan = f32::NAN;
    for o in [
        Odometry {
            dx_m: nan,
            dy_m: 0.0,
            dyaw_rad: 0.0,
        },
        Odometry {
            dx_m: 0.0,
            dy_m: f32::INFINITY,
            dyaw_rad: 0.0,
        },
        Odometry {
            dx_m: 0.0,
            dy_m: 0.0,
            dyaw_rad: nan,
        },
        Odometry {
            dx_m: 1e9,
            dy_m: 0.0,
            dyaw_rad: 0.0,
        },
        Odometry {
            dx_m: 0.0,
            dy_m: 0.0,
            dyaw_rad: 100.0,
        },
    ] {
        assert_eq!(f.predict(o, &q_odo()), Err(Error::BadOdometry), "{o:?}");
    }
    let mut q = q_odo();
    q[1][2] = nan;
    assert_eq!(
        f.predict(Odometry::default(), &q),
        Err(Error::BadCovariance)
    );
    assert_eq!(
        f.predict(Odometry::default(), &diagonal([-1.0, 1.0, 1.0])),
        Err(Error::BadCovariance)
    );
    let mut p = fix(0.0, 0.0, 0.0);
    p.local[0] = nan;
    assert_eq!(f.update(&p), Err(Error::NonFinitePose));
    let mut p = fix(0.0, 0.0, 0.0);
    p.q[3] = f32::INFINITY;
    assert_eq!(f.update(&p), Err(Error::NonFinitePose));
    assert_eq!(f.update(&fix(1e9, 0.0, 0.0)), Err(Error::NonFinitePose));
    assert_eq!(f.state(), &before);
    assert_eq!(
        f.init(
            ORIGIN,
            PlanarPose {
                northing: nan,
                easting: 0.0,
                yaw: 0.0
            },
            &q_odo()
        ),
        Err(Error::NonFinitePose)
    );
    assert_eq!(f.state(), &before);
}

#[test]
fn zero_and_huge_covariances_keep_the_state_finite_and_positive_definite() {
    let mut f = filter();
    f.update(&fix(0.0, 0.0, 0.0)).unwrap();
    let big = f32::MAX;
    for q in [
        [[0.0; 3]; 3],
        [[big, big, big], [big, big, big], [big, big, big]],
        [[1.0, 5.0, -5.0], [5.0, 1.0, 5.0], [-5.0, 5.0, 1.0]],
        diagonal([1e-30, 1e30, 1e-30]),
    ] {
        f.predict(
            Odometry {
                dx_m: 1.0,
                dy_m: 0.5,
                dyaw_rad: 0.01,
            },
            &q,
        )
        .unwrap();
        assert_healthy(&f);
        f.update(&fix(1.0, 0.5, 0.01)).unwrap();
        assert_healthy(&f);
    }
    // Long dead reckoning saturates at MAX_VARIANCE, never inf.
    for _ in 0..1000 {
        f.predict(
            Odometry {
                dx_m: 900.0,
                dy_m: -900.0,
                dyaw_rad: 6.0,
            },
            &diagonal([1e9, 1e9, 1e9]),
        )
        .unwrap();
    }
    assert_healthy(&f);
    assert_eq!(
        f.update(&fix(5.0, 5.0, 0.0)).unwrap(),
        Status::Reinitialized
    );
    assert_healthy(&f);
}

#[test]
fn configs_are_checked() {
    let mut c = FilterConfig::new(NOISE);
    c.fix_noise.yaw_rad = 0.0;
    assert_eq!(PoseFilter::new(c), Err(Error::BadFilterConfig));
    let mut c = FilterConfig::new(NOISE);
    c.gate_chi2 = f32::NAN;
    assert_eq!(PoseFilter::new(c), Err(Error::BadFilterConfig));
    let mut c = FilterConfig::new(NOISE);
    c.max_rejections = 0;
    assert_eq!(PoseFilter::new(c), Err(Error::BadFilterConfig));
}

#[test]
fn bits_reflect_the_state() {
    let mut f = filter();
    f.update(&fix(3.0, 4.0, 0.2)).unwrap();
    let b = f.bits();
    assert_eq!(f32::from_bits(b[0]), 3.0);
    assert_eq!(f32::from_bits(b[1]), 4.0);
    assert_eq!(b[15] & 0xff, Status::Reinitialized as u32);
}

#[test]
fn small_steps_far_from_the_equator_are_integrated_exactly_enough() {
    // 0.4 m steps: in absolute f32 northing (0.5 m resolution) they would
    // round away; locally they add up.
    let mut f = filter();
    f.update(&fix(0.0, 0.0, 0.0)).unwrap();
    for _ in 0..1000 {
        f.predict(
            Odometry {
                dx_m: 0.4,
                dy_m: 0.0,
                dyaw_rad: 0.0,
            },
            &q_odo(),
        )
        .unwrap();
    }
    assert!(
        (f.state().pose.northing - 400.0).abs() < 0.05,
        "{:?}",
        f.state().pose
    );
    assert_eq!(f.state().origin, ORIGIN);
}

#[test]
fn a_fix_from_another_origin_reinitializes() {
    let mut f = filter();
    f.update(&fix(0.0, 0.0, 0.0)).unwrap();
    f.update(&fix(1.0, 0.0, 0.0)).unwrap();
    let mut other = fix(500.0, 0.0, 0.0);
    other.origin = [0.0; 3];
    assert_eq!(f.update(&other).unwrap(), Status::Reinitialized);
    assert_eq!(
        (f.state().origin, f.state().pose.northing),
        ([0.0; 3], 500.0)
    );
}
