//! MICRO inference on the host: the no_std core's interpreter (one thread)
//! beside the plain integer reference, the f32 reference and, with the
//! `train` feature, burn's f32 forward of the same MICRO (flex backend,
//! both cores), on the shipped seeded MICRO blob and a fixture scan;
//! throughput in MACs; and the whole chain (front end + inference) per
//! scan (README "Inference speed").
//!
//! `cargo bench -p radarloc-host --bench inference --features train`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use radarloc_core::interpreter::{Interpreter, Model};
use radarloc_core::model::{MICRO, MICRO_ARENA_BYTES, MICRO_GRAPH};
use radarloc_core::ScanGeometry;
use radarloc_host::dataset::oxford::Sequence;
use radarloc_host::frontend::{lut_for, model_input};
use radarloc_host::reference::float::FloatModel;
use radarloc_host::reference::int::IntModel;
use radarloc_host::tools::blob::read_blob;
use radarloc_host::weights::Weights;

fn fixtures() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

fn or_die<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    r.unwrap_or_else(|e| panic!("{e}"))
}

fn bench_inference(c: &mut Criterion) {
    let seq = or_die(Sequence::open(
        &fixtures().join("sim/2019-01-10-13-30-44"),
        ScanGeometry::CTS350X,
    ));
    let scan = or_die(seq.read_scan(0));
    let blob = or_die(std::fs::read(fixtures().join("models/micro-seeded.rlm")));
    let image = or_die(model_input(&MICRO, &scan));
    let lut = or_die(lut_for(ScanGeometry::CTS350X, MICRO.input));
    let macs = MICRO_GRAPH.total_cost().macs;

    let mut arena = vec![0i8; MICRO_ARENA_BYTES];
    let mut net = or_die(Interpreter::new(or_die(Model::micro(&blob)), &mut arena));
    let int = IntModel::new(or_die(read_blob(&blob)));
    let float = or_die(FloatModel::new(MICRO, Weights::init(&MICRO, 1)));

    let mut group = c.benchmark_group("micro_inference");
    group.throughput(Throughput::Elements(macs));
    group.sample_size(20);
    group.bench_function("core_int8", |b| b.iter(|| net.run_image(black_box(&image))));
    group.bench_function("integer_reference", |b| {
        b.iter(|| int.forward(black_box(&image)))
    });
    group.bench_function("float_reference", |b| {
        b.iter(|| float.forward(black_box(&image)))
    });
    #[cfg(feature = "train")]
    {
        use burn::prelude::{Device, Tensor, TensorData};
        use radarloc_host::train::BurnNet;
        let device = Device::flex();
        let net = or_die(BurnNet::from_weights(
            MICRO,
            &Weights::init(&MICRO, 1),
            &device,
        ));
        let w = usize::from(MICRO.input.width);
        let pixels: Vec<f32> = image.iter().map(|&v| f32::from(v) / 255.0).collect();
        let images: Tensor<4> = Tensor::from_data(TensorData::new(pixels, [1, 1, w, w]), &device);
        group.bench_function("burn_f32_two_threads", |b| {
            b.iter(|| {
                let (p, q) = net.forward(black_box(images.clone()));
                (p.into_data(), q.into_data())
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("micro_scan");
    group.sample_size(20);
    group.bench_function("front_end_and_inference", |b| {
        b.iter(|| net.run_scan(&lut, black_box(&scan.polar())))
    });
    group.finish();
}

criterion_group!(benches, bench_inference);
criterion_main!(benches);
