#!/usr/bin/env bash
# The whole test suite (README's second command). Sets up what it needs.
set -euo pipefail
cd "$(dirname "$0")/.."

# The core must build for the Cortex-M4F/M7 target.
rustup target add thumbv7em-none-eabihf >/dev/null
cargo build -p radarloc-core --release --target thumbv7em-none-eabihf

# Host unit tests, doc tests and the cross-crate suites (the test profile is
# optimized, with overflow checks on).
cargo test --workspace

# Training (feature `train`, burn with the flex CPU backend): the export
# conformance test (burn ≡ the float reference), and a smoke run whose loss
# falls and which resumes exactly from its checkpoint.
cargo test -p radarloc-host --features train --lib train
