#!/usr/bin/env bash
# Behaviour-preservation check for refactors (issue 16): writes, for the
# current tree, the outputs that must stay byte-identical and their SHA-256
# into one manifest; compare two manifests with `diff`.
#
#   bash scripts/identity.sh OUT              # host outputs only (~1 min)
#   FIRMWARE=1 bash scripts/identity.sh OUT   # also the on-target results
#
# What it covers: the seeded and the shipped-weights blob (`init` + `pack`
# on the fixture traversal), `run-reference`'s per-layer checksums, the
# golden vectors, the graph description the PyTorch trainer builds from
# (`inspect --graph`), the per-layer table (`inspect`), the float and int8
# poses of `eval` on the fixture traversals, and with FIRMWARE=1 every
# layer CRC and pose line the emulated M4F/M7/M33 print (the instruction
# counts are listed beside them, not hashed: a refactor may change them).
set -euo pipefail
out=${1:?usage: identity.sh OUT}
cd "$(dirname "$0")/.."
mkdir -p "$out"
out=$(cd "$out" && pwd)
cargo build --release -q -p radarloc-host --bin radarloc
R=target/release/radarloc
fx=fixtures/sim/2019-01-10-13-30-44
scan=$fx/radar/1547127044000000.png

$R init --preset MICRO --seed 1 --out "$out/seeded.safetensors" >/dev/null
$R pack --weights "$out/seeded.safetensors" --calibrate $fx --out "$out/seeded.rlm" >/dev/null
$R pack --weights fixtures/models/micro.safetensors --calibrate $fx --percentile 99.99 \
  --out "$out/micro-fixture-calibrated.rlm" --report "$out/calibration-report.txt" >/dev/null
$R run-reference --model fixtures/models/micro.rlm --scan $scan --dump "$out/dump" >/dev/null
cp "$out/dump/checksums.txt" "$out/run-reference-checksums.txt"
rm -rf "$out/dump"
$R golden --model fixtures/models/micro.rlm --out "$out/golden" \
  --scans $fx/radar/1547127044000000.png $fx/radar/1547127044252500.png \
  fixtures/sim/2019-01-11-13-46-45/radar/1547214405000000.png \
  fixtures/sim/2019-01-11-13-46-45/radar/1547214405252500.png >/dev/null
$R inspect --preset MICRO --graph >"$out/micro-graph.json"
for p in MICRO PAPER; do $R inspect --preset $p >"$out/inspect-$p.txt"; done
$R eval --model fixtures/models/micro.rlm --weights fixtures/models/micro.safetensors \
  --data fixtures/sim --seqs 2019-01-10-13-30-44 2019-01-11-13-46-45 --out "$out/eval" | grep -v "^plots and results.json in" >"$out/eval.txt"
rm -f "$out"/eval/*.png

if [ "${FIRMWARE:-0}" = 1 ]; then
  bash scripts/firmware.sh >"$out/firmware.txt" 2>&1
  for log in tests/firmware/target/conformance-mps2-an*.log; do
    grep -v '^cost \|^stack ' "$log" >"$out/$(basename "$log" .log).results"
    grep '^cost \|^stack ' "$log" >"$out/$(basename "$log" .log).cost" || true
  done
fi

(cd "$out" && find . -type f ! -name manifest.txt ! -name '*.cost' ! -name firmware.txt -print0 |
  sort -z | xargs -0 sha256sum) >"$out/manifest.txt"
cat "$out/manifest.txt"
