//! Front-end speed: the core's whole-scan and streaming conversion beside
//! the f64 reference, on a fixture scan, per output pixel (README "Speed").
//!
//! `cargo bench -p radarloc-host --bench polar`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use radarloc_core::polar::{
    polar_to_cartesian, stream_image_buffer_len, stream_row_buffer_len, StreamingConverter,
};
use radarloc_core::{CartesianGrid, ScanGeometry};
use radarloc_host::dataset::oxford::Sequence;
use radarloc_host::frontend::lut_for;
use radarloc_host::reference::cartesian::{polar_to_cartesian_u8, Sampling};

fn fixture_scan() -> radarloc_host::dataset::oxford::RadarScan {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/sim/2019-01-10-13-30-44");
    let seq = match Sequence::open(&dir, ScanGeometry::CTS350X) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    match seq.read_scan(0) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn bench_polar(c: &mut Criterion) {
    let scan = fixture_scan();
    for (w, r) in [(256u16, 0.5), (224, 0.5)] {
        let grid = CartesianGrid::new(w, r);
        let Ok(lut) = lut_for(ScanGeometry::CTS350X, grid) else {
            panic!("no table for {w}")
        };
        let mut group = c.benchmark_group(format!("polar_to_cartesian/{w}px_{r}m"));
        group.throughput(Throughput::Elements(grid.pixels() as u64));
        let mut out = vec![0u8; grid.pixels()];
        group.bench_function(BenchmarkId::new("core", "whole"), |b| {
            b.iter(|| polar_to_cartesian(&lut, black_box(&scan.polar()), true, &mut out))
        });
        let mut rows = vec![0u8; stream_row_buffer_len(lut.geometry())];
        let mut image = vec![0u8; stream_image_buffer_len(&grid)];
        let Ok(mut conv) = StreamingConverter::new(lut, true, &mut rows, &mut image) else {
            panic!("buffers")
        };
        group.bench_function(BenchmarkId::new("core", "streaming"), |b| {
            b.iter(|| {
                for row in scan.rows() {
                    let _ = conv.push(black_box(row));
                }
            })
        });
        group.sample_size(10);
        group.bench_function(BenchmarkId::new("reference", "f64"), |b| {
            b.iter(|| polar_to_cartesian_u8(black_box(&scan), &grid, true, Sampling::OpenCv))
        });
        group.finish();
    }
}

criterion_group!(benches, bench_polar);
criterion_main!(benches);
