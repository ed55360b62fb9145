//! Puts the board's memory map where the linker finds it (`memory-mps2.x`:
//! MPS2 an386/an500 for thumbv7em; `memory-an505.x` for thumbv8m.main;
//! `memory-stm32f405.x` with feature `board-stm32f405`),
//! sets `cfg(board_an505)` for the latter, and rebuilds when the vectors change.
use std::path::PathBuf;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(board_an505)");
    println!("cargo::rustc-check-cfg=cfg(board_stm32f405)");
    let target = std::env::var("TARGET").unwrap_or_default();
    let an505 = target.starts_with("thumbv8m");
    let stm32f405 = std::env::var_os("CARGO_FEATURE_BOARD_STM32F405").is_some();
    let memory: &[u8] = if an505 {
        println!("cargo:rustc-cfg=board_an505");
        include_bytes!("memory-an505.x")
    } else if stm32f405 && std::env::var_os("CARGO_FEATURE_QEMU_NETDUINOPLUS2").is_some() {
        println!("cargo:rustc-cfg=board_stm32f405");
        include_bytes!("memory-stm32f405-qemu.x")
    } else if stm32f405 {
        println!("cargo:rustc-cfg=board_stm32f405");
        include_bytes!("memory-stm32f405.x")
    } else if std::env::var_os("CARGO_FEATURE_BOARD_STM32H743").is_some() {
        include_bytes!("memory-stm32h743.x")
    } else if std::env::var_os("CARGO_FEATURE_BOARD_S32K344").is_some() {
        include_bytes!("memory-s32k344.x")
    } else {
        include_bytes!("memory-mps2.x")
    };
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    std::fs::write(out.join("memory.x"), memory).unwrap_or_default();
    println!("cargo:rustc-link-search={}", out.display());
    for f in [
        "memory-mps2.x",
        "memory-an505.x",
        "memory-stm32f405.x",
        "memory-stm32f405-qemu.x",
        "memory-stm32h743.x",
        "memory-s32k344.x",
    ] {
        println!("cargo:rerun-if-changed={f}");
    }
    for f in ["golden/scans.bin", "golden/golden.bin", "models/micro.rlm"] {
        println!("cargo:rerun-if-changed=../../fixtures/{f}");
    }
}
