//! Shared helpers of the cross-crate suites: where the fixtures are, and
//! loading them.

use std::path::PathBuf;

use radarloc_core::ScanGeometry;
use radarloc_host::dataset::oxford::{RadarScan, Sequence};

/// The repository's `fixtures/` folder.
pub fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

/// The simulated fixture traversals (see `fixtures/README.md`): a
/// training traversal in sun, then a test traversal in rain.
pub const FIXTURE_SEQUENCES: [&str; 2] = ["sim/2019-01-10-13-30-44", "sim/2019-01-11-13-46-45"];

/// The first fixture traversal (sun, 4 scans).
pub fn fixture_sequence() -> Sequence {
    open_fixture(FIXTURE_SEQUENCES[0])
}

/// Fixture sequence `name` (one of [`FIXTURE_SEQUENCES`]).
pub fn open_fixture(name: &str) -> Sequence {
    let dir = fixtures_dir().join(name);
    Sequence::open(&dir, ScanGeometry::CTS350X)
        .unwrap_or_else(|e| panic!("fixture sequence {}: {e}", dir.display()))
}

/// Every scan of the fixture sequence.
pub fn fixture_scans() -> Vec<RadarScan> {
    let seq = fixture_sequence();
    (0..seq.len())
        .map(|i| {
            seq.read_scan(i)
                .unwrap_or_else(|e| panic!("fixture scan {i}: {e}"))
        })
        .collect()
}

use radarloc_core::interpreter::{Interpreter, LayerOutput as CoreLayer, Model};
use radarloc_core::model::{Graph, ModelConfig};
use radarloc_host::frontend::model_input;
use radarloc_host::reference::float::FloatModel;
use radarloc_host::reference::int::IntModel;
use radarloc_host::tools::ptq::QuantModel;
use radarloc_host::weights::Weights;

/// A quantized `cfg` with seeded weights, calibrated on `images`.
pub fn seeded_quant_model(cfg: ModelConfig, seed: u64, images: &[Vec<u8>]) -> QuantModel {
    let model = FloatModel::new(cfg, Weights::init(&cfg, seed)).expect("float model");
    // What `radarloc pack` does (range equalization, min/max calibration).
    radarloc_host::tools::ptq::pack(&model, images, 100.0, true, ScanGeometry::CTS350X)
        .expect("quantization")
        .quant
}

/// The network inputs of the fixture scans for `cfg`.
pub fn fixture_images(cfg: &ModelConfig, scans: usize) -> Vec<Vec<u8>> {
    fixture_scans()
        .iter()
        .take(scans)
        .map(|s| model_input(cfg, s).expect("front end"))
        .collect()
}

/// One op's output as bytes (int8 as is, f32 little-endian).
pub fn core_layer_bytes(out: CoreLayer<'_>) -> Vec<u8> {
    match out {
        CoreLayer::Int8(v) => v.iter().map(|&x| x as u8).collect(),
        CoreLayer::F32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
    }
}

/// Every op's output of the integer reference on `image`.
pub fn reference_layers(int: &IntModel, image: &[u8]) -> Vec<Vec<u8>> {
    let mut layers = Vec::new();
    int.forward_with(image, &mut |_, _, out| layers.push(out.to_bytes()))
        .expect("integer reference");
    layers
}

/// Every op's output of the core on `image`, with the interpreter's pose.
pub fn core_layers(model: Model<'_, '_>, image: &[u8]) -> (Vec<Vec<u8>>, radarloc_core::Pose) {
    let mut arena = vec![0i8; model.arena_bytes()];
    let mut net = Interpreter::new(model, &mut arena).expect("interpreter");
    let mut layers = Vec::new();
    let pose = net
        .run_image_with(image, |_, _, out| layers.push(core_layer_bytes(out)))
        .expect("core inference");
    (layers, pose)
}

/// Panics naming the first op whose outputs differ.
pub fn assert_layers_equal<const O: usize, const B: usize>(
    graph: &Graph<O, B>,
    core: &[Vec<u8>],
    reference: &[Vec<u8>],
    what: &str,
) {
    assert_eq!(
        core.len(),
        graph.op_count(),
        "{what}: core ran {} ops",
        core.len()
    );
    assert_eq!(
        reference.len(),
        graph.op_count(),
        "{what}: reference ran {} ops",
        reference.len()
    );
    for (index, ((c, r), op)) in core.iter().zip(reference).zip(graph.ops()).enumerate() {
        if c != r {
            let at = c.iter().zip(r).position(|(a, b)| a != b);
            panic!(
                "{what}: first diverging layer is op {index} {:?} ({:?}): {} vs {} bytes, first difference at byte {at:?} (core {:?}, reference {:?})",
                op.tag,
                op.kind,
                c.len(),
                r.len(),
                at.map(|i| c[i] as i8),
                at.map(|i| r[i] as i8),
            );
        }
    }
}

/// Where the shared reference folder `name` (`oxford-sdk`, `oxford-tiny`)
/// lives: `RADARLOC_SHARED_REFERENCE/<name>`, else
/// `../shared/reference/<name>` beside the checkout, else the workplace's
/// `/work/shared/reference/<name>`.
pub fn shared_reference(name: &str) -> PathBuf {
    if let Some(dir) = std::env::var_os("RADARLOC_SHARED_REFERENCE") {
        return PathBuf::from(dir).join(name);
    }
    let beside = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/reference")
        .join(name);
    if beside.exists() {
        return beside;
    }
    PathBuf::from("/work/shared/reference").join(name)
}
