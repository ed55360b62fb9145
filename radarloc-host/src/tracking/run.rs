//! The core's pose filter over a sequence: noisy odometry from the exact
//! one, each scan's int8 fix, the filtered track and its errors, and the
//! kidnapped-start experiment.

use radarloc_core::filter::{FilterConfig, Odometry, PlanarPose, PoseFilter, Status};
use radarloc_core::Pose;

use crate::dataset::oxford::OdometryRecord;
use crate::eval::ScanResult;
use crate::pose::{exp_quaternion, yaw_of};
use crate::tracking::odometry::{compose, OdometryNoise};

/// How a sequence is tracked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackConfig {
    /// The core filter's parameters.
    pub filter: FilterConfig,
    /// The odometry's noise.
    pub noise: OdometryNoise,
    /// Seed of the odometry noise.
    pub seed: u64,
    /// The model's map origin (its translation mean, m): fixes and the
    /// filter state are relative to it.
    pub origin: [f32; 3],
}

/// A sequence tracked.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Tracked {
    /// The filtered pose after each scan's update.
    pub filtered: Vec<ScanResult>,
    /// The status after each scan.
    pub status: Vec<Status>,
    /// Fixes rejected.
    pub rejected: u32,
    /// Re-initializations after the first fix.
    pub reinitializations: u32,
}

impl Tracked {
    /// Appends `other`'s scans and adds its counts (pooling sequences for
    /// an `all` row).
    pub fn append(&mut self, other: Tracked) {
        self.filtered.extend(other.filtered);
        self.status.extend(other.status);
        self.rejected += other.rejected;
        self.reinitializations += other.reinitializations;
    }
}

/// The core pose of an evaluated estimate, relative to `origin`.
fn as_core_pose(r: &ScanResult, origin: [f32; 3]) -> Pose {
    let [w, x, y, z] = r.q.map(|v| v as f32);
    let q = nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z));
    let local = [0, 1, 2].map(|i| (r.p[i] - f64::from(origin[i])) as f32);
    Pose {
        translation: nalgebra::Vector3::new(r.p[0] as f32, r.p[1] as f32, r.p[2] as f32),
        rotation: q,
        p_norm: [0.0; 3],
        log_q: [0.0; 3],
        q: [w, x, y, z],
        local,
        origin,
    }
}

/// Runs the filter over `raw` (the int8 fixes of scans at `timestamps`, in
/// time order) with `odometry` (the sequence's exact scan-to-scan records)
/// made noisy by `cfg.noise`. With `start`, the filter begins there with a
/// confident covariance (1 m, 1°) instead of waiting for the first fix.
pub fn track(
    raw: &[ScanResult],
    timestamps: &[i64],
    odometry: &[OdometryRecord],
    cfg: &TrackConfig,
    start: Option<PlanarPose>,
) -> Result<Tracked, radarloc_core::Error> {
    let noisy = cfg.noise.apply(odometry, cfg.seed);
    let mut f = PoseFilter::new(cfg.filter)?;
    if let Some(p) = start {
        let deg = 1f32.to_radians();
        f.init(
            cfg.origin,
            p,
            &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, deg * deg]],
        )?;
    }
    let mut out = Tracked {
        filtered: Vec::with_capacity(raw.len()),
        status: Vec::with_capacity(raw.len()),
        rejected: 0,
        reinitializations: 0,
    };
    for (i, r) in raw.iter().enumerate() {
        if i > 0 {
            if let Some(inc) = compose(&noisy, timestamps[i - 1], timestamps[i]) {
                let o = Odometry {
                    dx_m: inc.x as f32,
                    dy_m: inc.y as f32,
                    dyaw_rad: inc.yaw as f32,
                };
                f.predict(o, &cfg.noise.covariance(&inc))?;
            }
        }
        let status = f.update(&as_core_pose(r, cfg.origin))?;
        let s = f.state();
        let q = s.rotation().into_inner();
        let local = [s.pose.northing, s.pose.easting, s.down_m];
        let p = [0, 1, 2].map(|i| f64::from(s.origin[i]) + f64::from(local[i]));
        out.filtered.push(ScanResult::new(
            r.truth,
            p,
            [q.w, q.i, q.j, q.k].map(f64::from),
        ));
        out.status.push(status);
        out.rejected = s.rejected;
        out.reinitializations = s.reinitializations;
    }
    Ok(out)
}

