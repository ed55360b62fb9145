//! Activation ranges learned by quantization-aware training, for `pack
//! --ranges`: the int8 network is then exactly the one that was trained
//! (the TFLite converter's QAT flow), not one re-calibrated on other scans.
//!
//! The PyTorch trainer writes them beside every exported weights file
//! (`epoch-NNN.ranges.json`, `python/radarloc_train/qat.py`,
//! `QuantSim.ranges`):
//!
//! ```json
//! { "format": "radarloc-trained-ranges", "version": 1,
//!   "preset": "MICRO", "fingerprint": "0x8e4fbfe3bd06f4a0", "percentile": 99.9,
//!   "groups": [ { "group": 1, "lo": -0.84, "hi": 3.12 }, ... ] }
//! ```
//!
//! `group` is a quantization group as the graph description numbers it
//! (`radarloc inspect --graph`: a buffer's `group`); every group `pack`
//! would calibrate must be listed once, and nothing else.
//!
//! `pack --write-ranges` writes the same file for the ranges it
//! calibrated ([`TrainedRanges::of_calibrated`]): with the weights it
//! quantized (`--equalized-weights`), `pack --ranges` then makes the same
//! blob again, and the PyTorch QAT forward simulates it code for code.

use serde::{Deserialize, Serialize};

use radarloc_core::model::graph::BufferKind;
use radarloc_core::model::ModelConfig;

use crate::graph::HostGraph;
use crate::tools::groups::{fixed_quantization, GroupRange};

/// The `format` field's value.
pub const FORMAT: &str = "radarloc-trained-ranges";
/// The version this reader knows.
pub const VERSION: u32 = 1;

/// A ranges file as read (not yet checked against a graph).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct TrainedRanges {
    /// Must be [`FORMAT`].
    pub format: String,
    /// Must be [`VERSION`].
    pub version: u32,
    /// The preset the ranges were trained for.
    pub preset: String,
    /// Its fingerprint, `0x` and 16 hex digits.
    pub fingerprint: String,
    /// The two-sided percentile the trainer tracked.
    pub percentile: f64,
    /// One range per calibrated group.
    pub groups: Vec<TrainedGroup>,
}

/// One group's range.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
pub struct TrainedGroup {
    /// The quantization group (the graph description's `group`).
    pub group: usize,
    /// Lower end (widened to include 0 when quantized).
    pub lo: f32,
    /// Upper end (widened to include 0 when quantized).
    pub hi: f32,
}

/// What is wrong with a ranges file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RangesError {
    /// Not JSON of the documented shape.
    #[error("not a trained-ranges file: {0}")]
    Parse(String),
    /// Another format or version.
    #[error("format {format:?} version {version}, expected {FORMAT:?} version {VERSION}")]
    Format {
        /// The file's `format`.
        format: String,
        /// The file's `version`.
        version: u32,
    },
    /// Trained for another network.
    #[error("ranges of {preset} ({fingerprint}), the weights are {expected} ({expected_fingerprint:#018x})")]
    Preset {
        /// The file's preset.
        preset: String,
        /// The file's fingerprint.
        fingerprint: String,
        /// The weights' preset.
        expected: String,
        /// Its fingerprint.
        expected_fingerprint: u64,
    },
    /// A group `pack` calibrates has no range.
    #[error("no range for quantization group {0}")]
    Missing(usize),
    /// A group listed twice, or one that is not calibrated (fixed, float,
    /// or not a group of this graph).
    #[error("quantization group {0} listed twice or not calibrated in this graph")]
    Unexpected(usize),
    /// A range that is not finite or has `lo > hi`.
    #[error("quantization group {group}: range [{lo}, {hi}] is not a finite interval")]
    BadRange {
        /// The group.
        group: usize,
        /// Its lower end.
        lo: f32,
        /// Its upper end.
        hi: f32,
    },
}

impl TrainedRanges {
    /// The file for ranges `pack` calibrated on `graph` at `percentile`:
    /// every calibrated group's range as used (`lo`, `hi`, which hold 0),
    /// so that [`Self::group_ranges`] gives `quantize` the same ranges.
    /// `None` if a calibrated group saw no values (no finite range).
    pub fn of_calibrated(
        cfg: &ModelConfig,
        graph: &HostGraph,
        ranges: &[GroupRange],
        percentile: f64,
    ) -> Option<Self> {
        let groups = calibrated_groups(graph)
            .iter()
            .enumerate()
            .filter(|&(_, &needed)| needed)
            .map(|(group, _)| {
                let r = ranges.get(group).filter(|r| r.count > 0)?;
                Some(TrainedGroup {
                    group,
                    lo: r.lo,
                    hi: r.hi,
                })
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Self {
            format: FORMAT.to_owned(),
            version: VERSION,
            preset: cfg.name.to_owned(),
            fingerprint: format!("{:#018x}", cfg.fingerprint()),
            percentile,
            groups,
        })
    }

    /// The file's text, as [`Self::parse`] reads it (`pack --write-ranges`).
    pub fn to_text(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }

    /// Parses a ranges file's text (no graph check yet).
    pub fn parse(text: &str) -> Result<Self, RangesError> {
        let r: Self = serde_json::from_str(text).map_err(|e| RangesError::Parse(e.to_string()))?;
        if r.format != FORMAT || r.version != VERSION {
            return Err(RangesError::Format {
                format: r.format,
                version: r.version,
            });
        }
        Ok(r)
    }

    /// The per-group ranges `ptq::quantize` takes, checked against the
    /// network they will quantize: the same preset, every calibrated group
    /// exactly once, finite intervals.
    pub fn group_ranges(
        &self,
        cfg: &ModelConfig,
        graph: &HostGraph,
    ) -> Result<Vec<GroupRange>, RangesError> {
        let expected_fingerprint = cfg.fingerprint();
        if self.preset != cfg.name || self.fingerprint != format!("{expected_fingerprint:#018x}") {
            return Err(RangesError::Preset {
                preset: self.preset.clone(),
                fingerprint: self.fingerprint.clone(),
                expected: cfg.name.to_string(),
                expected_fingerprint,
            });
        }
        let needed = calibrated_groups(graph);
        let mut ranges = vec![GroupRange::default(); graph.buffer_count()];
        let mut given = vec![false; graph.buffer_count()];
        for t in &self.groups {
            let g = t.group;
            if !needed.get(g).copied().unwrap_or(false) || given[g] {
                return Err(RangesError::Unexpected(g));
            }
            if !(t.lo.is_finite() && t.hi.is_finite() && t.lo <= t.hi) {
                return Err(RangesError::BadRange {
                    group: g,
                    lo: t.lo,
                    hi: t.hi,
                });
            }
            given[g] = true;
            ranges[g] = GroupRange {
                min: t.lo,
                max: t.hi,
                lo: t.lo.min(0.0),
                hi: t.hi.max(0.0),
                ..GroupRange::default()
            };
        }
        if let Some(g) = (0..needed.len()).find(|&g| needed[g] && !given[g]) {
            return Err(RangesError::Missing(g));
        }
        Ok(ranges)
    }
}

/// `needed[g]`: group `g` holds int8 values whose quantization is
/// calibrated (not the fixed input or sigmoid quantization).
fn calibrated_groups(graph: &HostGraph) -> Vec<bool> {
    let fixed = fixed_quantization(graph);
    let mut needed = vec![false; graph.buffer_count()];
    for b in graph.buffers() {
        let group = usize::from(b.group);
        if b.kind == BufferKind::Int8 && fixed[group].is_none() {
            needed[group] = true;
        }
    }
    needed
}
