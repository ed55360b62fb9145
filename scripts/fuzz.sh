#!/usr/bin/env bash
# libFuzzer on every fuzz target (fuzz/, cargo-fuzz, nightly, ASan).
#
#   bash scripts/fuzz.sh                 # CI: SECONDS=10 per target from the seed corpora
#   SECONDS_PER_TARGET=1800 bash scripts/fuzz.sh campaign
#                                        # the long campaign: keeps fuzz/corpus, writes
#                                        # docs/fuzz/libfuzzer-campaign.tsv
#   bash scripts/fuzz.sh stable [TARGET...]
#                                        # the long stable-Rust campaign (no nightly):
#                                        # docs/fuzz/stable-TARGET.log, about 75 min for all
#
# The stable-Rust campaign of the same targets runs in `cargo test`
# (radarloc-fuzz/tests/bounded_campaign.rs) and as `radarloc-fuzz run`.
# Without a nightly toolchain this says so and skips.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-ci}
per=${SECONDS_PER_TARGET:-10}
targets=(blob blob_resigned signed rows capi filter oxford_csv radar_png)

# The stable campaign's inputs per target: what one machine gets through
# in minutes, the cheap text target 10^8 (docs/results/robustness.md
# renders the logs, scripts/results.sh).
declare -A stable_iterations=([blob]=300000 [blob_resigned]=100000 [signed]=1000000 [rows]=500000
  [capi]=100000 [filter]=1000000 [oxford_csv]=100000000 [radar_png]=300000)
if [ "$mode" = stable ]; then
  shift
  cargo build --release -p radarloc-fuzz --bin radarloc-fuzz
  mkdir -p docs/fuzz
  for t in "${@:-${targets[@]}}"; do
    n=${stable_iterations[$t]:?no stable iteration count for $t}
    target/release/radarloc-fuzz run "$t" --iterations "$n" --seed 11 > "docs/fuzz/stable-$t.log"
    head -1 "docs/fuzz/stable-$t.log"
  done
  exit 0
fi

if ! rustup toolchain list | grep -q '^nightly'; then
  echo "SKIPPED libFuzzer: no nightly toolchain (cargo-fuzz needs one); the stable campaign ran in cargo test"
  exit 0
fi
if ! command -v cargo-fuzz >/dev/null; then
  cargo install cargo-fuzz --locked --version 0.13.2
fi
cargo build --release -p radarloc-fuzz --bin radarloc-fuzz
if [ "$mode" = campaign ]; then
  corpus=$PWD/fuzz/corpus
  mkdir -p docs/fuzz
  stats=docs/fuzz/libfuzzer-campaign.tsv
  printf 'target\tseconds\texecutions\tcov\tft\tcorpus\n' > "$stats"
else
  corpus=$(mktemp -d)
  trap 'rm -rf "$corpus"' EXIT
fi
target/release/radarloc-fuzz seed --out "$corpus" >/dev/null
(cd fuzz && cargo +nightly fuzz build -O)
for t in "${targets[@]}"; do
  log=$(mktemp)
  # -rss_limit_mb: a reader that allocates from an untrusted size fails here.
  if ! (cd fuzz && cargo +nightly fuzz run -O "$t" "$corpus/$t" -- \
        -max_total_time="$per" -rss_limit_mb=2048 -print_final_stats=1 -seed=1) > "$log" 2>&1; then
    tail -40 "$log"
    echo "libFuzzer found a crash in $t (artifact under fuzz/artifacts/$t)"
    exit 1
  fi
  execs=$(awk '/stat::number_of_executed_units/ { print $2 }' "$log")
  line=$(grep -E '^#[0-9]+.*(DONE|cov:)' "$log" | tail -1)
  cov=$(sed -E 's/.*cov: ([0-9]+).*/\1/' <<< "$line")
  ft=$(sed -E 's/.*ft: ([0-9]+).*/\1/' <<< "$line")
  files=$(sed -E 's/.*corp: ([0-9]+).*/\1/' <<< "$line")
  echo "libFuzzer $t: $execs executions in $per s, cov $cov, ft $ft, corpus $files inputs, no crash"
  if [ "$mode" = campaign ]; then
    printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$t" "$per" "$execs" "$cov" "$ft" "$files" >> "$stats"
  fi
  rm -f "$log"
done
