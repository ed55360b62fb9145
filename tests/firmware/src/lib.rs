//! Support for the on-target programs in `examples/`: the golden vectors
//! and scans linked from flash, the CMSDK timer used for instruction
//! counts, and stack painting.
//!
//! The programs run on QEMU `mps2-an386` (Cortex-M4F) and `mps2-an500`
//! (Cortex-M7) under `-icount shift=7,align=off,sleep=off`; see
//! `scripts/firmware.sh`.
#![no_std]

pub mod stack;
pub mod timer;
pub mod vectors;

/// The blob the vectors were made with (`fixtures/golden`, see `fixtures/README.md`).
pub static BLOB: &[u8] = include_bytes!("../../../fixtures/models/micro.rlm");
/// `fixtures/golden/scans.bin`.
pub static SCANS: &[u8] = include_bytes!("../../../fixtures/golden/scans.bin");
/// `fixtures/golden/golden.bin`.
pub static GOLDEN: &[u8] = include_bytes!("../../../fixtures/golden/golden.bin");

/// Stops the core (waits for an interrupt that never comes).
pub fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
