//! Localizing scans through the no_std core, as a target would: the blob
//! validated by the core's reader, each polar scan converted by the core's
//! front end straight into the interpreter's arena, the pose from the core.
//! Wall time is split by pipeline [`Stage`] through the per-layer hook.

use std::time::{Duration, Instant};

use radarloc_core::interpreter::{Interpreter, MicroModel, Model, PaperModel};
use radarloc_core::model::{Stage, MICRO, PAPER, PRESETS};
use radarloc_core::polar::{PolarLut, TurnReport};
use radarloc_core::Pose;

use crate::dataset::oxford::RadarScan;
use crate::frontend::lut_for;
use crate::graph::host_graph;

/// Wall time per stage of one scan.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    /// Polar→Cartesian conversion and input quantization.
    pub front_end: Duration,
    /// Self-attention.
    pub attention: Duration,
    /// Encoder.
    pub encoder: Duration,
    /// Feature layer and heads.
    pub head: Duration,
}

impl StageTimes {
    /// Everything.
    pub fn total(&self) -> Duration {
        self.front_end + self.attention + self.encoder + self.head
    }

    fn add(&mut self, stage: Stage, d: Duration) {
        match stage {
            Stage::Input => self.front_end += d,
            Stage::Attention => self.attention += d,
            Stage::Encoder => self.encoder += d,
            Stage::Head => self.head += d,
        }
    }
}

impl std::ops::AddAssign for StageTimes {
    fn add_assign(&mut self, o: Self) {
        self.front_end += o.front_end;
        self.attention += o.attention;
        self.encoder += o.encoder;
        self.head += o.head;
    }
}

/// One localized scan.
#[derive(Clone, Copy, Debug)]
pub struct Localized {
    /// The pose.
    pub pose: Pose,
    /// What the front end noticed about the rows.
    pub report: TurnReport,
    /// Where the time went.
    pub times: StageTimes,
}

/// Runs scans through a validated core model.
pub trait Localize {
    /// Name of the configuration.
    fn name(&self) -> &'static str;
    /// Localizes one scan.
    fn localize(&mut self, scan: &RadarScan) -> Result<Localized, radarloc_core::Error>;
}

/// An interpreter with its own arena and the model's lookup table.
struct CoreLocalizer<'b, const O: usize, const B: usize> {
    name: &'static str,
    lut: PolarLut<'static>,
    net: Interpreter<'static, 'b, 'static, O, B>,
}

impl<const O: usize, const B: usize> Localize for CoreLocalizer<'_, O, B> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn localize(&mut self, scan: &RadarScan) -> Result<Localized, radarloc_core::Error> {
        let mut times = StageTimes::default();
        let mut last = Instant::now();
        let graph = self.net.model().graph();
        let (pose, report) = self
            .net
            .run_scan_with(&self.lut, &scan.polar(), |index, _, _| {
                let now = Instant::now();
                if let Some(op) = graph.ops().get(index) {
                    times.add(op.tag.stage(), now - last);
                }
                last = now;
            })?;
        Ok(Localized {
            pose,
            report,
            times,
        })
    }
}

fn localizer<'b, const O: usize, const B: usize>(
    name: &'static str,
    model: Model<'static, 'b, O, B>,
) -> Result<Box<dyn Localize + 'b>, radarloc_core::Error> {
    let lut = lut_for(model.scan_geometry(), model.grid())?;
    // The arena lives as long as the program (a host tool opens one model).
    let arena: &'static mut [i8] = vec![0i8; model.arena_bytes()].leak();
    Ok(Box::new(CoreLocalizer {
        name,
        lut,
        net: Interpreter::new(model, arena)?,
    }))
}

/// Validates `blob` with the core's reader and returns a localizer: MICRO
/// and PAPER use their compile-time graphs, other presets a graph lowered now.
pub fn open(blob: &[u8]) -> Result<Box<dyn Localize + '_>, radarloc_core::Error> {
    let fingerprint = radarloc_core::blob::Blob::parse(blob)?
        .header
        .config_fingerprint;
    if fingerprint == MICRO.fingerprint() {
        return localizer(MICRO.name, MicroModel::micro(blob)?);
    }
    if fingerprint == PAPER.fingerprint() {
        return localizer(PAPER.name, PaperModel::paper(blob)?);
    }
    let cfg = PRESETS
        .iter()
        .find(|c| c.fingerprint() == fingerprint)
        .ok_or(radarloc_core::Error::ConfigMismatch {
            found: fingerprint,
            expected: MICRO.fingerprint(),
        })?;
    let graph = Box::leak(host_graph(cfg));
    localizer(cfg.name, Model::new(cfg, graph, blob)?)
}
