#!/usr/bin/env bash
# Every epoch of a quantization-aware run, packed and run through the core
# on the validation traversal (never a test one): the numbers the shipped
# epoch is chosen by (docs/eval/qat-epochs.md).
#
#   bash scripts/eval-epochs.sh RUN DATASET [FIRST_EPOCH [LAST_EPOCH]]
#
# RUN is a `python -m radarloc_train.train --qat` output folder (its
# epoch-NNN.safetensors, epoch-NNN.ranges.json and history.json). Each
# epoch is packed twice: with the ranges it trained (`pack --ranges`) and
# calibrated as the previous ship was (the first training traversal,
# percentile 99.9, no equalization). Beside them, the trained network's own
# validation from history.json (the QAT forward in fp32, the same scans):
# the float column of a quantization-aware model. CALIBRATED=0 skips the
# calibrated blob (half the time).
set -euo pipefail
cd "$(dirname "$0")/.."
run=$1
data=$2
first=${3:-1}
last=${4:-9999}
val=2019-01-20-16-10-54
calib=2019-01-10-13-30-44
cargo build --release -p radarloc-host --bin radarloc >/dev/null 2>&1
R=target/release/radarloc
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# int8 mean and median on the validation traversal: "m, °" pairs.
int8() {
  $R eval --model "$1" --data "$data" --seqs "$val" --every 5 \
    | awk -F'|' '$2 ~ /^ all / { gsub(/^ +| +$/, "", $6); gsub(/^ +| +$/, "", $7); print $6 " | " $7 }'
}

echo "| epoch | QAT forward mean | QAT forward median | int8, trained ranges: mean | median | int8, calibrated: mean | median |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for w in "$run"/epoch-*.safetensors; do
  e=$(basename "$w" .safetensors)
  n=$((10#${e#epoch-}))
  [ "$n" -ge "$first" ] && [ "$n" -le "$last" ] || continue
  fwd=$(python3 -c "
import json, sys
h = [r for r in json.load(open('$run/history.json')) if r['epoch'] == $n][0]['val']
print(f\"{h['mean_m']:.2f} m, {h['mean_deg']:.2f}° | {h['median_m']:.2f} m, {h['median_deg']:.2f}°\")")
  trained="– | –"
  if [ -f "$run/$e.ranges.json" ]; then
    $R pack --weights "$w" --ranges "$run/$e.ranges.json" --out "$tmp/t.rlm" >/dev/null 2>&1
    trained=$(int8 "$tmp/t.rlm")
  fi
  calibrated="– | –"
  if [ "${CALIBRATED:-1}" != 0 ]; then
    $R pack --weights "$w" --calibrate "$data/$calib" --percentile 99.9 --no-equalize --out "$tmp/c.rlm" >/dev/null 2>&1
    calibrated=$(int8 "$tmp/c.rlm")
  fi
  echo "| $(basename "$run")/$e | $fwd | $trained | $calibrated |"
done
