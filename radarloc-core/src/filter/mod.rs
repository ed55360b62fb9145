//! An on-device pose filter: RadarLoc fixes fused with odometry.
//!
//! A single scan's pose is noisy and now and then far off; a car always has
//! odometry. [`PoseFilter`] is an extended Kalman filter on the planar pose
//! (northing, easting, yaw) — the three degrees of freedom odometry
//! observes — with height, roll and pitch passed through from the latest
//! accepted fix:
//!
//! - [`PoseFilter::predict`] composes an odometry increment given in the
//!   vehicle frame (x forward, y right, yaw about down: the Oxford
//!   convention) with its covariance;
//! - [`PoseFilter::update`] fuses one RadarLoc [`Pose`], with the fix
//!   covariance of [`FilterConfig::fix_noise`] (along-track, across-track,
//!   yaw; in the vehicle frame, rotated into the world at the update),
//!   gated by the Mahalanobis distance (χ², 3 degrees of freedom): a fix
//!   beyond the gate is counted, not applied;
//! - after [`FilterConfig::max_rejections`] consecutive rejections, or once
//!   the position σ has grown past [`FilterConfig::max_position_sigma_m`],
//!   the next fix re-initializes the filter (a kidnapped car recovers);
//! - [`PoseFilter::state`] is the pose, its covariance and a [`Status`].
//!
//! Positions are local: relative to the map origin the fixes carry
//! ([`Pose::origin`], the model's training-set mean), from
//! [`Pose::local`]. A UTM northing in f32 moves in 0.5 m steps, too coarse
//! to integrate 0.4 m odometry steps on; offsets of a few km keep 0.25 mm.
//! A fix with another origin (another model) re-initializes the filter.
//!
//! Numerics: all f32, no fused multiply-add, `libm` for sin/cos/atan2/sqrt,
//! so host and target compute the same bits. Every covariance is
//! symmetrized, its variances kept in [[`MIN_VARIANCE`], [`MAX_VARIANCE`]]
//! and it is positive definite (off-diagonal terms are dropped otherwise);
//! the update uses the Joseph form. A non-finite odometry increment, fix or
//! covariance, a negative variance, or an increment beyond
//! [`MAX_STEP_M`] / [`MAX_STEP_RAD`] is refused with an [`Error`] and
//! leaves the state as it was; yaw is kept in [−π, π] and innovations are
//! wrapped, so the ±π seam is invisible.
//!
//! ```
//! use radarloc_core::filter::{FilterConfig, FixNoise, Odometry, PoseFilter, Status};
//! use radarloc_core::Pose;
//!
//! // The fix noise comes from the blob (`Model::fix_noise`) when calibrated.
//! let noise = FixNoise { along_m: 4.0, across_m: 2.0, yaw_rad: 0.02 };
//! let mut filter = PoseFilter::new(FilterConfig::new(noise))?;
//! // Two scans' poses (here made from raw outputs; normally `Interpreter`'s).
//! let (mean, std) = ([5_735_600.0, 620_400.0, 0.0], [100.0, 100.0, 1.0]);
//! let first = Pose::from_outputs([0.10, 0.20, 0.0], [0.0, 0.0, 0.0], mean, std)?;
//! let second = Pose::from_outputs([0.11, 0.20, 0.0], [0.0, 0.0, 0.0], mean, std)?;
//! assert_eq!(filter.update(&first)?, Status::Reinitialized);
//! // 1 m forward (north, yaw 0) since the last scan, with its covariance.
//! let q = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 1e-6]];
//! filter.predict(Odometry { dx_m: 1.0, dy_m: 0.0, dyaw_rad: 0.0 }, &q)?;
//! assert_eq!(filter.update(&second)?, Status::Tracking);
//! let s = filter.state();
//! assert!((s.pose.northing - 11.0).abs() < 0.1); // local: relative to s.origin
//! # Ok::<(), radarloc_core::Error>(())
//! ```

