#!/usr/bin/env bash
# Ships trained MICRO weights: fixtures/models/micro.{safetensors,rlm}, the
# golden vectors for the firmware, and the evaluation on the 5 held-out test
# traversals (docs/eval: table, CDFs, trajectories) that README quotes.
#
#   bash scripts/ship-micro.sh WEIGHTS DATASET
#
# DATASET is the default simulated dataset (`radarloc simulate --out DATASET`);
# the blob is calibrated on its first training traversal (99.9th-percentile
# activation ranges).
set -euo pipefail
cd "$(dirname "$0")/.."
weights=$1
data=$2
test_seqs=(2019-01-15-14-50-49 2019-01-16-15-06-50 2019-01-17-15-22-51 2019-01-18-15-38-52 2019-01-19-15-54-53)

cargo build --release -p radarloc-host --bin radarloc
R=target/release/radarloc
cp "$weights" fixtures/models/micro.safetensors
$R pack --weights fixtures/models/micro.safetensors --calibrate "$data/2019-01-10-13-30-44" \
  --percentile 99.9 --out fixtures/models/micro.rlm
$R golden --model fixtures/models/micro.rlm --out fixtures/golden --scans \
  fixtures/sim/2019-01-10-13-30-44/radar/1547127044000000.png \
  fixtures/sim/2019-01-10-13-30-44/radar/1547127044252500.png \
  fixtures/sim/2019-01-11-13-46-45/radar/1547214405000000.png \
  fixtures/sim/2019-01-11-13-46-45/radar/1547214405252500.png
$R eval --model fixtures/models/micro.rlm --weights fixtures/models/micro.safetensors \
  --data "$data" --seqs "${test_seqs[@]}" --every 5 --out docs/eval | tee docs/eval/table.md
