//! The fix covariance of a model, calibrated on held-out scans.
//!
//! The filter needs each fix's error covariance. The geometry-aware loss's
//! learned β and γ are the network's homoscedastic uncertainty, but they
//! measure the *training* error (which is lower than on a new traversal)
//! as a Laplace scale of the normalized L1 error, summed over the axes; a
//! covariance in metres and radians, split along and across the direction
//! of travel (where the network's errors differ: a road looks alike along
//! itself), is what the filter uses. So `radarloc pack --fix-noise-data`
//! runs the int8 model on held-out scans (the validation traversal, never a
//! test one) and stores robust σs — 1.4826 × the median absolute error,
//! which a few far-off fixes (the ones the gate rejects) do not inflate —
//! in the blob (`fix_noise`, format version 3).

use radarloc_core::filter::FixNoise;

use crate::eval::ScanResult;
use crate::pose::{exp_quaternion, yaw_of};
use crate::tracking::odometry::seed_of;

/// The estimate's error in the true vehicle frame: along-track and
/// across-track (m), yaw (rad, wrapped).
pub fn vehicle_frame_error(r: &ScanResult) -> [f64; 3] {
    let yaw = yaw_of(exp_quaternion(r.truth.log_q));
    let (dn, de) = (r.p[0] - r.truth.p[0], r.p[1] - r.truth.p[1]);
    let (s, c) = yaw.sin_cos();
    let dyaw = crate::dataset::oxford::wrap_angle(yaw_of(r.q) - yaw);
    [c * dn + s * de, -s * dn + c * de, dyaw]
}

fn robust_sigma(mut v: Vec<f64>) -> f64 {
    v.iter_mut().for_each(|x| *x = x.abs());
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    };
    1.4826 * median
}

/// Robust per-axis σ of `results`' errors (at least 3 scans), bounded to
/// what the blob accepts.
pub fn calibrate(results: &[ScanResult]) -> Option<FixNoise> {
    if results.len() < 3 {
        return None;
    }
    let errors: Vec<[f64; 3]> = results.iter().map(vehicle_frame_error).collect();
    let axis = |k: usize| {
        let s = robust_sigma(errors.iter().map(|e| e[k]).collect()) as f32;
        s.clamp(
            radarloc_core::blob::MIN_FIX_SIGMA,
            radarloc_core::blob::MAX_FIX_SIGMA,
        )
    };
    Some(FixNoise {
        along_m: axis(0),
        across_m: axis(1),
        yaw_rad: axis(2),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::{log_quaternion, quaternion, Target};

    #[test]
    fn errors_split_along_and_across_the_heading() {
        // Heading east (yaw π/2): a 3 m easting error is along-track.
        let truth = Target {
            p: [100.0, 200.0, 0.0],
            log_q: log_quaternion(quaternion(0.0, 0.0, std::f64::consts::FRAC_PI_2)),
        };
        let r = ScanResult {
            truth,
            p: [99.0, 203.0, 0.0],
            q: quaternion(0.0, 0.0, std::f64::consts::FRAC_PI_2 + 0.1),
            translation_m: 0.0,
            rotation_deg: 0.0,
        };
        let [along, across, yaw] = vehicle_frame_error(&r);
        assert!(
            (along - 3.0).abs() < 1e-9 && (across - 1.0).abs() < 1e-9,
            "{along} {across}"
        );
        assert!((yaw - 0.1).abs() < 1e-9);
        let many: Vec<ScanResult> = (0..9).map(|_| r).collect();
        let n = calibrate(&many).unwrap();
        assert!(
            (n.along_m - 4.4478).abs() < 1e-3 && (n.across_m - 1.4826).abs() < 1e-3,
            "{n:?}"
        );
        assert!(calibrate(&many[..2]).is_none());
    }
}

/// One held-out sequence for [`tune`]: its int8 fixes, scan timestamps and
/// exact odometry.
#[derive(Clone, Debug)]
pub struct HeldOut {
    /// Sequence name (seeds its odometry noise).
    pub name: String,
    /// The int8 fixes, in time order.
    pub fixes: Vec<ScanResult>,
    /// Their scan timestamps.
    pub timestamps: Vec<i64>,
    /// The sequence's exact scan-to-scan odometry.
    pub odometry: Vec<crate::dataset::oxford::OdometryRecord>,
}

/// Position and yaw inflation factors [`tune`] tries.
pub const POSITION_FACTORS: [f32; 4] = [1.0, 1.5, 2.0, 3.0];
/// See [`POSITION_FACTORS`].
pub const YAW_FACTORS: [f32; 4] = [1.0, 3.0, 10.0, 30.0];

/// The fix noise the filter should use: `base` (the per-scan robust σ)
/// inflated by the factors that minimize the filtered mean error on
/// `held_out` with `noise` odometry. A network's errors on consecutive
/// scans are correlated (a stretch of road looks alike), so each fix
/// carries less information than its per-scan σ says; the yaw of a fix
/// even less, since odometry's heading is far better over a few seconds.
/// Returns the noise and the factors chosen.
pub fn tune(
    held_out: &[HeldOut],
    base: FixNoise,
    noise: crate::tracking::odometry::OdometryNoise,
    origin: [f32; 3],
) -> Result<(FixNoise, [f32; 2]), radarloc_core::Error> {
    use crate::tracking::run::{track, TrackConfig};
    let mut best: Option<(f64, FixNoise, [f32; 2])> = None;
    for &p in &POSITION_FACTORS {
        for &y in &YAW_FACTORS {
            let fix = FixNoise {
                along_m: base.along_m * p,
                across_m: base.across_m * p,
                yaw_rad: base.yaw_rad * y,
            };
            let (mut sum, mut n) = (0.0, 0usize);
            for h in held_out {
                let cfg = TrackConfig {
                    filter: radarloc_core::filter::FilterConfig::new(fix),
                    noise,
                    seed: seed_of(&h.name),
                    origin,
                };
                let t = track(&h.fixes, &h.timestamps, &h.odometry, &cfg, None)?;
                sum += t.filtered.iter().map(|r| r.translation_m).sum::<f64>();
                n += t.filtered.len();
            }
            let mean = sum / n.max(1) as f64;
            if best.as_ref().is_none_or(|b| mean < b.0) {
                best = Some((mean, fix, [p, y]));
            }
        }
    }
    Ok(best.map_or((base, [1.0, 1.0]), |(_, f, k)| (f, k)))
}
