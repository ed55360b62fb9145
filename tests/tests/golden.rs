//! The committed golden vectors (`fixtures/golden`, linked by the firmware
//! in `tests/firmware`) are exactly what `radarloc golden` writes for the
//! committed blob and fixture scans, so the on-target run checks the
//! current host, not an old one.

use radarloc_core::ScanGeometry;
use radarloc_host::dataset::oxford::RadarScan;
use radarloc_host::tools::golden::{self, GoldenError};
use radarloc_tests::fixtures_dir;

/// The scans of `fixtures/README.md`'s `radarloc golden` command.
const GOLDEN_SCANS: [&str; 4] = [
    "sim/2019-01-10-13-30-44/radar/1547127044000000.png",
    "sim/2019-01-10-13-30-44/radar/1547127044252500.png",
    "sim/2019-01-11-13-46-45/radar/1547214405000000.png",
    "sim/2019-01-11-13-46-45/radar/1547214405252500.png",
];
const GOLDEN_BLOB: &str = "models/micro.rlm";

fn scans() -> Vec<RadarScan> {
    GOLDEN_SCANS
        .iter()
        .map(|p| RadarScan::read_png(&fixtures_dir().join(p), ScanGeometry::CTS350X).expect("scan"))
        .collect()
}

#[test]
fn committed_vectors_are_current() {
    let blob = std::fs::read(fixtures_dir().join(GOLDEN_BLOB)).expect("blob");
    let g = golden::make(&blob, &scans()).expect("golden vectors");
    let dir = fixtures_dir().join("golden");
    let committed = |name: &str| std::fs::read(dir.join(name)).expect(name);
    assert!(
        committed("golden.bin") == g.golden_bin(),
        "fixtures/golden/golden.bin is stale: rerun the command in fixtures/README.md"
    );
    assert!(
        committed("scans.bin") == g.scans_bin(),
        "fixtures/golden/scans.bin is stale: rerun the command in fixtures/README.md"
    );
    // The MICRO grid (±48 m, 1.5 m/px) reads the first 1574 of 3768 bins.
    assert_eq!(g.stored_bins, 1574);
    assert_eq!(g.scans.len(), 4);
    assert!(g.scans.iter().all(|s| s.layers.len() == 91));
}

#[test]
fn vectors_differ_per_scan_and_name_their_blob() {
    let blob = std::fs::read(fixtures_dir().join(GOLDEN_BLOB)).expect("blob");
    let g = golden::make(&blob, &scans()).expect("golden vectors");
    assert_eq!(
        g.blob_crc,
        radarloc_core::blob::crc32(&blob[..blob.len() - 4])
    );
    // Another blob has another name.
    let seeded = std::fs::read(fixtures_dir().join("models/micro-seeded.rlm")).expect("blob");
    assert_ne!(golden::blob_id(&seeded), g.blob_crc);
    // The input layers of different scans differ, so the checks can fail.
    assert_ne!(g.scans[0].layers[0], g.scans[2].layers[0]);
    assert_ne!(g.scans[0].pose_bits(), g.scans[2].pose_bits());
}

#[test]
fn a_damaged_blob_gives_no_vectors() {
    let mut blob = std::fs::read(fixtures_dir().join(GOLDEN_BLOB)).expect("blob");
    let last = blob.len() - 1;
    blob[last] ^= 1;
    assert!(matches!(
        golden::make(&blob, &scans()),
        Err(GoldenError::Model(_) | GoldenError::Core(_))
    ));
}
