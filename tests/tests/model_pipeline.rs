//! The host model pipeline end to end on the fixture scans: seeded weights
//! → calibration through the front end → blob → integer reference, for
//! MICRO and PAPER; the int8-vs-float output difference is the table of
//! docs/results/inference.md ("int8 vs float, seeded weights"), which the
//! test checks (`RADARLOC_WRITE_RESULTS=1` writes it instead).

use radarloc_core::blob::format::{MAGIC, VERSION};
use radarloc_core::blob::Blob;
use radarloc_core::model::{ModelConfig, MICRO, PAPER, PRESETS};
use radarloc_core::ScanGeometry;
use radarloc_host::frontend::model_input;
use radarloc_host::pose::exp_quaternion;
use radarloc_host::reference::float::FloatModel;
use radarloc_host::reference::int::IntModel;
use radarloc_host::tools::blob::{read_blob, write_blob};
use radarloc_host::tools::ptq::{calibrate, quantize};
use radarloc_host::weights::Weights;
use radarloc_tests::fixture_scans;

/// Largest |int8 − float| of the raw outputs over the fixture scans, the
/// largest |float| output (for scale), and the page's table row.
fn int8_vs_float(cfg: ModelConfig, scans: usize) -> (f32, f32, String) {
    let model = FloatModel::new(cfg, Weights::init(&cfg, 1)).unwrap();
    let images: Vec<Vec<u8>> = fixture_scans()
        .iter()
        .take(scans)
        .map(|s| model_input(&cfg, s).unwrap())
        .collect();
    let ranges = calibrate(&model, &images, 100.0).unwrap();
    let q = quantize(&model, &ranges, ScanGeometry::CTS350X).unwrap();
    let blob = write_blob(&q).unwrap();
    let back = read_blob(&blob).unwrap();
    assert_eq!(back, q, "blob round trip");
    let int = IntModel::new(back);
    let (mut worst, mut scale) = (0.0f32, 0.0f32);
    let (mut worst_m, mut worst_deg) = (0.0f64, 0.0f64);
    for image in &images {
        let f = model.forward(image).unwrap();
        let i = int.forward(image).unwrap();
        // As a pose (std 1, mean 0 for seeded weights): metres and degrees.
        let dp: f64 = f
            .p_norm
            .iter()
            .zip(&i.p_norm)
            .map(|(a, b)| f64::from(a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let (qa, qb) = (
            exp_quaternion(f.log_q.map(f64::from)),
            exp_quaternion(i.log_q.map(f64::from)),
        );
        let dot: f64 = qa
            .iter()
            .zip(&qb)
            .map(|(a, b)| a * b)
            .sum::<f64>()
            .abs()
            .min(1.0);
        worst_m = worst_m.max(dp);
        worst_deg = worst_deg.max(2.0 * dot.acos().to_degrees());
        for (a, b) in f
            .p_norm
            .iter()
            .chain(&f.log_q)
            .zip(i.p_norm.iter().chain(&i.log_q))
        {
            assert!(b.is_finite());
            worst = worst.max((a - b).abs());
            scale = scale.max(a.abs());
        }
    }
    println!(
        "{}: int8 vs float over {} scans: raw outputs max |diff| {worst:.5} (largest |output| {scale:.4}, {:.2} %); pose: {worst_m:.4} m, {worst_deg:.3}°",
        cfg.name,
        images.len(),
        100.0 * worst / scale
    );
    let row = format!(
        "| {} | {} | {worst:.4} | {:.2} % | {worst_m:.4} m, {worst_deg:.2}° |",
        cfg.name,
        images.len(),
        100.0 * worst / scale
    );
    (worst, scale, row)
}

#[test]
fn int8_tracks_float_as_the_results_page_says() {
    let (worst, scale, micro) = int8_vs_float(MICRO, 4);
    assert!(
        worst <= 0.05 * scale,
        "MICRO int8 deviates {worst} of {scale}"
    );
    let (worst, scale, paper) = int8_vs_float(PAPER, 1);
    assert!(
        worst <= 0.10 * scale,
        "PAPER int8 deviates {worst} of {scale}"
    );
    let table = format!(
        "| preset | scans | max \\|Δ\\| raw outputs | relative to the largest output | as a pose |\n\
         | --- | --- | --- | --- | --- |\n{micro}\n{paper}\n"
    );
    let page =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results/inference.md");
    let text = std::fs::read_to_string(&page).unwrap();
    let begin = "<!-- begin int8-float: written by this test (RADARLOC_WRITE_RESULTS=1) -->\n";
    let end = "<!-- end int8-float -->";
    let (Some(a), Some(b)) = (text.find(begin), text.find(end)) else {
        panic!("{}: no int8-float block", page.display())
    };
    let committed = &text[a + begin.len()..b];
    if std::env::var_os("RADARLOC_WRITE_RESULTS").is_some() {
        let new = format!("{}{table}{}", &text[..a + begin.len()], &text[b..]);
        std::fs::write(&page, new).unwrap();
    } else {
        assert_eq!(
            committed, table,
            "docs/results/inference.md's int8-vs-float table is stale: run \
             RADARLOC_WRITE_RESULTS=1 cargo test -p radarloc-tests --test model_pipeline"
        );
    }
}

#[test]
fn blob_header_decodes_to_what_was_written() {
    let cfg = MICRO;
    let model = FloatModel::new(cfg, Weights::init(&cfg, 2)).unwrap();
    let image = model_input(&cfg, &fixture_scans()[0]).unwrap();
    let ranges = calibrate(&model, &[image], 100.0).unwrap();
    let mut q = quantize(&model, &ranges, ScanGeometry::CTS350X).unwrap();
    q.translation_mean = [5_735_100.0, 620_010.0, -0.5];
    q.translation_std = [40.0, 12.5, 0.1];
    q.fix_noise = [4.5, 2.25, 0.015];
    let blob = write_blob(&q).unwrap();
    assert_eq!(&blob[..4], &MAGIC);
    assert_eq!(u16::from_le_bytes([blob[4], blob[5]]), VERSION);
    let d = Blob::parse(&blob).unwrap();
    assert_eq!(d.header.config_fingerprint, cfg.fingerprint());
    assert_eq!(d.header.config, cfg.encode().unwrap().as_bytes());
    assert_eq!(d.header.grid_width, 64);
    assert_eq!(d.header.grid_resolution_m, 1.5);
    assert_eq!(ScanGeometry::from(d.header.scan), ScanGeometry::CTS350X);
    assert_eq!(d.header.translation_mean, q.translation_mean);
    assert_eq!(d.header.translation_std, q.translation_std);
    assert_eq!(d.header.fix_noise, q.fix_noise);
    assert_eq!(read_blob(&blob).unwrap(), q);
    let noise = radarloc_core::Model::micro(&blob)
        .unwrap()
        .fix_noise()
        .unwrap();
    assert_eq!(
        (noise.along_m, noise.across_m, noise.yaw_rad),
        (4.5, 2.25, 0.015)
    );
    // Any flipped byte is caught by the CRC.
    let mut bad = blob.clone();
    bad[blob.len() / 2] ^= 1;
    assert!(Blob::parse(&bad).is_err());
    assert!(read_blob(&bad).is_err());
}

#[test]
fn presets_have_distinct_fingerprints() {
    let mut seen: Vec<u64> = PRESETS.iter().map(|c| c.fingerprint()).collect();
    seen.sort_unstable();
    seen.dedup();
    assert_eq!(seen.len(), PRESETS.len());
}
