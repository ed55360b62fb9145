//! The CLI on bad input and when its output cannot be written: a grid or
//! gain outside its range is refused before anything is allocated, naming
//! the value and the range (`--width 65535` used to allocate 4.2 GB first);
//! a reader that goes away (`radarloc … | head -1`) and a full disk end the
//! command, never in a panic (they used to exit 101).

use std::io::Read;
use std::process::{Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_radarloc");

#[test]
fn a_closed_pipe_ends_quietly() {
    // 170 KB of JSON: more than a pipe holds, so the writer must see EPIPE.
    let mut child = Command::new(BIN)
        .args(["inspect", "--preset", "PAPER", "--graph"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut first)
        .unwrap();
    drop(child.stdout.take()); // the reader goes away after 16 bytes
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(141), "{stderr}");
}

#[test]
fn a_full_disk_is_an_error_message() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("SKIPPED: no /dev/full on this system");
        return;
    };
    let out = Command::new(BIN)
        .args(["inspect", "--preset", "MICRO"])
        .stdout(full)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("No space left on device"), "{stderr}");
}

#[test]
fn out_of_range_grid_and_gain_name_the_value_and_range() {
    for (args, value, range) in [
        (&["lut", "--width", "65535"][..], "65535", "1..=512"),
        (&["lut", "--width", "0"][..], "0", "1..=512"),
        (
            &["lut", "--resolution", "1e-300"][..],
            "1e-300",
            "0.001..=1000",
        ),
        (&["lut", "--resolution", "NaN"][..], "NaN", "0.001..=1000"),
        (&["lut", "--resolution", "inf"][..], "inf", "0.001..=1000"),
        (
            &["convert", "x.png", "--out", "o", "--gain", "NaN"][..],
            "NaN",
            "0.001..=1000000",
        ),
    ] {
        let out = Command::new(BIN).args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(value) && stderr.contains(range),
            "{args:?}: {stderr}"
        );
    }
}
