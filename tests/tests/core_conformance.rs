//! The no_std core's interpreter ≡ the host integer reference, bit for bit
//! on every layer's output, for MICRO and PAPER with seeded weights on the
//! fixture scans; and the three entry points (image, whole scan, pushed
//! rows) give the same pose bits.

use radarloc_core::interpreter::{Interpreter, Model, MICRO_SPLIT_PLAN};
use radarloc_core::model::{
    MICRO, MICRO_ARENA_BYTES, MICRO_ARENA_FIRST_BYTES, MICRO_ARENA_SECOND_BYTES, MICRO_GRAPH,
    PAPER, PAPER_ARENA_BYTES, PAPER_GRAPH,
};
use radarloc_core::polar::{stream_row_buffer_len, StreamingConverter};
use radarloc_core::ScanGeometry;
use radarloc_host::frontend::lut_for;
use radarloc_host::reference::int::IntModel;
use radarloc_host::tools::blob::write_blob;
use radarloc_tests::{
    assert_layers_equal, core_layers, fixture_images, fixture_scans, reference_layers,
    seeded_quant_model,
};

#[test]
fn micro_core_equals_integer_reference_on_every_layer() {
    let images = fixture_images(&MICRO, 4);
    for seed in [1, 2] {
        let q = seeded_quant_model(MICRO, seed, &images);
        let blob = write_blob(&q).unwrap();
        let int = IntModel::new(q);
        for (i, image) in images.iter().enumerate() {
            let model = Model::micro(&blob).unwrap();
            assert_eq!(model.arena_bytes(), MICRO_ARENA_BYTES);
            let (core, pose) = core_layers(model, image);
            let reference = reference_layers(&int, image);
            assert_layers_equal(
                &MICRO_GRAPH,
                &core,
                &reference,
                &format!("MICRO seed {seed} scan {i}"),
            );
            let raw = int.forward(image).unwrap();
            assert_eq!(pose.p_norm.map(f32::to_bits), raw.p_norm.map(f32::to_bits));
            assert_eq!(pose.log_q.map(f32::to_bits), raw.log_q.map(f32::to_bits));
        }
    }
}

/// The arena split over two memories (the STM32F405's SRAM and CCM) gives
/// the very bytes of one arena on every layer, and a second region too
/// small is refused.
#[test]
fn a_split_arena_gives_the_same_bits_on_every_layer() {
    let images = fixture_images(&MICRO, 4);
    let q = seeded_quant_model(MICRO, 1, &images);
    let blob = write_blob(&q).unwrap();
    let model = Model::micro(&blob).unwrap();
    let split = model.with_plan(MICRO_SPLIT_PLAN).unwrap();
    let mut first = vec![0i8; MICRO_ARENA_FIRST_BYTES];
    let mut second = vec![0i8; MICRO_ARENA_SECOND_BYTES];
    let mut net = Interpreter::new_split(split, &mut first, &mut second).unwrap();
    for (i, image) in images.iter().enumerate() {
        let (one, pose) = core_layers(model, image);
        let mut two = Vec::new();
        let pose2 = net
            .run_image_with(image, |_, _, out| {
                two.push(radarloc_tests::core_layer_bytes(out))
            })
            .unwrap();
        assert_layers_equal(&MICRO_GRAPH, &two, &one, &format!("split arena, scan {i}"));
        assert_eq!(pose.bits(), pose2.bits());
    }
    let mut small = vec![0i8; MICRO_ARENA_SECOND_BYTES - 1];
    assert!(matches!(
        Interpreter::new_split(split, &mut first, &mut small),
        Err(radarloc_core::Error::ArenaTooSmall { .. })
    ));
}

#[test]
fn paper_core_equals_integer_reference_on_every_layer() {
    let images = fixture_images(&PAPER, 1);
    let q = seeded_quant_model(PAPER, 1, &images);
    let blob = write_blob(&q).unwrap();
    let int = IntModel::new(q);
    let model = Model::paper(&blob).unwrap();
    assert_eq!(model.arena_bytes(), PAPER_ARENA_BYTES);
    let (core, _) = core_layers(model, &images[0]);
    let reference = reference_layers(&int, &images[0]);
    assert_layers_equal(&PAPER_GRAPH, &core, &reference, "PAPER scan 0");
}

#[test]
fn image_scan_and_pushed_rows_give_the_same_pose() {
    let images = fixture_images(&MICRO, 4);
    let q = seeded_quant_model(MICRO, 3, &images);
    let blob = write_blob(&q).unwrap();
    let lut = lut_for(ScanGeometry::CTS350X, MICRO.input).unwrap();
    let mut arena = vec![0i8; MICRO_ARENA_BYTES];
    let mut net = Interpreter::new(Model::micro(&blob).unwrap(), &mut arena).unwrap();
    let mut rows = vec![0u8; stream_row_buffer_len(&ScanGeometry::CTS350X)];
    let mut image = vec![0u8; 2 * MICRO.input.pixels()];
    let mut conv = StreamingConverter::new(lut, true, &mut rows, &mut image).unwrap();
    for (scan, input) in fixture_scans().iter().zip(&images) {
        let from_image = net.run_image(input).unwrap();
        let (from_scan, report) = net.run_scan(&lut, &scan.polar()).unwrap();
        assert!(report.is_nominal());
        let mut from_rows = None;
        for row in scan.rows() {
            if let Some(p) = net.push_row(&mut conv, row).unwrap() {
                assert!(from_rows.is_none(), "one pose per turn");
                from_rows = Some(p);
            }
        }
        let from_rows = from_rows.expect("the last row completes the turn");
        for p in [from_scan, from_rows] {
            assert_eq!(p.q.map(f32::to_bits), from_image.q.map(f32::to_bits));
            assert_eq!(
                p.p_norm.map(f32::to_bits),
                from_image.p_norm.map(f32::to_bits)
            );
        }
        // The pose is the exp map of the raw output, the translation denormalised.
        assert_eq!(from_image.q, radarloc_core::pose::exp_map(from_image.log_q));
    }
}

/// `fixtures/models/micro-seeded.rlm` is what `fixtures/README.md`'s
/// commands make (`radarloc init --preset MICRO --seed 1`, then `radarloc
/// pack` calibrated on `fixtures/sequences/street-a`).
#[test]
fn shipped_seeded_blob_is_reproducible() {
    let shipped =
        std::fs::read(radarloc_tests::fixtures_dir().join("models/micro-seeded.rlm")).unwrap();
    let images = fixture_images(&MICRO, 4);
    let made = write_blob(&seeded_quant_model(MICRO, 1, &images)).unwrap();
    assert!(
        made == shipped,
        "fixtures/models/micro-seeded.rlm is stale: remake it with fixtures/README.md's commands"
    );
    Model::micro(&shipped).unwrap();
}
