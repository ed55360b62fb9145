#!/usr/bin/env bash
# Miri on the C API's hostile-caller tests (radarloc-capi/tests/robustness.rs:
# any int to radarloc_status_name, SIZE_MAX lengths, a failed re-init of a
# live context on the same arena): Stacked Borrows on all of them (about
# 6.5 minutes: each blob validation is ~1.5 min under Miri). Tree Borrows
# takes over 25 minutes for the re-init test alone, so it runs only with
# RADARLOC_MIRI_TREE=1. Needs a nightly toolchain with the miri
# component; without one it says so and skips.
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
if [ "${RADARLOC_MIRI_TREE:-0}" = 1 ]; then
  echo "== Miri, Tree Borrows: re-initialising a live context"
  MIRIFLAGS="-Zmiri-disable-isolation -Zmiri-tree-borrows" \
    cargo +nightly miri test -p radarloc-capi --test robustness -- --test-threads 1 a_failed_reinit
else
  echo "Tree Borrows not run (RADARLOC_MIRI_TREE=1 runs it: 25+ minutes)"
fi
