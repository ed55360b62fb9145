//! The network's output as a pose: the translation denormalised with the
//! training set's statistics, the rotation from log q by the exponential
//! map. All arithmetic is IEEE-754 single precision plus `libm` (a
//! software `sinf`/`cosf`/`sqrtf`), so the bits are the same on every
//! target; no fused multiply-add is used.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::error::Error;

/// A 6-DoF pose estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Translation in metres (northing, easting, down).
    pub translation: Vector3<f32>,
    /// Rotation (unit quaternion, w ≥ 0 hemisphere as trained).
    pub rotation: UnitQuaternion<f32>,
    /// The raw translation output, normalised.
    pub p_norm: [f32; 3],
    /// The raw rotation output, log q.
    pub log_q: [f32; 3],
    /// `rotation` as (w, x, y, z), the exact bits the exponential map gave.
    pub q: [f32; 4],
    /// The translation relative to [`Self::origin`], `p_norm·std`, at full
    /// f32 precision (a UTM northing in f32 has a 0.5 m step; this does
    /// not): what the pose filter works in.
    pub local: [f32; 3],
    /// The map origin `local` is relative to: the training set's mean
    /// translation (the blob's `translation_mean`).
    pub origin: [f32; 3],
}

/// The exponential map of a pure quaternion: `exp(v) = (cos‖v‖, v/‖v‖·sin‖v‖)`,
/// `(1, 0, 0, 0)` for `v = 0`. Returns (w, x, y, z).
pub fn exp_map(v: [f32; 3]) -> [f32; 4] {
    let [x, y, z] = v;
    let norm = libm::sqrtf(x * x + y * y + z * z);
    if !norm.is_finite() || norm <= 0.0 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let k = libm::sinf(norm) / norm;
    [libm::cosf(norm), x * k, y * k, z * k]
}

/// f32 words in [`Pose::bits`].
pub const POSE_BITS_WORDS: usize = 13;

impl Pose {
    /// The pose's bit patterns, in the order golden vectors store them:
    /// p_norm (3), log q (3), translation (3), q as w, x, y, z (4).
    pub fn bits(&self) -> [u32; POSE_BITS_WORDS] {
        let t = [self.translation.x, self.translation.y, self.translation.z];
        let mut w = [0u32; POSE_BITS_WORDS];
        let values = self
            .p_norm
            .iter()
            .chain(&self.log_q)
            .chain(&t)
            .chain(&self.q);
        for (slot, v) in w.iter_mut().zip(values) {
            *slot = v.to_bits();
        }
        w
    }

    /// The pose from raw outputs: `p = p_norm·std + mean`, `q = exp(log q)`;
    /// [`Error::NonFinitePose`] if any of it is not finite (a validated blob
    /// cannot produce that; the check keeps a non-finite pose from ever
    /// reaching a caller).
    pub fn from_outputs(
        p_norm: [f32; 3],
        log_q: [f32; 3],
        mean: [f32; 3],
        std: [f32; 3],
    ) -> Result<Self, Error> {
        let pose = Self::compute(p_norm, log_q, mean, std);
        // exp_map falls back to the identity when ‖log q‖ overflows: that
        // is not a pose either.
        let [x, y, z] = log_q;
        let finite = libm::sqrtf(x * x + y * y + z * z).is_finite()
            && pose
                .p_norm
                .iter()
                .chain(&pose.log_q)
                .chain(pose.translation.iter())
                .chain(&pose.q)
                .chain(&pose.local)
                .all(|v| v.is_finite());
        if finite {
            Ok(pose)
        } else {
            Err(Error::NonFinitePose)
        }
    }

    fn compute(p_norm: [f32; 3], log_q: [f32; 3], mean: [f32; 3], std: [f32; 3]) -> Self {
        let [n0, n1, n2] = p_norm;
        let [s0, s1, s2] = std;
        let local = [n0 * s0, n1 * s1, n2 * s2];
        let [l0, l1, l2] = local;
        let [m0, m1, m2] = mean;
        let p = [l0 + m0, l1 + m1, l2 + m2];
        let q = exp_map(log_q);
        let [w, qx, qy, qz] = q;
        let [px, py, pz] = p;
        Self {
            translation: Vector3::new(px, py, pz),
            rotation: UnitQuaternion::new_unchecked(Quaternion::new(w, qx, qy, qz)),
            p_norm,
            log_q,
            q,
            local,
            origin: mean,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_map_is_unit_and_inverts_the_log() {
        for v in [
            [0.0, 0.0, 0.0],
            [0.1, -0.2, 0.3],
            [1.5, 0.0, 0.0],
            [0.0, 0.0, -3.0],
        ] {
            let [w, x, y, z] = exp_map(v);
            let n = (w * w + x * x + y * y + z * z).sqrt();
            assert!((n - 1.0).abs() < 1e-6, "{v:?}");
            // log q = v/‖v‖·acos(w).
            let s = (x * x + y * y + z * z).sqrt();
            if s > 0.0 {
                let angle = w.acos();
                for (a, b) in [x, y, z].iter().zip(v) {
                    assert!((a / s * angle - b).abs() < 1e-5, "{v:?}");
                }
            }
        }
        assert_eq!(exp_map([f32::NAN, 0.0, 0.0]), [1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn denormalises_translation() {
        let p = Pose::from_outputs(
            [1.0, -2.0, 0.5],
            [0.0; 3],
            [10.0, 20.0, 0.0],
            [2.0, 0.5, 4.0],
        )
        .unwrap();
        assert_eq!(p.translation, Vector3::new(12.0, 19.0, 2.0));
        assert_eq!(p.rotation.quaternion().w, 1.0);
    }

    #[test]
    fn a_non_finite_pose_is_an_error() {
        let big = [f32::MAX, 0.0, 0.0];
        assert_eq!(
            Pose::from_outputs(big, [0.0; 3], [0.0; 3], [10.0; 3]),
            Err(Error::NonFinitePose)
        );
        assert_eq!(
            Pose::from_outputs([0.0; 3], [f32::NAN, 0.0, 0.0], [0.0; 3], [1.0; 3]),
            Err(Error::NonFinitePose)
        );
        // ‖log q‖ overflows: not silently the identity.
        assert_eq!(
            Pose::from_outputs([0.0; 3], [3.0e19, 0.0, 0.0], [0.0; 3], [1.0; 3]),
            Err(Error::NonFinitePose)
        );
    }
}
