#!/usr/bin/env bash
# The shipped MICRO on simulator v2, from a fresh clone, in one command:
# simulate → export → train → select → pack → evaluate. Resumable: run it
# again after a stop and every finished stage is skipped, every training
# run continues from its last epoch's checkpoint.
#
#   bash scripts/ship-v2.sh [WORK]          (default: out/v2-ship)
#
# Stages and the rule behind every choice (no epoch is picked by hand; the
# validation traversal decides, never a test one):
#   1. simulate: `radarloc simulate --version v2 --validation 1
#      --extra-train 15 --generalization 2` (20 training, 1 validation,
#      5 test and 2 generalization traversals; about 45 GB);
#   2. export the network inputs of the training and validation traversals;
#   3. float training, L_gp on 16 scans a batch, 30 epochs, one cosine
#      cycle from 1e-3, two seeds side by side (one process per core);
#      rule: the seed whose best epoch has the lower validation mean error
#      goes on, from that best epoch;
#   3b. warm restarts, at most three: another cosine cycle (20 epochs, lr
#      3e-4 to 1e-6) from the best epoch so far; rule: a cycle goes on,
#      and earns the next, if its best validation mean is lower;
#   4. quantization-aware training from it (pack's int8 in the forward
#      pass with the blob's own rounding, fp32, 12 epochs, lr 1e-4 cosine
#      to 1e-6), loss weights from where stage 3 ended;
#      rule: every QAT epoch is packed with the ranges it trained and run
#      int8 through the core on the validation traversal (every 5th scan);
#      the lowest mean error ships;
#   5. scripts/ship-micro.sh packs it (its own rule on the validation
#      traversal: calibrated or trained ranges), writes the golden vectors
#      and the evaluation: test split, generalization split, both
#      nearest-neighbour baselines, the pose filter (EVAL_DIR=docs/eval/v2);
#   6. the new model on the v1 benchmark's five test traversals, beside the
#      model shipped before it (docs/eval/v2/v1-test-table.md).
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-out/v2-ship}
data=$work/data
inputs=$work/inputs
runs=$work/runs
mkdir -p "$work" "$runs"
# A run carried over from another machine (`bash scripts/ship-v2-save.sh`
# copies each run's resumable state into runs/v2-ship/, which is committed):
# restored where this machine has none. The data is not carried: it is
# simulated again, bit for bit the same.
for saved in runs/v2-ship/*/; do
  [ -f "$saved/checkpoint.pt" ] || continue
  run=$(basename "$saved")
  if [ ! -f "$runs/$run/checkpoint.pt" ]; then
    mkdir -p "$runs/$run" && cp -a "$saved/." "$runs/$run/"
    echo "restored $run from runs/v2-ship"
  fi
done

cargo build --release -p radarloc-host --bin radarloc
R=target/release/radarloc
pip_ok=$(python3 -c 'import torch, safetensors, numpy' 2>/dev/null && echo yes || true)
[ -n "$pip_ok" ] || python3 -m pip install --quiet --disable-pip-version-check -c python/constraints.txt ./python

# 1. Simulate (done once every traversal has its timestamps).
if [ ! -f "$data/world.json" ] || [ "$(ls "$data"/*/radar.timestamps 2>/dev/null | wc -l)" -lt 28 ]; then
  $R simulate --out "$data" --version v2 --validation 1 --extra-train 15 --generalization 2
fi
split() { python3 -c "import json,sys; print(' '.join(t['name'] for t in json.load(open(sys.argv[1]))['traversals'] if t['split'] == sys.argv[2]))" "$data/world.json" "$1"; }
TRAIN=$(split train)
VAL=$(split validation)
echo "training: $(wc -w <<< "$TRAIN") traversals; validation: $VAL; test: $(split test); generalization: $(split generalization)"

# 2. Inputs.
for s in $TRAIN $VAL; do
  [ -f "$inputs/$s.safetensors" ] || $R export-inputs --data "$data" --seqs "$s" --out "$inputs"
done
$R inspect --preset MICRO --graph > "$work/micro.json"
export PYTHONPATH="$PWD/python${PYTHONPATH:+:$PYTHONPATH}" OMP_NUM_THREADS=1
# shellcheck disable=SC2206 # word lists
common=(--graph "$work/micro.json" --inputs "$inputs" --train $TRAIN --val "$VAL"
        --steps-per-epoch 1500 --samples-per-batch 16 --scans-per-sample 1 --threads 1 --resume)
# A run is finished when its history has all its epochs.
finished() { python3 -c "import json,sys; h=json.load(open(sys.argv[1]+'/history.json')); sys.exit(0 if len(h) >= int(sys.argv[2]) else 1)" "$1" "$2" 2>/dev/null; }
history_field() { python3 -c "import json,sys; h=json.load(open(sys.argv[1]+'/history.json')); print(eval(sys.argv[2]))" "$1" "$2"; }