mod linalg;

use nalgebra::UnitQuaternion;

use linalg::{
    add, cholesky, cholesky_solve, congruence, diagonal, identity_minus, mul, mul_vec, sanitize,
    transpose, yaw_rotation,
};
pub use linalg::{wrap_angle, Mat3, Vec3, MAX_VARIANCE, MIN_VARIANCE};

use crate::error::Error;
use crate::pose::Pose;

/// The largest odometry translation one step may carry (m).
pub const MAX_STEP_M: f32 = 1000.0;
/// The largest odometry rotation one step may carry (rad).
pub const MAX_STEP_RAD: f32 = core::f32::consts::TAU;
/// The largest |northing| or |easting| a fix may have (m).
pub const MAX_COORDINATE_M: f32 = 1.0e7;
/// χ² with 3 degrees of freedom at 99 %.
pub const CHI2_3DOF_99: f32 = 11.345;

/// One-σ error of a RadarLoc fix, in the vehicle frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixNoise {
    /// Along the direction of travel (m).
    pub along_m: f32,
    /// Across it (m).
    pub across_m: f32,
    /// Yaw (rad).
    pub yaw_rad: f32,
}

/// Filter parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterConfig {
    /// The fix covariance (calibrated per model: see `radarloc
    /// calibrate-filter`).
    pub fix_noise: FixNoise,
    /// Mahalanobis gate on the squared distance (χ², 3 dof).
    pub gate_chi2: f32,
    /// Consecutive rejections after which the next fix re-initializes.
    pub max_rejections: u16,
    /// Position σ (the larger axis) past which the next fix re-initializes.
    pub max_position_sigma_m: f32,
}

impl FilterConfig {
    /// Defaults around `fix_noise`: the 99 % gate, 5 rejections (1.25 s at
    /// 4 Hz), 50 m.
    pub const fn new(fix_noise: FixNoise) -> Self {
        Self {
            fix_noise,
            gate_chi2: CHI2_3DOF_99,
            max_rejections: 5,
            max_position_sigma_m: 50.0,
        }
    }

    fn check(&self) -> Result<(), Error> {
        let n = self.fix_noise;
        let positive = |v: f32| v.is_finite() && v > 0.0;
        // The blob's bounds: σ² then stays finite and above MIN_VARIANCE·1e-2.
        let sigma = |v: f32| (crate::blob::MIN_FIX_SIGMA..=crate::blob::MAX_FIX_SIGMA).contains(&v);
        if sigma(n.along_m)
            && sigma(n.across_m)
            && sigma(n.yaw_rad)
            && positive(self.gate_chi2)
            && positive(self.max_position_sigma_m)
            && self.max_rejections > 0
        {
            Ok(())
        } else {
            Err(Error::BadFilterConfig)
        }
    }
}

/// A planar pose: northing, easting (m, relative to the map origin), yaw
/// (rad, from north towards east).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PlanarPose {
    /// Northing (m).
    pub northing: f32,
    /// Easting (m).
    pub easting: f32,
    /// Yaw in [−π, π].
    pub yaw: f32,
}

impl PlanarPose {
    fn vec(&self) -> Vec3 {
        [self.northing, self.easting, self.yaw]
    }
}

/// An odometry increment in the vehicle frame at the start of the step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Odometry {
    /// Forward (m).
    pub dx_m: f32,
    /// Right (m).
    pub dy_m: f32,
    /// Yaw change (rad).
    pub dyaw_rad: f32,
}

/// What the filter is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Status {
    /// No fix yet: the state is meaningless.
    #[default]
    Initializing = 0,
    /// The last fix was accepted.
    Tracking = 1,
    /// The last fix was beyond the gate and not applied.
    RejectedLastFix = 2,
    /// The last fix re-initialized the filter (the first fix, after
    /// `max_rejections` rejections, or past `max_position_sigma_m`).
    Reinitialized = 3,
}

