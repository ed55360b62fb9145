#!/usr/bin/env bash
# The host-side measured blocks of docs/results/ (scripts/page.py), from
# the `radarloc` commands that measure them:
#
#   docs/results/inference.md  budgets, arena   `radarloc inspect --preset P --json`, every preset
#   docs/results/inference.md, frontend.md  host-speed   docs/results/host-bench.tsv (scripts/bench-host.sh)
#   docs/results/robustness.md stable    docs/fuzz/stable-*.log (scripts/fuzz.sh stable)
#   docs/results/frontend.md   lut       `radarloc lut --width W --resolution R`, the built-in grids
#   docs/results/frontend.md   sdk       `radarloc compare-reference SCAN --sdk OUT.f32`, the real scan
#   docs/results/frontend.md   sim-ref   `radarloc compare-reference SEQ --width W ...`, the fixture scans
#   docs/results/training.md   ship-v2, ship-v2-baselines, ship-v2-generalization, ship-v2-on-v1
#                              docs/eval/v2/*table.md (scripts/ship-v2.sh: the shipped model)
#   docs/results/filter.md     filter-v2 docs/eval/v2/filter-table.md (the same)
#   docs/results/training.md   ship, qat-forward   docs/eval/table.md, docs/eval/qat-forward-table.md (the v1 ship)
#   docs/results/filter.md     filter    docs/eval/filter-table.md (the v1 ship)
#   docs/results/training.md   ablation-torch, ablation-burn   docs/ablation/torch/table.md (scripts/ablation-torch.sh), docs/ablation/table.md (scripts/ablation.sh)
#   docs/results/robustness.md libfuzzer docs/fuzz/libfuzzer-campaign.tsv (scripts/fuzz.sh campaign)
#
#   bash scripts/results.sh
#
# Deterministic (no timing), quick, part of the test command: the test
# command then fails if a committed page differs from what this run wrote
# (scripts/test-all.sh, `git diff --exit-code docs/results`).
# The on-target page is written by scripts/firmware.sh, the training and
# evaluation pages' tables by scripts/ship-micro.sh (docs/eval/).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p radarloc-host --bin radarloc
R=target/release/radarloc
block() { python3 scripts/page.py "$1" "$2"; }

budgets_table() { # the `inspect --json` documents (a JSON array) on stdin → the budgets table
  python3 <(cat <<'PY'
import json, sys

rows = json.load(sys.stdin)

def kib(b):
    return f"{b / 1024:.1f} KiB"


print("| preset | input | MACs / scan | params | packed weights | LUT (run-time table capacity) "
      "| peak live activations (arena lower bound) | + input image + polar rows |")
print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
for d in rows:
    ram = d["peak_live_bytes"] + d["input_image_bytes"] + d["polar_row_bytes"]
    grid = f"{d['input_width']} px × {d['input_resolution_m']:g} m"
    print(f"| {d['name']} | {grid} | {d['total_macs'] / 1e6:.2f} M | {d['total_params'] / 1e6:.3f} M "
          f"| {kib(d['weight_flash_bytes'])} | {kib(d['lut_flash_bytes'])} | {kib(d['peak_live_bytes'])} | {kib(ram)} |")
PY
)
}
# Every preset's `inspect --json` document, once, as one JSON array: the
# budgets and the arena tables read it.
inspect_json=$(for p in MICRO PAPER MICRO-UNET MICRO-NOATT MICRO-RESNET; do $R inspect --preset "$p" --json; done | python3 -c '
import json, sys
dec, text, at, docs = json.JSONDecoder(), sys.stdin.read(), 0, []
while text[at:].strip():
    while text[at].isspace():
        at += 1
    d, at = dec.raw_decode(text, at)
    docs.append(d)
json.dump(docs, sys.stdout)
')
budgets_table <<< "$inspect_json" | block docs/results/inference.md budgets

{
  echo "| grid | entries | exceptions (float32 corner cases, the centre pixel) | bytes | a full-grid table would be |"
  echo "| --- | ---: | ---: | ---: | ---: |"
  for g in "512 0.25" "501 0.25" "256 0.5" "224 0.5" "128 1.0" "64 1.5"; do
    set -- $g
    # W=64 r=1.5: 528 entries × 8 B + 1 exceptions × 16 B = 4240 bytes (a full-grid table of the same entries: 32768 bytes)
    $R lut --width "$1" --resolution "$2" | awk -v w="$1" -v r="$2" '{
      for (i = 1; i <= NF; i++) { if ($(i+1) == "entries") e = $i; if ($(i+1) == "exceptions") x = $i; if ($(i+1) ~ /^bytes/) { if (b == "") b = $i; else f = $i } }
      printf "| %s px × %s m%s | %s | %s | %s | %s |\n", w, r, (w == 64 ? " (MICRO)" : ""), e, x, b, f }'
  done
} | block docs/results/frontend.md lut