/// The true planar pose of `r` moved `offset_m` north and turned
/// `yaw_deg`, relative to `origin`: the kidnapped start.
pub fn kidnapped_start(
    r: &ScanResult,
    origin: [f32; 3],
    offset_m: f64,
    yaw_deg: f64,
) -> PlanarPose {
    let yaw = yaw_of(exp_quaternion(r.truth.log_q)) + yaw_deg.to_radians();
    PlanarPose {
        northing: (r.truth.p[0] + offset_m - f64::from(origin[0])) as f32,
        easting: (r.truth.p[1] - f64::from(origin[1])) as f32,
        yaw: radarloc_core::filter::wrap_angle(yaw as f32),
    }
}

/// Scans until the error is first below `threshold_m` (1-based: 1 = the
/// first update), if it ever is.
pub fn scans_to_converge(filtered: &[ScanResult], threshold_m: f64) -> Option<usize> {
    filtered
        .iter()
        .position(|r| r.translation_m < threshold_m)
        .map(|i| i + 1)
}

/// Mean, median and 95th percentile of `v`.
pub fn stats(v: &[f64]) -> [f64; 3] {
    if v.is_empty() {
        return [f64::NAN; 3];
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let q = |p: f64| s[((p * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)];
    [v.iter().sum::<f64>() / v.len() as f64, q(0.5), q(0.95)]
}

/// One sequence's raw and filtered errors.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FilterRow {
    /// Sequence name (or "all").
    pub sequence: String,
    /// Scans.
    pub scans: usize,
    /// Raw fixes: mean, median, 95th percentile translation error (m).
    pub raw_m: [f64; 3],
    /// Filtered: mean, median, 95th percentile translation error (m).
    pub filtered_m: [f64; 3],
    /// Raw and filtered mean rotation error (°).
    pub rotation_deg: [f64; 2],
    /// Share of fixes rejected by the gate.
    pub rejected_share: f64,
    /// Re-initializations (not counting the first fix).
    pub reinitializations: u32,
    /// From the kidnapped start: scans until the error is below 10 m
    /// (`None`: never).
    pub kidnap_scans: Option<usize>,
}

impl FilterRow {
    /// The row of `raw` fixes, their `tracked` filtering and the
    /// `kidnapped` run's convergence.
    pub fn of(
        sequence: impl Into<String>,
        raw: &[ScanResult],
        tracked: &Tracked,
        kidnap_scans: Option<usize>,
    ) -> Self {
        let t = |r: &[ScanResult]| r.iter().map(|x| x.translation_m).collect::<Vec<_>>();
        let deg = |r: &[ScanResult]| {
            r.iter().map(|x| x.rotation_deg).sum::<f64>() / r.len().max(1) as f64
        };
        Self {
            sequence: sequence.into(),
            scans: raw.len(),
            raw_m: stats(&t(raw)),
            filtered_m: stats(&t(&tracked.filtered)),
            rotation_deg: [deg(raw), deg(&tracked.filtered)],
            rejected_share: f64::from(tracked.rejected) / raw.len().max(1) as f64,
            reinitializations: tracked.reinitializations,
            kidnap_scans,
        }
    }
}

/// The filter table (markdown), one row per sequence and `all` (errors
/// pooled over every scan; the slowest kidnapping recovery).
pub fn filter_table(rows: &[FilterRow], all: &FilterRow) -> String {
    table(rows, all, true)
}

/// [`filter_table`] without the kidnapped-start column (runs without one).
pub fn filter_table_tracking(rows: &[FilterRow], all: &FilterRow) -> String {
    table(rows, all, false)
}

fn table(rows: &[FilterRow], all: &FilterRow, kidnap: bool) -> String {
    let mut t = String::from(
        "| sequence | scans | raw mean / median / p95 | filtered mean / median / p95 | rotation raw → filtered | rejected | re-inits |",
    );
    t.push_str(if kidnap {
        " kidnapped: scans to < 10 m |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n"
    } else {
        "\n| --- | --- | --- | --- | --- | --- | --- |\n"
    });
    for r in rows.iter().chain(std::iter::once(all)) {
        let [a, b, c] = r.raw_m;
        let [d, e, f] = r.filtered_m;
        t.push_str(&format!(
            "| {} | {} | {a:.2} / {b:.2} / {c:.2} m | {d:.2} / {e:.2} / {f:.2} m | {:.2}° → {:.2}° | {:.1} % | {} |",
            r.sequence,
            r.scans,
            r.rotation_deg[0],
            r.rotation_deg[1],
            100.0 * r.rejected_share,
            r.reinitializations,
        ));
        if kidnap {
            let k = r
                .kidnap_scans
                .map_or_else(|| "never".to_string(), |n| n.to_string());
            t.push_str(&format!(" {k} |"));
        }
        t.push('\n');
    }
    t
}
