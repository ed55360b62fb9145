//! Localization errors as the paper reports them: per sequence, mean and
//! median translation error (m, Euclidean) and rotation error (degrees,
//! 2·acos|⟨q, q̂⟩|), for the float model (host f32 reference) and the int8
//! model (the no_std core, front end included).

pub mod baseline;
pub mod plots;
pub mod realism;

use radarloc_core::model::ModelConfig;

use crate::dataset::oxford::RadarScan;
use crate::dataset::ScanSource;
use crate::eval::baseline::NearestNeighbour;
use crate::frontend::model_input;
use crate::localize::Localizer;
use crate::pose::{denormalize, exp_quaternion, rotation_error_deg, Target};
use crate::reference::float::FloatModel;

/// One scan's ground truth and estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanResult {
    /// Ground truth.
    pub truth: Target,
    /// Estimated position, m.
    pub p: [f64; 3],
    /// Estimated rotation (w, x, y, z).
    pub q: [f64; 4],
    /// Translation error, m.
    pub translation_m: f64,
    /// Rotation error, degrees.
    pub rotation_deg: f64,
}

impl ScanResult {
    /// The errors of the core's `pose` against `truth`, its position as
    /// origin + local in f64 (the f32 `translation` of a UTM northing has
    /// a 0.5 m step).
    pub fn of_pose(truth: Target, pose: &radarloc_core::Pose) -> Self {
        let p = [0, 1, 2].map(|i| f64::from(pose.origin[i]) + f64::from(pose.local[i]));
        Self::new(truth, p, pose.q.map(f64::from))
    }

