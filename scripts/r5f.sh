#!/usr/bin/env bash
# radarloc-core and the C API's static library for armv7r-none-eabihf
# (Cortex-R5F), built with the nightly toolchain's -Zbuild-std=core, and the
# code the core brings (llvm-size of its objects in the archive: text and
# read-only data, all five built-in tables, before the final link's
# --gc-sections). Built and sized, not run: QEMU has no Cortex-R5F board.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! rustup run nightly rustc -V >/dev/null 2>&1; then
  echo "FAIL: the Cortex-R5F build needs the nightly toolchain" >&2
  exit 1
fi
rustup +nightly component add rust-src >/dev/null
rustup component add llvm-tools >/dev/null
# Thumb-2 code (the R5F runs both instruction sets): the DSP kernels'
# inline assembly is written for Thumb-2's register rules.
CARGO_TARGET_ARMV7R_NONE_EABIHF_RUSTFLAGS="-C target-feature=+thumb-mode" \
  cargo +nightly build -Zbuild-std=core --release --target armv7r-none-eabihf \
  -p radarloc-capi --features dsp --target-dir target/r5f
tools="$(rustc --print sysroot)/lib/rustlib/$(rustc -vV | sed -n 's/^host: //p')/bin"
lib=target/r5f/armv7r-none-eabihf/release/libradarloc_capi.a
core=$("$tools/llvm-size" "$lib" | awk '$6 ~ /^radarloc_core/ { t += $1 } END { print t }')
echo "Cortex-R5F (armv7r-none-eabihf): libradarloc_capi.a built; radarloc_core's code and tables $core B"
