//! Poses as the network regresses them: translation normalized by
//! the training set's mean and std, rotation as log q of the unit
//! quaternion (hemisphere fixed, q₀ ≥ 0); and the paper's error measures.

use crate::dataset::oxford::GlobalPose;

/// Unit quaternion (w, x, y, z) of NED roll, pitch, yaw (z-y-x order).
pub fn quaternion(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll / 2.0).sin_cos();
    let (sp, cp) = (pitch / 2.0).sin_cos();
    let (sy, cy) = (yaw / 2.0).sin_cos();
    let q = [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ];
    if q[0] < 0.0 {
        q.map(|v| -v)
    } else {
        q
    }
}

/// log q = v/‖v‖·acos(w) of a unit quaternion with w ≥ 0.
pub fn log_quaternion(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let n = (x * x + y * y + z * z).sqrt();
    if n < 1e-12 {
        return [0.0; 3];
    }
    let k = w.clamp(-1.0, 1.0).acos() / n;
    [x * k, y * k, z * k]
}

/// exp of a pure quaternion (the inverse of [`log_quaternion`]).
pub fn exp_quaternion(v: [f64; 3]) -> [f64; 4] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n < 1e-12 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let k = n.sin() / n;
    [n.cos(), v[0] * k, v[1] * k, v[2] * k]
}

/// Rotation error in degrees: 2·acos|⟨q, q̂⟩|.
pub fn rotation_error_deg(a: [f64; 4], b: [f64; 4]) -> f64 {
    let dot: f64 = a
        .iter()
        .zip(&b)
        .map(|(x, y)| x * y)
        .sum::<f64>()
        .abs()
        .min(1.0);
    2.0 * dot.acos().to_degrees()
}

/// A scan's target: position (northing, easting, down) and log q.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Metres.
    pub p: [f64; 3],
    /// log q.
    pub log_q: [f64; 3],
}

impl From<&GlobalPose> for Target {
    fn from(g: &GlobalPose) -> Self {
        Self {
            p: [g.northing, g.easting, g.down],
            log_q: log_quaternion(quaternion(g.roll, g.pitch, g.yaw)),
        }
    }
}

/// A normalized position back in metres, `p_norm · std + mean` per axis in
/// f32 (the arithmetic of the core's pose output).
pub fn denormalize(p_norm: [f32; 3], mean: [f32; 3], std: [f32; 3]) -> [f32; 3] {
    core::array::from_fn(|k| p_norm[k] * std[k] + mean[k])
}

/// Per-axis mean and standard deviation of the targets' positions.
pub fn normalization(targets: &[Target]) -> ([f32; 3], [f32; 3]) {
    let n = targets.len().max(1) as f64;
    let mean: [f64; 3] = core::array::from_fn(|i| targets.iter().map(|t| t.p[i]).sum::<f64>() / n);
    let std: [f64; 3] = core::array::from_fn(|i| {
        (targets
            .iter()
            .map(|t| (t.p[i] - mean[i]).powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
            .max(1e-3)
    });
    (mean.map(|v| v as f32), std.map(|v| v as f32))
}

/// Yaw (rad, Z-Y-X) of a unit quaternion (w, x, y, z).
pub fn yaw_of([w, x, y, z]: [f64; 4]) -> f64 {
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_and_exp_invert_and_fix_the_hemisphere() {
        for (r, p, y) in [
            (0.0, 0.0, 0.0),
            (0.01, -0.02, 1.0),
            (0.0, 0.0, 3.1),
            (0.1, 0.05, -2.5),
        ] {
            let q = quaternion(r, p, y);
            assert!(q[0] >= 0.0);
            let back = exp_quaternion(log_quaternion(q));
            assert!(rotation_error_deg(q, back) < 1e-6, "{r} {p} {y}");
        }
        // A pure yaw of θ is a rotation of θ.
        let e = rotation_error_deg(quaternion(0.0, 0.0, 0.0), quaternion(0.0, 0.0, 0.5));
        assert!((e - 0.5f64.to_degrees()).abs() < 1e-9);
    }
}
