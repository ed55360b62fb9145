//! `libradarloc_capi.a`: the C API of `radarloc-core` (feature `capi`) as a
//! static library, with its header `include/radarloc.h` (cbindgen,
//! `cbindgen.toml`; `tests/header.rs` fails if the committed header is stale).
//!
//! ```sh
//! cargo build --release -p radarloc-capi                                   # host
//! cargo build --release -p radarloc-capi --target thumbv7em-none-eabihf    # Cortex-M4F/M7
//! gcc app.c -Iradarloc-capi/include -Ltarget/release -lradarloc_capi -lm -lpthread -ldl
//! ```
//!
//! On bare-metal targets the library is `no_std` and brings a panic handler
//! that never runs (the core has no reachable panic; `scripts/firmware.sh`
//! checks that on Cortex-M).
#![cfg_attr(target_os = "none", no_std)]
#![deny(missing_docs)]

pub use radarloc_core::capi::*;

#[cfg(target_os = "none")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
