#!/usr/bin/env bash
# The paper's Table II ablation on the simulator: four MICRO variants trained
# alike, each packed to int8 and evaluated on the 5 held-out test traversals.
#
#   bash scripts/ablation.sh DATASET OUT [EPOCHS_HIGH EPOCHS_TOTAL]
#
# DATASET is the default simulated dataset (`radarloc simulate --out DATASET`).
# Every variant gets the same fixed schedule, decided before any run: batch
# 4 × 4 scans, 500 steps per epoch, seed 1, L_gp only, lr 1e-3 up to epoch
# EPOCHS_HIGH (default 12), then 2.5e-4 up to EPOCHS_TOTAL (default 14). The
# four runs go in parallel with one thread each (on two cores that is 1.6×
# the throughput of one two-thread run after another). Writes OUT/<variant>/
# (checkpoints, train.log, model.rlm, eval/) and OUT/table.md; rerunning it
# resumes where it stopped.
set -euo pipefail
cd "$(dirname "$0")/.."
data=$1
out=$2
high=${3:-12}
total=${4:-14}
train_seqs=(2019-01-10-13-30-44 2019-01-11-13-46-45 2019-01-12-14-02-46 2019-01-13-14-18-47 2019-01-14-14-34-48)
test_seqs=(2019-01-15-14-50-49 2019-01-16-15-06-50 2019-01-17-15-22-51 2019-01-18-15-38-52 2019-01-19-15-54-53)
variants=(micro unet noatt resnet)
declare -A flags=(
  [micro]="--attention unet++ --encoder densenet"
  [unet]="--attention unet --encoder densenet"
  [noatt]="--attention none --encoder densenet"
  [resnet]="--attention unet++ --encoder resnet"
)

cargo build --release -p radarloc-host --features train
mkdir -p "$out"
# A private copy, so rebuilding the workspace during the runs cannot change
# the binary between the two phases.
R=$out/radarloc
cp target/release/radarloc "$R"

# Epochs a run folder has completed (0 if none).
epochs_done() {
  [ -f "$1/state.json" ] && grep -o '"epoch": [0-9]*' "$1/state.json" | head -1 | grep -o '[0-9]*$' || echo 0
}

# Trains one variant; a finished phase is skipped, so rerunning the script
# after an interruption only does what is left.
train_variant() {
  local name=$1 dir=$out/$1
  # shellcheck disable=SC2086 # the flags are words
  local common=(train --data "$data" --train "${train_seqs[@]}" --val "${test_seqs[0]}"
    --preset MICRO ${flags[$name]} --no-geometric --batch 4 --max-steps 500 --out "$dir")
  mkdir -p "$dir"
  if [ "$(epochs_done "$dir")" -lt "$high" ]; then
    RAYON_NUM_THREADS=1 "$R" "${common[@]}" --lr 1e-3 --epochs "$high" >"$dir/train.log" 2>&1
  fi
  if [ "$(epochs_done "$dir")" -lt "$total" ]; then
    RAYON_NUM_THREADS=1 "$R" "${common[@]}" --lr 2.5e-4 --epochs "$total" --resume >>"$dir/train.log" 2>&1
  fi
}

for v in "${variants[@]}"; do
  train_variant "$v" &
done
wait

{
  echo "| variant | flags | training | float mean | float median | int8 mean | int8 median |"
  echo "| --- | --- | --- | --- | --- | --- | --- |"
} >"$out/table.md"
# Packs a trained variant (99.9th-percentile calibration on the first
# training traversal, as the shipped model) and evaluates float and int8.
evaluate() {
  local dir=$out/$1
  "$R" pack --weights "$dir/weights.safetensors" --calibrate "$data/${train_seqs[0]}" \
    --percentile 99.9 --out "$dir/model.rlm"
  mkdir -p "$dir/eval"
  "$R" eval --model "$dir/model.rlm" --weights "$dir/weights.safetensors" \
    --data "$data" --seqs "${test_seqs[@]}" --every 5 --out "$dir/eval" | tee "$dir/eval/table.md"
}

for v in "${variants[@]}"; do
  dir=$out/$v
  # An evaluation newer than the weights is kept.
  if ! [ "$dir/eval/table.md" -nt "$dir/weights.safetensors" ]; then
    evaluate "$v"
  fi
  # Wall time of all epochs (four runs shared two cores).
  secs=$(grep -o '"seconds": [0-9.]*' "$dir/state.json" | awk '{ s += $2 } END { printf "%.0f", s }')
  # The "all" row of eval's table: | all | scans | fm | fmed | im | imed |
  row=$(grep '^| all ' "$dir/eval/table.md" | cut -d'|' -f4-7)
  echo "| $v | \`${flags[$v]}\` | ${secs} s |$row|" >>"$out/table.md"
done
cat "$out/table.md"
