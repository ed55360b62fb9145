#!/usr/bin/env bash
# The paper's Table II with the PyTorch recipe (python/radarloc_train): the
# full MICRO with the geometric constraint (L_total), MICRO without it
# (L_gp only: the shipped recipe), and the U-Net attention, no attention
# and ResNet-encoder variants (L_gp, as shipped), trained alike, each packed
# to int8 and evaluated on the 5 held-out test traversals.
#
#   bash scripts/ablation-torch.sh DATASET INPUTS OUT [EPOCHS [SEED]]
#
# VARIANTS="no-gc resnet" (environment) runs only those, e.g. for a second
# seed into another OUT.
#
# DATASET and INPUTS as for scripts/train-torch.sh (the 20 training
# traversals' inputs in INPUTS). The schedule is fixed before any run and
# the same for every variant: EPOCHS (default 6) of 1 500 steps, lr 1e-3
# with 1 000 warm-up steps and cosine to 1e-5 (the shipped first cycle's
# shape, a fifth of its length), batches of 16 scans (L_total: 4 samples of
# 4 scans 2 apart), SEED (default 1), one thread, one variant at a time.
# Each variant is packed like the shipped float model's PTQ (first training
# traversal, percentile 99.9, range equalization on) and evaluated on every
# 5th scan of the test traversals, float and int8. Writes OUT/<variant>/
# (the trainer's checkpoints and history, model.rlm, eval/) and
# OUT/table.md; rerunning resumes where it stopped.
set -euo pipefail
cd "$(dirname "$0")/.."
data=$1
inputs=$2
out=$3
epochs=${4:-6}
seed=${5:-1}
TRAIN="2019-01-10-13-30-44 2019-01-11-13-46-45 2019-01-12-14-02-46 2019-01-13-14-18-47 2019-01-14-14-34-48 2019-01-21-16-26-55 2019-01-22-16-42-56 2019-01-23-16-58-57 2019-01-24-08-14-58 2019-01-25-08-30-59 2019-01-26-08-47-00 2019-01-27-09-03-01 2019-01-28-09-19-02 2019-01-29-09-35-03 2019-01-30-09-51-04 2019-01-31-10-07-05 2019-02-01-10-23-06 2019-02-02-10-39-07 2019-02-03-10-55-08 2019-02-04-11-11-09"
VAL=2019-01-20-16-10-54
test_seqs=(2019-01-15-14-50-49 2019-01-16-15-06-50 2019-01-17-15-22-51 2019-01-18-15-38-52 2019-01-19-15-54-53)
read -r -a variants <<< "${VARIANTS:-full no-gc unet noatt resnet}"
declare -A preset=([full]=MICRO [no-gc]=MICRO [unet]=MICRO-UNET [noatt]=MICRO-NOATT [resnet]=MICRO-RESNET)
declare -A label=(
  [full]="full: UNet++ attention, DenseNet, L_total (GC)"
  [no-gc]="w/o GC: L_gp only (the shipped recipe)"
  [unet]="U-Net attention (L_gp)"
  [noatt]="no attention (L_gp)"
  [resnet]="ResNet encoder (L_gp)"
)
declare -A loss=(
  [full]="--geometric --rel-log-weight-min 0 --samples-per-batch 4 --scans-per-sample 4 --skip 2"
  [no-gc]="--samples-per-batch 16 --scans-per-sample 1"
  [unet]="--samples-per-batch 16 --scans-per-sample 1"
  [noatt]="--samples-per-batch 16 --scans-per-sample 1"
  [resnet]="--samples-per-batch 16 --scans-per-sample 1"
)

cargo build --release -p radarloc-host --bin radarloc
mkdir -p "$out"
# A private copy: rebuilding the workspace during the runs cannot change it.
R=$out/radarloc
cp target/release/radarloc "$R"
export PYTHONPATH="$PWD/python${PYTHONPATH:+:$PYTHONPATH}" OMP_NUM_THREADS=1

for v in "${variants[@]}"; do
  dir=$out/$v
  mkdir -p "$dir"
  "$R" inspect --preset "${preset[$v]}" --graph >"$dir/graph.json"
  # shellcheck disable=SC2086 # the loss flags are words
  python3 -m radarloc_train.train --graph "$dir/graph.json" --inputs "$inputs" --train $TRAIN --val "$VAL" \
    --epochs "$epochs" --steps-per-epoch 1500 ${loss[$v]} --seed "$seed" \
    --lr 1e-3 --lr-min 1e-5 --warmup-steps 1000 --schedule cosine --threads 1 --resume \
    --out "$dir" >>"$dir/train.log" 2>&1
done

{
  echo "| variant | preset | training | float mean | float median | int8 mean | int8 median |"
  echo "| --- | --- | --- | --- | --- | --- | --- |"
} >"$out/table.md"
for v in "${variants[@]}"; do
  dir=$out/$v
  if ! [ "$dir/eval/table.md" -nt "$dir/weights.safetensors" ]; then
    "$R" pack --weights "$dir/weights.safetensors" --calibrate "$data/2019-01-10-13-30-44" \
      --percentile 99.9 --out "$dir/model.rlm" >/dev/null
    mkdir -p "$dir/eval"
    "$R" eval --model "$dir/model.rlm" --weights "$dir/weights.safetensors" \
      --data "$data" --seqs "${test_seqs[@]}" --every 5 --out "$dir/eval" >"$dir/eval/table.md"
  fi
  secs=$(python3 -c "import json,sys; print(round(sum(e['seconds'] for e in json.load(open(sys.argv[1])))))" "$dir/history.json")
  row=$(grep '^| all ' "$dir/eval/table.md" | cut -d'|' -f4-7)
  echo "| ${label[$v]} | ${preset[$v]} | ${secs} s |$row|" >>"$out/table.md"
done
cat "$out/table.md"
