//! Puts the board's memory map where the linker finds it (`memory-mps2.x`:
//! MPS2 an386/an500 for thumbv7em; `memory-an505.x` for thumbv8m.main),
//! sets `cfg(board_an505)` for the latter, and rebuilds when the vectors change.
use std::path::PathBuf;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(board_an505)");
    let target = std::env::var("TARGET").unwrap_or_default();
    let an505 = target.starts_with("thumbv8m");
    let memory: &[u8] = if an505 {
        println!("cargo:rustc-cfg=board_an505");
        include_bytes!("memory-an505.x")
    } else {
        include_bytes!("memory-mps2.x")
    };
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    std::fs::write(out.join("memory.x"), memory).unwrap_or_default();
    println!("cargo:rustc-link-search={}", out.display());
    for f in ["memory-mps2.x", "memory-an505.x"] {
        println!("cargo:rerun-if-changed={f}");
    }
    for f in ["golden/scans.bin", "golden/golden.bin", "models/micro.rlm"] {
        println!("cargo:rerun-if-changed=../../fixtures/{f}");
    }
}
