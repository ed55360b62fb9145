#!/usr/bin/env bash
# Miri on the C API's hostile-caller tests (radarloc-capi/tests/robustness.rs:
# any int to radarloc_status_name, SIZE_MAX lengths, a failed re-init of a
# live context on the same arena): Stacked Borrows on all of them, Tree
# Borrows on the re-init one (about 6 and 2 minutes). Needs a nightly
# toolchain with the miri component; without one it says so and skips.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! rustup toolchain list | grep -q '^nightly'; then
  echo "SKIPPED Miri: no nightly toolchain on this machine (Miri runs only on nightly)"
  exit 0
fi
if ! cargo +nightly miri --version >/dev/null 2>&1; then
  if ! rustup component add --toolchain nightly miri rust-src >/dev/null 2>&1; then
    echo "SKIPPED Miri: the miri component cannot be installed for this nightly"
    exit 0
  fi
fi
echo "== Miri, Stacked Borrows: the C API robustness tests"
MIRIFLAGS="-Zmiri-disable-isolation" \
  cargo +nightly miri test -p radarloc-capi --test robustness -- --test-threads 1
echo "== Miri, Tree Borrows: re-initialising a live context"
MIRIFLAGS="-Zmiri-disable-isolation -Zmiri-tree-borrows" \
  cargo +nightly miri test -p radarloc-capi --test robustness -- --test-threads 1 a_failed_reinit
