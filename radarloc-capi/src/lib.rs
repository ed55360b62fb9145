//! `libradarloc_capi.a`: the C API of `radarloc-core` (feature `capi`) as a
//! static library, with its header `include/radarloc.h` (cbindgen,
//! `cbindgen.toml`; `tests/header.rs` fails if the committed header is stale).
//!
//! ```sh
//! cargo build --release -p radarloc-capi                                   # host
//! cargo build --profile firmware -p radarloc-capi --target thumbv7em-none-eabihf --features dsp   # Cortex-M4F/M7
//! gcc app.c -Iradarloc-capi/include -Ltarget/release -lradarloc_capi -lm -lpthread -ldl
//! ```
//!
//! On bare-metal targets the library is `no_std`. Its panic handler calls
//! `void radarloc_on_panic(void)` (never returning), which a firmware may
//! define (log, then reset). Built with the `firmware` profile (`cargo
//! build --profile firmware`: fat LTO, one codegen unit), no panic is
//! reachable from the C API but for one call, so a firmware linked with
//! `--gc-sections` needs no definition: that is the C library's no-panic
//! proof (`radarloc-capi/firmware/build.sh` links the C firmware without
//! one; with the `release` profile that link fails). The one call is in
//! `radarloc_init_signed`: curve25519-dalek's NAF table lookup keeps a
//! bounds check that holds by construction (`scripts/firmware.sh` checks
//! that it is the only one in a signed boot), so a firmware calling
//! `radarloc_init_signed` defines `radarloc_on_panic`. The handler used to
//! spin silently, which would hang an ECU.
#![cfg_attr(target_os = "none", no_std)]
#![deny(missing_docs)]

pub use radarloc_core::capi::*;

#[cfg(target_os = "none")]
extern "C" {
    /// The firmware's reaction to a panic in the library (never called
    /// but from one audited bounds check in `radarloc_init_signed`; see
    /// the crate docs).
    fn radarloc_on_panic() -> !;
}

#[cfg(target_os = "none")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // SAFETY: a plain C function without arguments, the firmware's own; the
    // link fails rather than this running if it is missing and reachable.
    unsafe { radarloc_on_panic() }
}