    /// The errors of estimate (`p`, `q` as w, x, y, z) against `truth`.
    pub fn new(truth: Target, p: [f64; 3], q: [f64; 4]) -> Self {
        let d = (0..3)
            .map(|i| (p[i] - truth.p[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        Self {
            truth,
            p,
            q,
            translation_m: d,
            rotation_deg: rotation_error_deg(q, exp_quaternion(truth.log_q)),
        }
    }
}

/// Mean and median of a set of errors.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Scans.
    pub scans: usize,
    /// Mean translation error, m.
    pub mean_m: f64,
    /// Median translation error, m.
    pub median_m: f64,
    /// Mean rotation error, °.
    pub mean_deg: f64,
    /// Median rotation error, °.
    pub median_deg: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

impl Summary {
    /// Of `results`.
    pub fn of(results: &[ScanResult]) -> Self {
        let n = results.len().max(1) as f64;
        let t: Vec<f64> = results.iter().map(|r| r.translation_m).collect();
        let r: Vec<f64> = results.iter().map(|r| r.rotation_deg).collect();
        Self {
            scans: results.len(),
            mean_m: t.iter().sum::<f64>() / n,
            median_m: median(t),
            mean_deg: r.iter().sum::<f64>() / n,
            median_deg: median(r),
        }
    }
}

/// Results of one sequence, each if its model was given.
#[derive(Clone, Debug, Default)]
pub struct SequenceResults {
    /// The float model (f32 reference).
    pub float: Option<Vec<ScanResult>>,
    /// The int8 model through the no_std core.
    pub int8: Option<Vec<ScanResult>>,
    /// The raw-pixel nearest-neighbour baseline.
    pub nn: Option<Vec<ScanResult>>,
    /// The flash-matched nearest-neighbour baseline (keyframe thumbnails
    /// no larger than the blob).
    pub nn_flash: Option<Vec<ScanResult>>,
}

impl SequenceResults {
    /// Appends `other`'s results to each set `other` has.
    pub fn extend(&mut self, other: &Self) {
        for (all, r) in [
            (&mut self.float, &other.float),
            (&mut self.int8, &other.int8),
            (&mut self.nn, &other.nn),
            (&mut self.nn_flash, &other.nn_flash),
        ] {
            if let Some(r) = r {
                all.get_or_insert_with(Vec::new).extend_from_slice(r);
            }
        }
    }

    /// The sets present, labelled as the plots show them.
    pub fn sets(&self) -> Vec<(&'static str, &[ScanResult])> {
        [
            ("float", &self.float),
            ("int8 (core)", &self.int8),
            ("NN baseline", &self.nn),
            ("NN, flash-matched", &self.nn_flash),
        ]
        .into_iter()
        .filter_map(|(label, v)| v.as_deref().map(|v| (label, v)))
        .collect()
    }
}

/// The table's rows: one per named sequence, in order, then "all" (every
/// scan of them together).
pub fn rows(sequences: &[(String, SequenceResults)]) -> Vec<Row> {
    let mut all = SequenceResults::default();
    let mut rows: Vec<Row> = sequences
        .iter()
        .map(|(name, r)| {
            all.extend(r);
            Row::of(name.clone(), r)
        })
        .collect();
    rows.push(Row::of("all", &all));
    rows
}

/// The raw-pixel nearest-neighbour baseline on the input grid of `cfg`.
pub type Baseline<'a> = (&'a NearestNeighbour, ModelConfig);

/// Runs the float model (f32 reference on the core's front-end image), the
/// int8 model (the no_std core from the polar scan) and/or the
/// nearest-neighbour baseline on every scan of `seq`, reading each scan
/// once; `tick` after each scan.
pub fn eval_sequence(
    float: Option<&FloatModel>,
    mut int8: Option<&mut Localizer<'_>>,
    nn: [Option<Baseline<'_>>; 2],
    seq: &dyn ScanSource,
    tick: &dyn Fn(),
) -> Result<SequenceResults, Box<dyn std::error::Error>> {
    let normalization = float.map(|m| m.weights().normalization());
    let (mut fs, mut qs) = (Vec::new(), Vec::new());
    let mut ns: [Vec<ScanResult>; 2] = Default::default();
    for i in 0..seq.len() {
        let ts = seq.timestamp(i).ok_or("scan index past the source")?;
        let scan: RadarScan = seq.read_scan(i)?;
        let truth = Target::from(&seq.pose_at(ts)?);
        if let (Some(model), Some((mean, std))) = (float, normalization) {
            let o = model.forward(&model_input(model.config(), &scan)?)?;
            let p = denormalize(o.p_norm, mean, std).map(f64::from);
            fs.push(ScanResult::new(
                truth,
                p,
                exp_quaternion(o.log_q.map(f64::from)),
            ));
        }
        if let Some(loc) = int8.as_deref_mut() {
            qs.push(ScanResult::of_pose(truth, &loc.localize(&scan)?.pose));
        }
        for (out, (db, cfg)) in ns
            .iter_mut()
            .zip(&nn)
            .filter_map(|(o, b)| Some((o, b.as_ref()?)))
        {
            let found = db
                .query(&model_input(cfg, &scan)?)
                .ok_or("the nearest-neighbour database is empty or of another grid")?;
            out.push(ScanResult::new(
                truth,
                found.0.p,
                exp_quaternion(found.0.log_q),
            ));
        }
        tick();
    }
    Ok(SequenceResults {
        float: float.map(|_| fs),
        int8: int8.map(|_| qs),
        nn: nn[0].map(|_| std::mem::take(&mut ns[0])),
        nn_flash: nn[1].map(|_| std::mem::take(&mut ns[1])),
    })
}

/// One row of the paper-style table.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Row {
    /// Sequence name (or "all").
    pub sequence: String,
    /// Float model.
    pub float: Option<Summary>,
    /// int8 model.
    pub int8: Option<Summary>,
    /// Nearest-neighbour baseline.
    pub nn: Option<Summary>,
    /// Flash-matched nearest-neighbour baseline.
    pub nn_flash: Option<Summary>,
}

impl Row {
    /// The row of `results`.
    pub fn of(sequence: impl Into<String>, results: &SequenceResults) -> Self {
        let s =
            |r: &Option<Vec<ScanResult>>| r.as_deref().filter(|v| !v.is_empty()).map(Summary::of);
        Self {
            sequence: sequence.into(),
            float: s(&results.float),
            int8: s(&results.int8),
            nn: s(&results.nn),
            nn_flash: s(&results.nn_flash),
        }
    }
}

/// The paper-style table: one row per sequence, float, int8 and (when
/// given) the nearest-neighbour baseline side by side.
pub fn table(rows: &[Row]) -> String {
    let cell = |s: &Option<Summary>, mean: bool| {
        s.map_or("–".to_string(), |s| {
            if mean {
                format!("{:.2} m, {:.2}°", s.mean_m, s.mean_deg)
            } else {
                format!("{:.2} m, {:.2}°", s.median_m, s.median_deg)
            }
        })
    };
    let with_nn = rows.iter().any(|r| r.nn.is_some());
    let with_flash = rows.iter().any(|r| r.nn_flash.is_some());
    let mut t = String::from(
        "| sequence | scans | f32 weights mean | f32 weights median | int8 mean | int8 median |",
    );
    if with_nn {
        t.push_str(" NN baseline mean | NN baseline median |");
    }
    if with_flash {
        t.push_str(" NN flash-matched mean | NN flash-matched median |");
    }
    t.push_str("\n| --- | --- | --- | --- | --- | --- |");
    for _ in 0..usize::from(with_nn) + usize::from(with_flash) {
        t.push_str(" --- | --- |");
    }
    t.push('\n');
    for r in rows {
        let scans = r
            .float
            .or(r.int8)
            .or(r.nn)
            .or(r.nn_flash)
            .map_or(0, |s| s.scans);
        t.push_str(&format!(
            "| {} | {scans} | {} | {} | {} | {} |",
            r.sequence,
            cell(&r.float, true),
            cell(&r.float, false),
            cell(&r.int8, true),
            cell(&r.int8, false)
        ));
        for (on, set) in [(with_nn, &r.nn), (with_flash, &r.nn_flash)] {
            if on {
                t.push_str(&format!(" {} | {} |", cell(set, true), cell(set, false)));
            }
        }
        t.push('\n');
    }
    t
}