# 3. Float training, two seeds side by side.
for seed in 1 2; do
  if ! finished "$runs/float-s$seed" 30; then
    python3 -m radarloc_train.train "${common[@]}" --epochs 30 --lr 1e-3 --lr-min 1e-5 \
      --warmup-steps 1000 --schedule cosine --seed "$seed" --out "$runs/float-s$seed" \
      >> "$runs/float-s$seed.log" 2>&1 &
  fi
done
wait
best_of() { history_field "$1" "min(r['val']['mean_m'] for r in h)"; }
# Every rule's comparison: is validation error $1 lower than $2?
lower() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a < b) }'; }
b1=$(best_of "$runs/float-s1"); b2=$(best_of "$runs/float-s2")
seed=1; lower "$b2" "$b1" && seed=2
float=$runs/float-s$seed
echo "float: seed 1 best validation mean $b1 m, seed 2 $b2 m → $float"
beta=$(history_field "$float" "h[-1]['beta']"); gamma=$(history_field "$float" "h[-1]['gamma']")

# 3b. Warm restarts: another cosine cycle from the best epoch so far
#     (20 epochs, lr 3e-4 to 1e-6, warmup 500, the same seed, the loss
#     weights from where the cycle before ended), at most three.
#     rule: a cycle goes on (and earns the next) if its best validation
#     mean is lower than the best before it.
qat=$runs/qat
for ft in "$runs/float-ft" "$runs/float-ft2" "$runs/float-ft3"; do
  if ! finished "$ft" 20; then
    python3 -m radarloc_train.train "${common[@]}" --epochs 20 --lr 3e-4 --lr-min 1e-6 \
      --warmup-steps 500 --schedule cosine --seed "$seed" --beta0 "$beta" --gamma0 "$gamma" \
      --init "$float/best.safetensors" --out "$ft" >> "$ft.log" 2>&1
  fi
  bf=$(best_of "$ft"); bc=$(best_of "$float")
  if ! lower "$bf" "$bc"; then
    echo "warm restart $(basename "$ft"): best validation mean $bf m, not below $bc m → $float"
    break
  fi
  echo "warm restart $(basename "$ft"): best validation mean $bf m against $bc m → $ft"
  float=$ft; qat=$runs/qat-${ft##*/float-}
  beta=$(history_field "$float" "h[-1]['beta']"); gamma=$(history_field "$float" "h[-1]['gamma']")
done

# 4. Quantization-aware training.
if ! finished "$qat" 12; then
  python3 -m radarloc_train.train "${common[@]}" --epochs 12 --lr 1e-4 --lr-min 1e-6 \
    --warmup-steps 200 --schedule cosine --qat --fp32 --beta0 "$beta" --gamma0 "$gamma" \
    --init "$float/best.safetensors" --out "$qat" >> "$qat.log" 2>&1
fi
best=""; best_err=""; : > "$work/qat-epochs.txt"
for w in "$qat"/epoch-*.safetensors; do
  $R pack --weights "$w" --ranges "${w%.safetensors}.ranges.json" --out "$work/candidate.rlm" >/dev/null
  err=$($R eval --model "$work/candidate.rlm" --data "$data" --seqs "$VAL" --every 5 \
        | awk -F'|' '$2 ~ /^ all / { split($6, a, " "); print a[1] }')
  echo "$(basename "$w"): int8 mean translation error on the validation traversal $err m" | tee -a "$work/qat-epochs.txt"
  if [ -z "$best" ] || lower "$err" "$best_err"; then best=$w; best_err=$err; fi
done
echo "shipping $best ($best_err m on the validation traversal)" | tee -a "$work/qat-epochs.txt"

# 5. Pack, golden vectors, evaluation.
EVAL_DIR=docs/eval/v2 bash scripts/ship-micro.sh "$best" "$data" "$inputs"
cp "$work/qat-epochs.txt" docs/eval/v2/qat-epochs.txt

# 6. The new model on the v1 benchmark's held-out traversals, beside the
#    model shipped before it (docs/eval/table.md: the same traversals, the
#    same every 5th scan). v1 is reproducible bit for bit: only those five
#    traversals are simulated again.
v1=$work/v1
read -r -a v1_test <<< "$(awk -F'|' '$2 ~ /^ 20/ { gsub(/ /, "", $2); print $2 }' docs/eval/table.md | tr '\n' ' ')"
if [ "$(for s in "${v1_test[@]}"; do ls "$v1/$s/radar.timestamps"; done 2>/dev/null | wc -l)" -lt "${#v1_test[@]}" ]; then
  $R simulate --out "$v1" --version v1 --validation 1 --extra-train 5 --only "${v1_test[@]}"
fi
$R eval --model fixtures/models/micro.rlm --weights fixtures/models/micro.safetensors \
  --data "$v1" --seqs "${v1_test[@]}" --every 5 | tee docs/eval/v2/v1-test-table.md
