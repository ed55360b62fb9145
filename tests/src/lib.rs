//! Shared helpers of the cross-crate suites: where the fixtures are, and
//! loading them.

use std::path::PathBuf;

use radarloc_core::ScanGeometry;
use radarloc_host::oxford::{RadarScan, Sequence};

/// The repository's `fixtures/` folder.
pub fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

/// The front-end fixture sequence (see `fixtures/README.md`).
pub fn fixture_sequence() -> Sequence {
    let dir = fixtures_dir().join("sequences/street-a");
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
