#!/usr/bin/env bash
# The host speed figures: criterion's inference and front-end benches,
# their means and 95 % intervals written to docs/results/host-bench.tsv,
# which scripts/results.sh renders into docs/results/inference.md and
# docs/results/frontend.md.
#
#   bash scripts/bench-host.sh
#
# Timings are only worth committing from an otherwise idle machine: the
# TSV's first line records the CPU, the core count and the load average
# when the run began, and the pages print it.
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/results/host-bench.tsv
load=$(cut -d' ' -f1 /proc/loadavg)
cpu=$(awk -F': ' '/^model name/ { print $2; exit }' /proc/cpuinfo)
rm -rf target/criterion/micro_inference target/criterion/micro_scan target/criterion/polar_to_cartesian_*
cargo bench -p radarloc-host --features train --bench inference -- --noplot
cargo bench -p radarloc-host --bench polar -- --noplot
python3 - "$out" "$cpu" "$(nproc)" "$load" <<'PY'
import json, pathlib, sys

out, cpu, cores, load = sys.argv[1:]
rows = []
for est in sorted(pathlib.Path("target/criterion").glob("**/new/estimates.json")):
    meta = json.loads((est.parent / "benchmark.json").read_text())
    mean = json.loads(est.read_text())["mean"]
    elements = (meta.get("throughput") or {}).get("Elements", "")
    rows.append((meta["full_id"], mean["point_estimate"], mean["confidence_interval"]["lower_bound"],
                 mean["confidence_interval"]["upper_bound"], elements))
with open(out, "w") as f:
    f.write(f"# {cpu}, {cores} cores, load average {load} at the start\n")
    f.write("bench\tmean_ns\tlow_ns\thigh_ns\telements\n")
    for r in rows:
        f.write("\t".join([r[0]] + [f"{x:.0f}" for x in r[1:4]] + [str(r[4])]) + "\n")
print(f"wrote {out}: {len(rows)} benches")
PY
