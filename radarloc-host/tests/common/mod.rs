//! What the CLI tests share: the `radarloc` binary, the repository root,
//! and running a command that must succeed. (Each test file compiles this
//! module apart and uses part of it.)
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `radarloc` binary Cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_radarloc");

/// The repository root (fixtures live under it).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `radarloc ARGS`, its status and output.
pub fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

/// `radarloc ARGS`, which must succeed: its standard output (the test
/// fails with the command and its standard error otherwise).
pub fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}
