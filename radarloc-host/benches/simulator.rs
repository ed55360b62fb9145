//! Simulator speed on one core: one scan (ray casting, sensor model,
//! speckle) and one scan written as a dataset PNG (README "Simulator").
//!
//! `cargo bench -p radarloc-host --bench simulator`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use radarloc_host::sim::{SimConfig, World};

fn bench_simulator(c: &mut Criterion) {
    let cfg = SimConfig {
        traversals: 2,
        scans: Some(40),
        ..SimConfig::default()
    };
    let world = World::generate(cfg.seed, cfg.route_km, cfg.version);
    let specs = world.traversal_specs(&cfg);
    let tr = world.traversal(specs[0].clone(), cfg.scans);
    let mut group = c.benchmark_group("simulator");
    group.sample_size(20);
    let mut k = 0;
    group.bench_function("scan", |b| {
        b.iter(|| {
            k = (k + 1) % 40;
            world.scan(&tr, black_box(k))
        })
    });
    let scan = world.scan(&tr, 3);
    for (name, c) in [
        ("high", png::Compression::High),
        ("balanced", png::Compression::Balanced),
        ("fast", png::Compression::Fast),
    ] {
        eprintln!("png {name}: {} bytes", scan.encode_png_with(c).len());
        group.bench_function(format!("encode_png_{name}"), |b| {
            b.iter(|| black_box(&scan).encode_png_with(c))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_simulator);
criterion_main!(benches);