/// The filter's output.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FilterState {
    /// The planar pose, relative to `origin`.
    pub pose: PlanarPose,
    /// The map origin (northing, easting, down; m) of the fixes.
    pub origin: [f32; 3],
    /// Its covariance (northing, easting, yaw), m² and rad².
    pub covariance: Mat3,
    /// Down (m, relative to the origin) of the latest accepted fix.
    pub down_m: f32,
    /// Roll (rad).
    pub roll: f32,
    /// Pitch (rad).
    pub pitch: f32,
    /// What the last update did.
    pub status: Status,
    /// The last fix's squared Mahalanobis distance (0 when it initialized).
    pub last_distance2: f32,
    /// Fixes seen.
    pub fixes: u32,
    /// Fixes rejected in total.
    pub rejected: u32,
    /// Rejections in a row.
    pub consecutive_rejections: u16,
    /// Re-initializations after the first fix.
    pub reinitializations: u32,
}

impl FilterState {
    /// The full orientation (roll, pitch, filtered yaw) as a unit quaternion.
    pub fn rotation(&self) -> UnitQuaternion<f32> {
        UnitQuaternion::from_euler_angles(self.roll, self.pitch, self.pose.yaw)
    }
}

/// A fix's planar pose and pass-through axes, checked.
struct Fix {
    origin: [f32; 3],
    planar: PlanarPose,
    down_m: f32,
    roll: f32,
    pitch: f32,
}

impl Fix {
    fn of(pose: &Pose) -> Result<Self, Error> {
        let [w, x, y, z] = pose.q;
        let [n, e, d] = pose.local;
        let finite = pose.q.iter().all(|v| v.is_finite())
            && pose.local.iter().chain(&pose.origin).all(|v| v.is_finite());
        if !finite || n.abs() > MAX_COORDINATE_M || e.abs() > MAX_COORDINATE_M {
            return Err(Error::NonFinitePose);
        }
        // Z-Y-X Euler angles of the unit quaternion, with `libm` (not the
        // platform's atan2f) so that every target gets the same bits.
        let roll = libm::atan2f(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
        let pitch = libm::asinf((2.0 * (w * y - z * x)).clamp(-1.0, 1.0));
        let yaw = libm::atan2f(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
        if !(roll.is_finite() && pitch.is_finite() && yaw.is_finite()) {
            return Err(Error::NonFinitePose);
        }
        Ok(Self {
            origin: pose.origin,
            planar: PlanarPose {
                northing: n,
                easting: e,
                yaw: wrap_angle(yaw),
            },
            down_m: d,
            roll,
            pitch,
        })
    }
}

/// The filter. `Copy`, 100-odd bytes, no heap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseFilter {
    config: FilterConfig,
    state: FilterState,
}

impl PoseFilter {
    /// A filter waiting for its first fix.
    pub fn new(config: FilterConfig) -> Result<Self, Error> {
        config.check()?;
        Ok(Self {
            config,
            state: FilterState::default(),
        })
    }

    /// The configuration.
    pub const fn config(&self) -> &FilterConfig {
        &self.config
    }

    /// The current state.
    pub const fn state(&self) -> &FilterState {
        &self.state
    }

    /// Starts from a known pose relative to `origin` (e.g. the last one
    /// stored at shutdown), status [`Status::Tracking`].
    pub fn init(
        &mut self,
        origin: [f32; 3],
        pose: PlanarPose,
        covariance: &Mat3,
    ) -> Result<(), Error> {
        let p = sanitize(covariance).ok_or(Error::BadCovariance)?;
        let v = pose.vec();
        if !v.iter().chain(&origin).all(|x| x.is_finite())
            || pose.northing.abs() > MAX_COORDINATE_M
            || pose.easting.abs() > MAX_COORDINATE_M
        {
            return Err(Error::NonFinitePose);
        }
        self.state.pose = PlanarPose {
            yaw: wrap_angle(pose.yaw),
            ..pose
        };
        self.state.covariance = p;
        self.state.origin = origin;
        self.state.status = Status::Tracking;
        self.state.consecutive_rejections = 0;
        Ok(())
    }

