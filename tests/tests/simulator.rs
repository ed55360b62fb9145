//! The simulator end to end: deterministic bytes, Oxford layout readable by
//! the dataset reader, radar odometry consistent with the INS, weather.

use std::path::Path;

use radarloc_core::ScanGeometry;
use radarloc_host::dataset::oxford::{wrap_angle, Sequence};
use radarloc_host::sim::stats::ScanStats;
use radarloc_host::sim::{simulate, SimConfig};

fn small() -> SimConfig {
    SimConfig {
        seed: 11,
        route_km: 1.0,
        traversals: 2,
        scans: Some(12),
        ..SimConfig::default()
    }
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let hidden = p
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with('.'));
            if hidden {
                // Caches (e.g. training's converted images) are not data.
                continue;
            } else if p.is_dir() {
                stack.push(p);
            } else {
                out.push((
                    p.strip_prefix(dir).unwrap().display().to_string(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn same_seed_same_bytes_and_another_seed_differs() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    let cfg = SimConfig {
        scans: Some(3),
        ..small()
    };
    simulate(&cfg, a.path(), 2, &|_, _| {}).unwrap();
    simulate(&cfg, b.path(), 1, &|_, _| {}).unwrap();
    let (fa, fb) = (files(a.path()), files(b.path()));
    assert!(fa.len() > 2 * 3 + 8, "{} files", fa.len());
    assert!(fa == fb, "two runs of one seed differ");
    simulate(&SimConfig { seed: 12, ..cfg }, c.path(), 2, &|_, _| {}).unwrap();
    assert_ne!(fa, files(c.path()));
}

#[test]
fn odometry_composed_scan_to_scan_reproduces_the_ins() {
    let dir = tempfile::tempdir().unwrap();
    let seqs = simulate(&small(), dir.path(), 2, &|_, _| {}).unwrap();
    assert!(dir.path().join("world.json").is_file() && dir.path().join("map.png").is_file());
    for seq_dir in seqs {
        let seq = Sequence::open(&seq_dir, ScanGeometry::CTS350X).unwrap();
        assert_eq!(seq.len(), 12);
        for i in 0..seq.len() {
            assert!(seq.read_scan(i).unwrap().polar().rows().count() == 400);
        }
        let odo = seq.odometry().unwrap();
        let stamps: Vec<i64> = seq.scan_timestamps().collect();
        assert_eq!(odo.len(), stamps.len() - 1);
        let mut p = seq.pose_at(stamps[0]).unwrap();
        let (mut worst_m, mut worst_deg) = (0.0f64, 0.0f64);
        for (o, &ts) in odo.iter().zip(&stamps[1..]) {
            assert_eq!(
                (o.source_timestamp, o.destination_timestamp),
                (ts, p.timestamp)
            );
            let (c, s) = (p.yaw.cos(), p.yaw.sin());
            p.northing += c * o.x - s * o.y;
            p.easting += s * o.x + c * o.y;
            p.down += o.z;
            p.roll += o.roll;
            p.pitch += o.pitch;
            p.yaw = wrap_angle(p.yaw + o.yaw);
            p.timestamp = ts;
            let truth = seq.pose_at(ts).unwrap();
            let dm = (p.northing - truth.northing)
                .hypot(p.easting - truth.easting)
                .hypot(p.down - truth.down);
            let ddeg = [
                p.roll - truth.roll,
                p.pitch - truth.pitch,
                wrap_angle(p.yaw - truth.yaw),
            ]
            .iter()
            .map(|a| a.abs().to_degrees())
            .fold(0.0, f64::max);
            worst_m = worst_m.max(dm);
            worst_deg = worst_deg.max(ddeg);
        }
        println!(
            "{}: composed odometry vs INS: {worst_m:.5} m, {worst_deg:.5}°",
            seq_dir.display()
        );
        assert!(
            worst_m < 1e-3 && worst_deg < 0.01,
            "{worst_m} m, {worst_deg}°"
        );
        // z, roll and pitch are small but not zero.
        let ins = seq.ins().unwrap();
        assert!(ins.iter().any(|r| r.down.abs() > 0.01) && ins.iter().all(|r| r.down.abs() < 10.0));
        assert!(
            ins.iter().any(|r| r.pitch.abs() > 1e-4) && ins.iter().all(|r| r.pitch.abs() < 0.1)
        );
        assert!(ins.iter().any(|r| r.roll.abs() > 1e-4) && ins.iter().all(|r| r.roll.abs() < 0.1));
    }
}

#[test]
fn rain_raises_the_floor_near_the_sensor() {
    let dir = tempfile::tempdir().unwrap();
    // Traversal 0 is a training traversal in sun, traversal 1 a test one in rain.
    let seqs = simulate(
        &SimConfig {
            scans: Some(4),
            ..small()
        },
        dir.path(),
        2,
        &|_, _| {},
    )
    .unwrap();
    let stats = |d: &Path| {
        let seq = Sequence::open(d, ScanGeometry::CTS350X).unwrap();
        ScanStats::of(
            &(0..seq.len())
                .map(|i| seq.read_scan(i).unwrap())
                .collect::<Vec<_>>(),
        )
    };
    let (sun, rain) = (stats(&seqs[0]), stats(&seqs[1]));
    let json = std::fs::read_to_string(seqs[1].join("sim.json")).unwrap();
    assert!(json.contains("\"rain\""), "{json}");
    assert!(
        rain.band_mean[0] > sun.band_mean[0] + 2.0,
        "near: rain {} sun {}",
        rain.band_mean[0],
        sun.band_mean[0]
    );
    assert!(
        rain.percentiles[2] > sun.percentiles[2],
        "median: rain {:?} sun {:?}",
        rain.percentiles,
        sun.percentiles
    );
}

/// `fixtures/sim` is exactly what `fixtures/README.md`'s command writes.
#[test]
fn committed_fixtures_are_what_the_documented_command_writes() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = SimConfig {
        seed: 1,
        route_km: 2.0,
        traversals: 2,
        scans: Some(4),
        version: radarloc_host::sim::SimVersion::V1,
        ..SimConfig::default()
    };
    simulate(&cfg, dir.path(), 2, &|_, _| {}).unwrap();
    let committed = files(&radarloc_tests::fixtures_dir().join("sim"));
    let made = files(dir.path());
    assert_eq!(
        committed.iter().map(|f| &f.0).collect::<Vec<_>>(),
        made.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (c, m) in committed.iter().zip(&made) {
        assert!(
            c.1 == m.1,
            "fixtures/sim/{} is stale: remake it with fixtures/README.md's command",
            c.0
        );
    }
}

/// Validation and extra training traversals are appended: the default
/// traversals stay the same traversals (names, seeds, weather), and the
/// appended ones are labelled.
#[test]
fn appended_traversals_leave_the_others_unchanged() {
    use radarloc_host::sim::World;
    let world = World::generate(11, 1.0, radarloc_host::sim::SimVersion::V1);
    let base = world.traversal_specs(&small());
    let more = world.traversal_specs(&SimConfig {
        validation: 1,
        extra_train: 2,
        ..small()
    });
    assert_eq!(more.len(), base.len() + 3);
    assert_eq!(&more[..base.len()], &base[..]);
    let splits: Vec<String> = more[base.len()..]
        .iter()
        .map(|s| format!("{:?}", s.split))
        .collect();
    assert_eq!(splits, ["Validation", "Train", "Train"]);
    let names: std::collections::BTreeSet<&str> = more.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names.len(), more.len(), "names are unique");
}
