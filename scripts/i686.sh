#!/usr/bin/env bash
# The blob robustness suite and the C API's hostile-caller tests with a
# 32-bit usize (i686 Linux), where size arithmetic overflows first: the
# core on Cortex-M is 32-bit too. Installs the target and gcc-multilib
# (the 32-bit C runtime the linker needs) if they are missing.
set -euo pipefail
cd "$(dirname "$0")/.."

rustup target add i686-unknown-linux-gnu >/dev/null
if ! echo 'int main(void){return 0;}' | gcc -m32 -x c - -o /dev/null 2>/dev/null; then
  apt-get update -qq && apt-get install -y --no-install-recommends gcc-multilib
fi
cargo test --target i686-unknown-linux-gnu \
  -p radarloc-tests --test blob_robustness \
  -p radarloc-capi --test robustness