shared=${RADARLOC_SHARED_REFERENCE:-$(if [ -d ../shared/reference ]; then cd ../shared/reference && pwd; else echo /work/shared/reference; fi)}
sdk=$shared/oxford-sdk
if [ -d "$sdk" ]; then
  {
    echo "| grid | crossover | identical pixels | differ | max \\|diff\\| | > 1 LSB | centre pixel (core = SDK) |"
    echo "| --- | --- | ---: | ---: | ---: | ---: | --- |"
    for f in "$sdk"/*-cart-*.f32; do
      # 1547131046353776-cart-501px-0.25m-crossover-true.f32
      spec=$(basename "$f" .f32); spec=${spec#*-cart-}
      w=${spec%%px-*}; rest=${spec#*px-}; r=${rest%%m-*}; x=${rest##*-}
      flag=(); [ "$x" = true ] && flag=(--crossover)
      $R compare-reference "$sdk"/*[0-9].png --width "$w" --resolution "$r" "${flag[@]}" --sdk "$f" | awk -v w="$w" -v r="$r" -v x="$x" '
        /% identical/ {
          for (i = 1; i <= NF; i++) {
            if ($i ~ /%$/ && $(i+1) == "identical,") id = $i
            if ($(i+1) == "px" && $(i+2) == "differ,") d = $i
            if ($i == "|diff|") m = $(i+1) " LSB"
            if ($(i+1) == "px" && $(i+2) ~ /^\(/) o = $i
          }
        }
        /^centre pixel/ { c = $4 " = " $6; sub(/,/, "", c) }
        END { printf "| %s px × %s m | %s | %s | %s | %s | %s | %s |\n", w, r, (x == "true" ? "yes" : "no"), id, d, m, o, (c == "" ? "–" : c) }'
    done
  } | block docs/results/frontend.md sdk
else
  echo "results.sh: $sdk not here; the SDK block is left as it is" >&2
fi

{
  echo "| grid (W px × r m) | crossover | identical pixels | max \\|diff\\| |"
  echo "| --- | --- | ---: | ---: |"
  for g in "512 0.25" "256 0.5" "224 0.5" "128 1.0" "255 0.5" "101 2.0" "333 0.173" "64 0.05" "3 7.0" "2 0.3" "1 1.0"; do
    set -- $g
    for x in no yes; do
      flag=(); [ "$x" = yes ] && flag=(--crossover)
      $R compare-reference fixtures/sim/2019-01-10-13-30-44 --width "$1" --resolution "$2" "${flag[@]}" | awk -v g="$1 × $2" -v x="$x" '
        /% identical/ { for (i = 1; i <= NF; i++) { if ($(i+1) == "identical,") id = $i; if ($i == "|diff|") m = $(i+1) " LSB" } }
        END { printf "| %s | %s | %s | %s |\n", g, x, id, m }'
    done
  done
} | block docs/results/frontend.md sim-ref

# The evaluation tables scripts/ship-micro.sh wrote under docs/eval/ (its
# commands are on the pages), placed in their pages: the first Markdown
# table of a file (`first_table FILE`), or the one after a line that starts
# with a given text (`table_after FILE TEXT`).
first_table() { awk '/^\|/ { t = 1; print; next } t { exit }' "$1"; }
table_after() { awk -v s="$2" 'index($0, s) == 1 { f = 1; next } f && /^\|/ { t = 1; print; next } t { exit }' "$1"; }
# The shipped model (docs/eval/v2, scripts/ship-v2.sh) ...
first_table docs/eval/v2/table.md | block docs/results/training.md ship-v2
grep '^NN ' docs/eval/v2/table.md | sed 's/$/\n/' | block docs/results/training.md ship-v2-baselines
first_table docs/eval/v2/generalization-table.md | block docs/results/training.md ship-v2-generalization
first_table docs/eval/v2/v1-test-table.md | block docs/results/training.md ship-v2-on-v1
table_after docs/eval/v2/filter-table.md "pose filter" | block docs/results/filter.md filter-v2
# ... and the one shipped before it, on v1 (docs/eval).
first_table docs/eval/table.md | block docs/results/training.md ship
first_table docs/eval/qat-forward-table.md | block docs/results/training.md qat-forward
table_after docs/eval/filter-table.md "pose filter" | block docs/results/filter.md filter
first_table docs/ablation/torch/table.md | block docs/results/training.md ablation-torch
first_table docs/ablation/table.md | block docs/results/training.md ablation-burn
# The last libFuzzer campaign (`bash scripts/fuzz.sh campaign` writes the TSV).
awk -F'\t' 'NR == 1 { print "| target | seconds | executions | cov (edges) | ft (features) | corpus |"; print "| --- | ---: | ---: | ---: | ---: | ---: |"; next }
  { printf "| `%s` | %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, $5, $6 }' docs/fuzz/libfuzzer-campaign.tsv |
  block docs/results/robustness.md libfuzzer
# The long stable campaign (`bash scripts/fuzz.sh stable` writes the logs):
# per target its executions, time, outcomes and the count of its deepest
# outcome, the one that proves the target got past validation.
python3 - docs/fuzz/stable-*.log <<'PY' | block docs/results/robustness.md stable
import re, sys

deepest = {"blob": "accepted", "blob_resigned": "accepted", "signed": "accepted",
           "rows": "clean turn identical", "capi": "pose ready", "filter": "Tracking",
           "oxford_csv": "accepted", "radar_png": "accepted"}
order = list(deepest)
rows, total, crashes = {}, 0, 0
for path in sys.argv[1:]:
    lines = open(path).read().splitlines()
    m = re.match(r"(\w+): (\d+) executions in ([\d.]+) s \((\d+)/s\), (\d+) outcomes, (\d+) crashes", lines[0])
    name, n, s, rate, outcomes, crash = m.groups()
    counts = {l.split(None, 1)[1]: int(l.split(None, 1)[0]) for l in lines[1:] if l.strip()}
    key = deepest[name]
    rows[name] = f"| `{name}` | {int(n):,} | {s} | {int(rate):,} | {outcomes} | {counts.get(key, 0):,} {key} |".replace(",", " ")
    total += int(n); crashes += int(crash)
print("| target | executions | s | per s | distinct outcomes | deepest outcome |")
print("| --- | ---: | ---: | ---: | ---: | --- |")
for name in sorted(rows, key=order.index):
    print(rows[name])
print(f"| **all** | **{total:,}** | | | | **{crashes} crashes** |".replace(",", " "))
PY
# Host speed (`bash scripts/bench-host.sh` writes the TSV from criterion).
host_speed() { # $1: inference | frontend
  python3 - docs/results/host-bench.tsv "$1" <<'PY'
import sys

path, page = sys.argv[1:]
lines = open(path).read().splitlines()
machine = lines[0].lstrip("# ")
bench = {}
for line in lines[2:]:
    name, mean, low, high, elements = line.split("\t")
    bench[name] = (float(mean), float(low), float(high), int(elements) if elements else 0)


def t(ns):
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


print(f"Measured on: {machine}.\n")
if page == "inference":
    rows = [("micro_inference/core_int8", "core int8 interpreter, one thread"),
            ("micro_inference/burn_f32_two_threads", "burn 0.22.1 f32 forward (`flex`, both cores)"),
            ("micro_inference/integer_reference", "host integer reference (plain loops)"),
            ("micro_inference/float_reference", "host f32 reference")]
    core = bench["micro_inference/core_int8"][0]
    print("| MICRO, one image | mean (95 % interval) | MACs/s | relative to the core |")
    print("| --- | --- | ---: | --- |")
    for key, label in rows:
        mean, low, high, macs = bench[key]
        rel = "1" if key.endswith("core_int8") else (
            f"{core / mean:.2f}× faster" if mean < core else f"{mean / core:.1f}× slower")
        print(f"| {label} | {t(mean)} ({t(low)}–{t(high)}) | {macs / mean:.2f} G | {rel} |")
    mean, low, high, _ = bench["micro_scan/front_end_and_inference"]
    print(f"| core, front end + inference per polar scan (`run_scan`) | {t(mean)} ({t(low)}–{t(high)}) | | |")
else:
    print("| grid | core, whole scan | core, streaming | SDK-arithmetic reference |")
    print("| --- | --- | --- | --- |")
    for grid, label in (("256px_0.5m", "256 px × 0.5 m"), ("224px_0.5m", "224 px × 0.5 m")):
        cells = []
        for fn in ("core/whole", "core/streaming", "reference/f64"):
            mean, _, _, px = bench[f"polar_to_cartesian/{grid}/{fn}"]
            cells.append(f"{t(mean)} = {mean / px:.1f} ns/px")
        ratio = bench[f"polar_to_cartesian/{grid}/reference/f64"][0] / bench[f"polar_to_cartesian/{grid}/core/whole"][0]
        cells[2] += f" ({ratio:.1f}× the core)"
        print(f"| {label} | " + " | ".join(cells) + " |")
PY
}
host_speed inference | block docs/results/inference.md host-speed
host_speed frontend | block docs/results/frontend.md host-speed
# The arena each preset's plan takes against its lower bound (`inspect --json`).
python3 -c '
import json, sys
print("| preset | arena (`MICRO_ARENA_BYTES`, `PAPER_ARENA_BYTES`) | lower bound (`inspect`: peak live activations) |")
print("| --- | --- | --- |")
for d in json.load(sys.stdin):
    if d["name"] not in ("MICRO", "PAPER"):
        continue
    n, a, b = d["name"], d["arena_bytes"], d["peak_live_bytes"]
    sp = lambda n: f"{n:,}".replace(",", " ")
    print(f"| {n} | {sp(a)} B ({a / 1024:.1f} KiB) | {sp(b)} B — {100 * a / b - 100:.0f} % over |")
' <<< "$inspect_json" | block docs/results/inference.md arena
