#!/usr/bin/env bash
# Ships trained MICRO weights: fixtures/models/micro.{safetensors,rlm}, the
# golden vectors for the firmware, and the evaluation on the 5 held-out test
# traversals (docs/eval: table with both nearest-neighbour baselines, the
# full one and the flash-matched one chosen on the validation traversal, CDFs,
# trajectories; the pose filter's table and plots in docs/eval/filter;
# quant-error.txt; for weights shipped with their trained ranges, the QAT
# forward on the same scans, qat-forward-table.md) that README quotes.
#
#   bash scripts/ship-micro.sh WEIGHTS DATASET [INPUTS]
#
# DATASET is a `radarloc simulate` folder; its world.json names the
# training, validation, test and generalization traversals (v1's shipped
# model: `radarloc simulate --version v1 --out DATASET --validation 1
# --extra-train 5`). EVAL_DIR (default docs/eval) is where the evaluation goes.
# INPUTS (optional) is the run's `export-inputs` folder: the raw-pixel
# nearest-neighbour baseline's database is then every training traversal
# found there (the ten of DATASET and the ten more of train-torch.sh's
# gp16x arm), the images the model trained on; without it, the ten of
# DATASET.
# The calibration set (the first training traversal, or every third scan
# of three of them), percentile and range equalization (on, or off for
# weights trained quantization-aware, which saw the plain ranges) are
# chosen on the validation traversal (never a test one): those whose int8
# mean translation error there is lowest. Weights from a quantization-aware
# run come with the ranges they trained (WEIGHTS minus .safetensors plus
# .ranges.json); those are a candidate too (`pack --ranges`). Either way
# fixtures/models/micro.{safetensors,ranges.json} are the weights and the
# ranges the blob was quantized with (trained, or calibrated: then the
# equalized weights and `pack --write-ranges`), so that `pack --weights
# micro.safetensors --ranges micro.ranges.json` makes micro.rlm's network.
set -euo pipefail
cd "$(dirname "$0")/.."
weights=$1
data=$2
# The splits, from the dataset's world.json (`radarloc simulate` writes them).
split() { python3 -c "import json,sys; print(' '.join(t['name'] for t in json.load(open(sys.argv[1]))['traversals'] if t['split'] == sys.argv[2]))" "$data/world.json" "$1"; }
read -r -a train_seqs <<< "$(split train)"
read -r -a test_seqs <<< "$(split test)"
read -r -a gen_seqs <<< "$(split generalization)"
val_seq=$(split validation)
inputs=${3:-}
eval_dir=${EVAL_DIR:-docs/eval}
baseline=(--baseline-db "${train_seqs[@]}")
if [ -n "$inputs" ]; then
  # Every training traversal the run exported (v1: also the ten of a
  # second dataset, SIM2 in train-torch.sh), never a held-out one.
  baseline=(--baseline-inputs "$inputs" --baseline-db "${train_seqs[@]}")
  for f in "$inputs"/*.safetensors; do
    s=$(basename "$f" .safetensors)
    case " ${train_seqs[*]} ${test_seqs[*]} ${gen_seqs[*]} $val_seq " in *" $s "*) ;; *) baseline+=("$s") ;; esac
  done
fi

cargo build --release -p radarloc-host --bin radarloc
R=target/release/radarloc
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Calibration: one training traversal, or every third scan of three
# spread over the training set (more conditions, as many images);
# percentile 99.9 or 99.99 (100, min/max, lost on every model so far).
spread=$(for s in "${train_seqs[0]}" "${train_seqs[5]}" "${train_seqs[9]}"; do
           ls "$data/$s/radar/"*.png | awk 'NR % 3 == 1'
         done | tr '\n' ' ')
calib_sets=("$data/${train_seqs[0]}" "$spread")
# A blob's int8 mean translation error (m) on the validation traversal.
val_error() {
  $R eval --model "$1" --data "$data" --seqs "$val_seq" --every 5 \
    | awk -F'|' '$2 ~ /^ all / { split($6, a, " "); print a[1] }'
}
label() { if [ "$(wc -w <<< "$1")" = 1 ]; then echo "one training traversal"; else echo "every 3rd scan of three training traversals"; fi; }
best=""
best_set=""
best_eq=""
best_err=""
for c in "${calib_sets[@]}"; do
  for p in 99.9 99.99; do
    for eq in on off; do
      flag=(); [ "$eq" = off ] && flag=(--no-equalize)
      # shellcheck disable=SC2086 # $c is a list of folders
      $R pack --weights "$weights" --calibrate $c --percentile "$p" "${flag[@]}" --out "$tmp/micro.rlm" >/dev/null
      err=$(val_error "$tmp/micro.rlm")
      echo "calibration on $(label "$c"), percentile $p, equalization $eq: int8 mean translation error on the validation traversal $err m"
      if [ -z "$best" ] || awk -v a="$err" -v b="$best_err" 'BEGIN { exit !(a < b) }'; then
        best=$p
        best_set=$c
        best_eq=$eq
        best_err=$err
      fi
    done
  done
done
ranges=${weights%.safetensors}.ranges.json
trained=""
if [ -f "$ranges" ]; then
  $R pack --weights "$weights" --ranges "$ranges" --out "$tmp/micro.rlm" >/dev/null
  err=$(val_error "$tmp/micro.rlm")
  echo "the ranges quantization-aware training learned ($ranges): int8 mean translation error on the validation traversal $err m"
  if awk -v a="$err" -v b="$best_err" 'BEGIN { exit !(a <= b) }'; then trained=yes; fi
fi

cp "$weights" fixtures/models/micro.safetensors
rm -f fixtures/models/micro.ranges.json
if [ -n "$trained" ]; then
  choice="the ranges quantization-aware training learned (fixtures/models/micro.ranges.json)"
  cp "$ranges" fixtures/models/micro.ranges.json
  $R pack --weights fixtures/models/micro.safetensors --ranges fixtures/models/micro.ranges.json \
    --fix-noise-data "$data/$val_seq" --out fixtures/models/micro.rlm
  cp fixtures/models/micro.safetensors "$tmp/equalized.safetensors"
else
  choice="calibration on $(label "$best_set"), percentile $best, equalization $best_eq"
  eq_flag=(); [ "$best_eq" = off ] && eq_flag=(--no-equalize)
  # shellcheck disable=SC2086
  $R pack --weights fixtures/models/micro.safetensors --calibrate $best_set \
    --percentile "$best" "${eq_flag[@]}" --fix-noise-data "$data/$val_seq" \
    --equalized-weights "$tmp/equalized.safetensors" --write-ranges "$tmp/ranges.json" \
    --out fixtures/models/micro.rlm
  # Shipped as quantized: the weights after equalization (the same float
  # function) and the calibrated ranges, from which `pack --ranges` makes
  # this blob again and the PyTorch QAT forward simulates it code for code.
  cp "$tmp/equalized.safetensors" fixtures/models/micro.safetensors
  cp "$tmp/ranges.json" fixtures/models/micro.ranges.json
fi
echo "chosen: $choice"
$R golden --model fixtures/models/micro.rlm --out fixtures/golden --scans \
  fixtures/sim/2019-01-10-13-30-44/radar/1547127044000000.png \
  fixtures/sim/2019-01-10-13-30-44/radar/1547127044252500.png \
  fixtures/sim/2019-01-11-13-46-45/radar/1547214405000000.png \
  fixtures/sim/2019-01-11-13-46-45/radar/1547214405252500.png
mkdir -p "$eval_dir"
$R eval --model fixtures/models/micro.rlm --weights fixtures/models/micro.safetensors \
  --data "$data" --seqs "$val_seq" --every 5 | tee "$eval_dir/validation-table.md"
$R eval --model fixtures/models/micro.rlm --weights fixtures/models/micro.safetensors \
  --data "$data" --seqs "${test_seqs[@]}" --every 5 "${baseline[@]}" --flash-matched-val "$val_seq" \
  --out "$eval_dir" | tee "$eval_dir/table.md"
echo "$choice (chosen on $val_seq)" >> "$eval_dir/table.md"
# The generalization split (the route driven backwards), reported apart.
if [ "${#gen_seqs[@]}" -gt 0 ]; then
  $R eval --model fixtures/models/micro.rlm --weights fixtures/models/micro.safetensors \
    --data "$data" --seqs "${gen_seqs[@]}" --every 5 "${baseline[@]}" --flash-matched-val "$val_seq" \
    --out "$eval_dir/generalization" | tee "$eval_dir/generalization-table.md"
fi
# A quantization-aware model's float column: the trained network itself
# (the QAT forward with its trained ranges, fp32) on the same test scans.
if [ -n "$trained" ] && [ -n "$inputs" ]; then
  $R inspect --preset MICRO --graph > "$tmp/micro.json"
  for s in "${test_seqs[@]}"; do
    [ -f "$inputs/$s.safetensors" ] || $R export-inputs --data "$data" --seqs "$s" --out "$inputs"
  done
  PYTHONPATH="$PWD/python${PYTHONPATH:+:$PYTHONPATH}" python3 -m radarloc_train.evaluate \
    --graph "$tmp/micro.json" --weights fixtures/models/micro.safetensors \
    --ranges fixtures/models/micro.ranges.json --inputs "$inputs" --seqs "${test_seqs[@]}" \
    --every 5 --json "$eval_dir/qat-forward.json" | tee "$eval_dir/qat-forward-table.md"
fi
# The pose filter on every scan of the test traversals (wheel-gyro odometry,
# the fix noise calibrated into the blob on the validation traversal).
$R eval --model fixtures/models/micro.rlm --data "$data" --seqs "${test_seqs[@]}" --filter \
  --out "$eval_dir/filter" | tee "$eval_dir/filter-table.md"
# Where int8 loses accuracy, layer by layer (against the equalized float network).
$R quant-error --weights "$tmp/equalized.safetensors" --model fixtures/models/micro.rlm \
  --scans "$data/$val_seq" --every 20 > "$eval_dir/quant-error.txt"