    /// Moves the state by `odometry` (vehicle frame) with covariance `q`
    /// (forward, right, yaw). Before the first fix it does nothing.
    pub fn predict(&mut self, odometry: Odometry, q: &Mat3) -> Result<(), Error> {
        let Odometry {
            dx_m,
            dy_m,
            dyaw_rad,
        } = odometry;
        let finite = dx_m.is_finite() && dy_m.is_finite() && dyaw_rad.is_finite();
        if !finite
            || dx_m.abs() > MAX_STEP_M
            || dy_m.abs() > MAX_STEP_M
            || dyaw_rad.abs() > MAX_STEP_RAD
        {
            return Err(Error::BadOdometry);
        }
        let q = sanitize(q).ok_or(Error::BadCovariance)?;
        if self.state.status == Status::Initializing {
            return Ok(());
        }
        let s = &mut self.state;
        let yaw = s.pose.yaw;
        let (sn, cs) = (libm::sinf(yaw), libm::cosf(yaw));
        let dn = cs * dx_m - sn * dy_m;
        let de = sn * dx_m + cs * dy_m;
        // Jacobians: F of the state, G of the increment.
        let f = [[1.0, 0.0, -de], [0.0, 1.0, dn], [0.0, 0.0, 1.0]];
        let g = yaw_rotation(yaw);
        let p = add(&congruence(&f, &s.covariance), &congruence(&g, &q));
        s.pose = PlanarPose {
            northing: (s.pose.northing + dn).clamp(-MAX_COORDINATE_M, MAX_COORDINATE_M),
            easting: (s.pose.easting + de).clamp(-MAX_COORDINATE_M, MAX_COORDINATE_M),
            yaw: wrap_angle(yaw + dyaw_rad),
        };
        s.covariance = sanitize(&p).unwrap_or_else(|| diagonal([MAX_VARIANCE; 3]));
        Ok(())
    }

    /// The fix covariance at `yaw`, world frame.
    fn fix_covariance(&self, yaw: f32) -> Mat3 {
        let n = self.config.fix_noise;
        let v = diagonal([
            n.along_m * n.along_m,
            n.across_m * n.across_m,
            n.yaw_rad * n.yaw_rad,
        ]);
        let r = congruence(&yaw_rotation(yaw), &v);
        sanitize(&r).unwrap_or(v)
    }

    fn reinitialize(&mut self, fix: &Fix) {
        let r = self.fix_covariance(fix.planar.yaw);
        let s = &mut self.state;
        if s.status != Status::Initializing {
            s.reinitializations = s.reinitializations.saturating_add(1);
        }
        s.pose = fix.planar;
        s.origin = fix.origin;
        s.covariance = r;
        s.status = Status::Reinitialized;
        s.consecutive_rejections = 0;
        s.last_distance2 = 0.0;
        (s.down_m, s.roll, s.pitch) = (fix.down_m, fix.roll, fix.pitch);
    }

