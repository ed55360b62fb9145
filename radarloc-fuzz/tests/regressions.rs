//! Inputs the campaigns once crashed on (`tests/regressions/<target>/`),
//! kept so that the fix stays: each must now run without a panic.
//!
//! - `filter/ill-conditioned-init.bin` (stable runner, seed 11, after
//!   136 250 inputs): an init covariance with variances from 5·10⁷ to 10¹⁰
//!   passed the positive-definiteness check on the matrix itself, whose
//!   f32 pivots cancelled; the check now runs on the correlation matrix.

use radarloc_fuzz::target;

#[test]
fn every_kept_crash_now_runs() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions");
    let mut ran = 0;
    for t in std::fs::read_dir(&dir).unwrap() {
        let t = t.unwrap();
        let name = t.file_name().into_string().unwrap();
        let run = target(&name)
            .unwrap_or_else(|| panic!("no target {name}"))
            .run;
        for input in std::fs::read_dir(t.path()).unwrap() {
            let input = std::fs::read(input.unwrap().path()).unwrap();
            let _ = run(&input);
            ran += 1;
        }
    }
    assert!(ran >= 1);
}
