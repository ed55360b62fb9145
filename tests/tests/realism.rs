//! The realism figure (`radarloc realism`): the aligned correlation of
//! consecutive scans, on the dataset's real 11-scan sample (read where the
//! workplace keeps it, never copied: CC BY-NC-SA) and on the fixture
//! traversals of the simulator.

use radarloc_host::dataset::oxford::{Sequence, RADAR};
use radarloc_host::eval::realism::{consecutive, Summary};
use radarloc_tests::{fixtures_dir, shared_reference};

/// The real sample's 10 consecutive pairs: 0.69 on average (0.67–0.72),
/// as `shared/reference/oxford-tiny/README.md` gives it.
#[test]
fn the_real_sample_correlates_as_measured() {
    let dir = shared_reference("oxford-tiny");
    let seq = Sequence::open(&dir, RADAR)
        .unwrap_or_else(|e| panic!("the real sample at {}: {e}", dir.display()));
    let s = Summary::of(&consecutive(&seq, 10, 1).unwrap()).unwrap();
    assert_eq!(s.pairs, 10);
    assert!((0.67..=0.71).contains(&s.mean), "{s:?}");
    assert!(s.min >= 0.64 && s.max <= 0.74, "{s:?}");
}

/// The `v1` simulator's sunny fixture traversal: its consecutive scans are
/// more alike than real ones (0.84 against 0.69): the gap issue 29 closes.
#[test]
fn the_v1_sunny_fixture_is_more_alike_than_the_road() {
    let seq = Sequence::open(&fixtures_dir().join("sim/2019-01-10-13-30-44"), RADAR).unwrap();
    let s = Summary::of(&consecutive(&seq, 3, 1).unwrap()).unwrap();
    assert!((0.80..=0.88).contains(&s.mean), "{s:?}");
}

/// The `v2` smoke test: the same first scans of the same traversal,
/// simulated by `v1` and by `v2`; `v2`'s sensor (range-correlated speckle,
/// body tilt, ground lobing, aspect fading) makes consecutive scans less
/// alike, into the real sample's band (0.69 ± 0.05 on the full dataset:
/// docs/simulator.md). Its sequence folders read as any Oxford sequence.
#[test]
fn v2_scans_are_less_alike_than_v1_and_near_the_road() {
    use radarloc_host::sim::{simulate, SimConfig, SimVersion};
    let mean = |version| {
        let dir = tempfile::tempdir().unwrap();
        let cfg = SimConfig {
            traversals: 1,
            scans: Some(6),
            version,
            ..SimConfig::default()
        };
        let seqs = simulate(&cfg, dir.path(), 2, &|_, _| {}).unwrap();
        let seq = Sequence::open(&seqs[0], RADAR).unwrap();
        assert_eq!(seq.len(), 6);
        Summary::of(&consecutive(&seq, 5, 1).unwrap()).unwrap().mean
    };
    let (v1, v2) = (mean(SimVersion::V1), mean(SimVersion::V2));
    assert!(v2 < v1 - 0.05, "v1 {v1:.3}, v2 {v2:.3}");
    assert!((0.60..=0.80).contains(&v2), "v2 {v2:.3}");
}
