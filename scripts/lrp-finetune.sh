#!/usr/bin/env bash
# Does the paper's relative-pose term help once L_gp has converged?
# Continues a finished L_gp-only run (the shipped MICRO's checkpoint folder)
# for EPOCHS more epochs at lr 2.5e-4 three ways, from the same checkpoint:
#   gp   L_gp only (the control),
#   rp2  L_total with consecutive scans 2 apart (the paper's sampling),
#   rp8  L_total with consecutive scans 8 apart (about 2 s, 10-20 m).
#
#   bash scripts/lrp-finetune.sh RUN DATASET OUT [EPOCHS]
#
# Writes OUT/<arm>/ (checkpoints, train.log with the validation errors per
# epoch, eval/ on the 5 test traversals) and OUT/table.md; rerunning it
# keeps the arms that finished.
set -euo pipefail
cd "$(dirname "$0")/.."
run=$1
data=$2
out=$3
more=${4:-4}
train_seqs=(2019-01-10-13-30-44 2019-01-11-13-46-45 2019-01-12-14-02-46 2019-01-13-14-18-47 2019-01-14-14-34-48)
test_seqs=(2019-01-15-14-50-49 2019-01-16-15-06-50 2019-01-17-15-22-51 2019-01-18-15-38-52 2019-01-19-15-54-53)
arms=(gp rp2 rp8)
declare -A flags=([gp]="--no-geometric" [rp2]="--skip 2" [rp8]="--skip 8")

cargo build --release -p radarloc-host --features train
mkdir -p "$out"
R=$out/radarloc
cp target/release/radarloc "$R"

epochs_done() {
  grep -o '"epoch": [0-9]*' "$1/state.json" | head -1 | grep -o '[0-9]*$'
}
done_epochs=$(epochs_done "$run")

for a in "${arms[@]}"; do
  dir=$out/$a
  # A finished arm is kept, so rerunning only does what is left.
  if [ -f "$dir/state.json" ] && [ "$(epochs_done "$dir")" -ge $((done_epochs + more)) ]; then
    continue
  fi
  mkdir -p "$dir"
  cp "$run"/{checkpoint.bpk,optimizer.bpk,state.json} "$dir/"
  # shellcheck disable=SC2086 # the flags are words
  RAYON_NUM_THREADS=1 "$R" train --data "$data" --train "${train_seqs[@]}" --val "${test_seqs[0]}" \
    --preset MICRO ${flags[$a]} --batch 4 --max-steps 500 --lr 2.5e-4 \
    --epochs $((done_epochs + more)) --out "$dir" --resume >"$dir/train.log" 2>&1 &
done
wait

{
  echo "| arm | flags | float mean | float median |"
  echo "| --- | --- | --- | --- |"
} >"$out/table.md"
for a in "${arms[@]}"; do
  dir=$out/$a
  mkdir -p "$dir/eval"
  "$R" eval --weights "$dir/weights.safetensors" --data "$data" --seqs "${test_seqs[@]}" \
    --every 5 --out "$dir/eval" | tee "$dir/eval/table.md"
  row=$(grep '^| all ' "$dir/eval/table.md" | cut -d'|' -f4-5)
  echo "| $a | \`${flags[$a]}\` |$row|" >>"$out/table.md"
done
cat "$out/table.md"
