//! The CLI when its output cannot be written: a reader that goes away
//! (`radarloc … | head -1`) and a full disk are ends of the command, never
//! a panic (they used to exit 101 with "failed printing to stdout").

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