    /// Fuses one RadarLoc pose; returns the new status.
    pub fn update(&mut self, pose: &Pose) -> Result<Status, Error> {
        let fix = Fix::of(pose)?;
        self.state.fixes = self.state.fixes.saturating_add(1);
        let p = self.state.covariance;
        let lost = libm::sqrtf(p[0][0].max(p[1][1])) > self.config.max_position_sigma_m
            || fix.origin.map(f32::to_bits) != self.state.origin.map(f32::to_bits);
        if self.state.status == Status::Initializing || lost {
            self.reinitialize(&fix);
            return Ok(Status::Reinitialized);
        }
        let x = self.state.pose.vec();
        let z = fix.planar.vec();
        let y = [z[0] - x[0], z[1] - x[1], wrap_angle(z[2] - x[2])];
        let r = self.fix_covariance(x[2]);
        let s_mat = sanitize(&add(&p, &r)).unwrap_or_else(|| diagonal([MAX_VARIANCE; 3]));
        let Some(l) = cholesky(&s_mat) else {
            self.reinitialize(&fix);
            return Ok(Status::Reinitialized);
        };
        let s_inv_y = cholesky_solve(&l, &y);
        let d2 = y[0] * s_inv_y[0] + y[1] * s_inv_y[1] + y[2] * s_inv_y[2];
        let st = &mut self.state;
        if !d2.is_finite() || d2 > self.config.gate_chi2 {
            st.rejected = st.rejected.saturating_add(1);
            st.consecutive_rejections = st.consecutive_rejections.saturating_add(1);
            st.last_distance2 = if d2.is_finite() { d2 } else { f32::MAX };
            if st.consecutive_rejections >= self.config.max_rejections {
                self.reinitialize(&fix);
                return Ok(Status::Reinitialized);
            }
            st.status = Status::RejectedLastFix;
            return Ok(Status::RejectedLastFix);
        }
        // K = P·S⁻¹, column by column of Pᵀ = P: K row i = S⁻¹·P[i].
        let mut k = [[0.0f32; 3]; 3];
        for (row, p_row) in k.iter_mut().zip(&p) {
            *row = cholesky_solve(&l, p_row);
        }
        let dx = mul_vec(&k, &y);
        let i_k = identity_minus(&k);
        // Joseph form: (I−K)P(I−K)ᵀ + K R Kᵀ.
        let joseph = add(&congruence(&i_k, &p), &mul(&mul(&k, &r), &transpose(&k)));
        st.pose = PlanarPose {
            northing: (x[0] + dx[0]).clamp(-MAX_COORDINATE_M, MAX_COORDINATE_M),
            easting: (x[1] + dx[1]).clamp(-MAX_COORDINATE_M, MAX_COORDINATE_M),
            yaw: wrap_angle(x[2] + dx[2]),
        };
        st.covariance = sanitize(&joseph).unwrap_or(r);
        st.status = Status::Tracking;
        st.consecutive_rejections = 0;
        st.last_distance2 = d2;
        (st.down_m, st.roll, st.pitch) = (fix.down_m, fix.roll, fix.pitch);
        Ok(Status::Tracking)
    }

    /// One scan's step: [`Self::predict`] by `odometry` (if any), then
    /// [`Self::update`] with `fix`. Returns the state.
    pub fn step(
        &mut self,
        odometry: Option<(Odometry, &Mat3)>,
        fix: &Pose,
    ) -> Result<&FilterState, Error> {
        if let Some((o, q)) = odometry {
            self.predict(o, q)?;
        }
        self.update(fix)?;
        Ok(&self.state)
    }

    /// The state's bits (pose, covariance, status and counters) for
    /// conformance checks: 17 words.
    pub fn bits(&self) -> [u32; FILTER_BITS_WORDS] {
        let s = &self.state;
        let mut b = [0u32; FILTER_BITS_WORDS];
        let vals = [s.pose.northing, s.pose.easting, s.pose.yaw];
        for (slot, v) in b
            .iter_mut()
            .zip(vals.iter().chain(s.covariance.iter().flatten()))
        {
            *slot = v.to_bits();
        }
        b[12] = s.down_m.to_bits();
        b[13] = s.roll.to_bits();
        b[14] = s.pitch.to_bits();
        b[15] = u32::from(s.status as u8) | (u32::from(s.consecutive_rejections) << 16);
        b[16] = s.rejected;
        b
    }
}

/// Words of [`PoseFilter::bits`].
pub const FILTER_BITS_WORDS: usize = 17;

#[cfg(test)]
mod tests;
