//! `pack --ranges`: activation ranges from quantization-aware training
//! quantize a network exactly as calibrated ranges would, and a ranges file
//! that does not fit the network is refused with the reason.

use radarloc_core::model::config::MICRO_RESNET;
use radarloc_core::model::graph::{BufferKind, OpKind};
use radarloc_core::model::{ModelConfig, MICRO};
use radarloc_core::ScanGeometry;
use radarloc_host::reference::float::FloatModel;
use radarloc_host::tools::ptq::{
    calibrate, calibration_report, pack, pack_trained, quantize, GroupRange,
};
use radarloc_host::tools::trained_ranges::{RangesError, TrainedRanges};
use radarloc_host::weights::Weights;
use radarloc_tests::fixture_images;

/// The ranges file the trainer would write for `ranges` (every group
/// that saw values, i.e. every calibrated one).
fn file_text(cfg: &ModelConfig, ranges: &[GroupRange], skip: Option<usize>) -> String {
    let groups: Vec<String> = ranges
        .iter()
        .enumerate()
        .filter(|&(g, r)| r.count > 0 && Some(g) != skip && trained(cfg, g))
        .map(|(g, r)| format!(r#"{{"group": {g}, "lo": {:e}, "hi": {:e}}}"#, r.lo, r.hi))
        .collect();
    format!(
        r#"{{"format": "radarloc-trained-ranges", "version": 1, "preset": "{}",
            "fingerprint": "{:#018x}", "percentile": 99.9, "groups": [{}]}}"#,
        cfg.name,
        cfg.fingerprint(),
        groups.join(", ")
    )
}

/// Whether QAT trains `group`'s range: int8, and not the input's or the
/// sigmoid's fixed quantization (written independently of the host's
/// `calibrated_groups`).
fn trained(cfg: &ModelConfig, group: usize) -> bool {
    let model = FloatModel::new(*cfg, Weights::init(cfg, 1)).unwrap();
    let g = model.graph();
    let group_of = |b: u16| usize::from(g.buffers()[usize::from(b)].group);
    let fixed = g.ops().iter().any(|op| {
        matches!(op.kind, OpKind::Quantize | OpKind::Sigmoid) && group_of(op.output.buffer) == group
    });
    let int8 = g
        .buffers()
        .iter()
        .any(|b| b.kind == BufferKind::Int8 && usize::from(b.group) == group);
    int8 && !fixed
}

#[test]
fn trained_ranges_quantize_as_the_same_calibrated_ranges() {
    for cfg in [MICRO, MICRO_RESNET] {
        let model = FloatModel::new(cfg, Weights::init(&cfg, 3)).unwrap();
        let images = fixture_images(&cfg, 3);
        let ranges = calibrate(&model, &images, 99.9).unwrap();
        let expected = quantize(&model, &ranges, ScanGeometry::CTS350X).unwrap();
        let trained = TrainedRanges::parse(&file_text(&cfg, &ranges, None)).unwrap();
        let packed = pack_trained(&model, &trained, ScanGeometry::CTS350X).unwrap();
        assert_eq!(packed.quant, expected, "{}", cfg.name);
        assert!(packed.equalization.groups.is_empty());
        // The report lists every trained group (one line each, nothing
        // counted, so no clipped share).
        let report = calibration_report(&packed.float, &packed.ranges);
        assert_eq!(report.lines().count() - 1, trained.groups.len(), "{report}");
        assert!(report.lines().skip(1).all(|l| l.ends_with('–')), "{report}");
    }
}

/// `pack --write-ranges`: the ranges a calibrated, equalized pack used,
/// written as a ranges file and read back, quantize the equalized weights
/// into the same model; the file lists exactly the groups QAT would train.
/// On MICRO, whose dense blocks' concatenations equalization stretches
/// (MICRO-RESNET has none to stretch).
#[test]
fn written_calibrated_ranges_pack_the_same_blob() {
    let cfg = MICRO;
    let model = FloatModel::new(cfg, Weights::init(&cfg, 5)).unwrap();
    let images = fixture_images(&cfg, 2);
    let calibrated = pack(&model, &images, 99.9, true, ScanGeometry::CTS350X).unwrap();
    assert!(!calibrated.equalization.groups.is_empty());
    let file =
        TrainedRanges::of_calibrated(&cfg, calibrated.float.graph(), &calibrated.ranges, 99.9)
            .unwrap();
    let read = TrainedRanges::parse(&file.to_text().unwrap()).unwrap();
    assert_eq!(read, file);
    let groups: Vec<usize> = read.groups.iter().map(|g| g.group).collect();
    let expected: Vec<usize> = (0..calibrated.ranges.len())
        .filter(|&g| trained(&cfg, g))
        .collect();
    assert_eq!(groups, expected);
    let again = pack_trained(&calibrated.float, &read, ScanGeometry::CTS350X).unwrap();
    assert_eq!(again.quant, calibrated.quant);
    // The weights before equalization, with the same ranges, are another model.
    let plain = pack_trained(&model, &read, ScanGeometry::CTS350X).unwrap();
    assert_ne!(plain.quant, calibrated.quant);
}

#[test]
fn ranges_that_do_not_fit_are_refused() {
    let cfg = MICRO;
    let model = FloatModel::new(cfg, Weights::init(&cfg, 3)).unwrap();
    let ranges = calibrate(&model, &fixture_images(&cfg, 1), 100.0).unwrap();
    let good = file_text(&cfg, &ranges, None);
    let pack = |text: &str| {
        let t = TrainedRanges::parse(text)?;
        t.group_ranges(model.config(), model.graph()).map(|_| ())
    };
    assert_eq!(pack(&good), Ok(()));

    let first = ranges
        .iter()
        .enumerate()
        .position(|(g, r)| r.count > 0 && trained(&cfg, g))
        .unwrap();
    assert_eq!(
        pack(&file_text(&cfg, &ranges, Some(first))),
        Err(RangesError::Missing(first))
    );
    // A fixed group (the input's, group 0) is not trained.
    let with_input = good.replacen(
        r#""groups": ["#,
        r#""groups": [{"group": 0, "lo": 0, "hi": 1}, "#,
        1,
    );
    assert_eq!(pack(&with_input), Err(RangesError::Unexpected(0)));
    let out_of_graph = good.replacen(
        r#""groups": ["#,
        r#""groups": [{"group": 100000, "lo": 0, "hi": 1}, "#,
        1,
    );
    assert_eq!(pack(&out_of_graph), Err(RangesError::Unexpected(100000)));
    let twice = good.replacen(
        r#""groups": ["#,
        &format!(r#""groups": [{{"group": {first}, "lo": 0, "hi": 1}}, "#),
        1,
    );
    assert_eq!(pack(&twice), Err(RangesError::Unexpected(first)));
    let inverted = file_text(&cfg, &ranges, Some(first)).replacen(
        r#""groups": ["#,
        &format!(r#""groups": [{{"group": {first}, "lo": 2, "hi": 1}}, "#),
        1,
    );
    assert!(matches!(pack(&inverted), Err(RangesError::BadRange { group, .. }) if group == first));

    let other = good.replace(r#""preset": "MICRO""#, r#""preset": "MICRO-RESNET""#);
    assert!(matches!(pack(&other), Err(RangesError::Preset { .. })));
    let version = good.replace(r#""version": 1"#, r#""version": 2"#);
    assert!(matches!(
        pack(&version),
        Err(RangesError::Format { version: 2, .. })
    ));
    assert!(matches!(pack("{"), Err(RangesError::Parse(_))));
    assert!(matches!(
        pack(r#"{"format": 1}"#),
        Err(RangesError::Parse(_))
    ));
}
