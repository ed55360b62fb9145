#!/usr/bin/env bash
# The shipped model's training run in PyTorch (python/radarloc_train):
# arm `gp` (L_gp, the first arm) and, if asked for, arm `total`
# (L_total with β_rel, γ_rel floored at 0), each a single-thread process
# (on this 2-core machine two 1-thread processes train 1.4x faster in total
# than one 2-thread process, and one leaves a core for other work).
# Resumable: run it again after a stop.
#
#   bash scripts/train-torch.sh DATASET INPUTS OUT [ARM ...]     (default: gp; also total, gp16, gp16x, gp16x-ft, total-ft, qat, qat-low, qat-r2, qat-r3, qat-r3-b32, frozen-1e-5, frozen-3e-5, qat-r4, qat-r4-bf16, gp16x-long)
#
# DATASET is `radarloc simulate --out DATASET --validation 1 --extra-train 5`
# (the default 5 + 5 traversals, one validation traversal, five more
# training traversals); INPUTS is where `radarloc export-inputs` writes.
# Arm gp16x also trains on the ten traversals after those
# (`--extra-train 15`, EXTRA below); their inputs must be in INPUTS:
#   radarloc simulate --out SIM2 --validation 1 --extra-train 15 --only $EXTRA
#   radarloc export-inputs --data SIM2 --seqs $EXTRA --out INPUTS
set -euo pipefail
cd "$(dirname "$0")/.."
data=$1
inputs=$2
out=$3
shift 3
arms=("${@:-gp}")
TRAIN="2019-01-10-13-30-44 2019-01-11-13-46-45 2019-01-12-14-02-46 2019-01-13-14-18-47 2019-01-14-14-34-48 2019-01-21-16-26-55 2019-01-22-16-42-56 2019-01-23-16-58-57 2019-01-24-08-14-58 2019-01-25-08-30-59"
VAL=2019-01-20-16-10-54
EXTRA="2019-01-26-08-47-00 2019-01-27-09-03-01 2019-01-28-09-19-02 2019-01-29-09-35-03 2019-01-30-09-51-04 2019-01-31-10-07-05 2019-02-01-10-23-06 2019-02-02-10-39-07 2019-02-03-10-55-08 2019-02-04-11-11-09"

cargo build --release -p radarloc-host --bin radarloc
R=target/release/radarloc
mkdir -p "$out"
$R inspect --preset MICRO --graph > "$out/micro.json"
for s in $TRAIN $VAL; do
  [ -f "$inputs/$s.safetensors" ] || $R export-inputs --data "$data" --seqs "$s" --out "$inputs"
done

common=(--graph "$out/micro.json" --inputs "$inputs" --train $TRAIN --val "$VAL"
        --epochs 36 --steps-per-epoch 1500 --samples-per-batch 4 --scans-per-sample 4 --skip 2
        --lr 1e-3 --lr-min 1e-5 --warmup-steps 1000 --schedule cosine --threads 1 --resume)
export PYTHONPATH="$PWD/python${PYTHONPATH:+:$PYTHONPATH}" OMP_NUM_THREADS=1
for arm in "${arms[@]}"; do
  case $arm in
    gp) extra=() ;;
    total) extra=(--geometric --rel-log-weight-min 0) ;;
    # L_gp on 16 independent scans a batch instead of 4 samples of 4
    # consecutive ones (the relative term needs those; L_gp does not).
    gp16) extra=(--samples-per-batch 16 --scans-per-sample 1) ;;
    # gp16 on twice the training traversals (20), 30 epochs.
    gp16x) extra=(--samples-per-batch 16 --scans-per-sample 1 --train $TRAIN $EXTRA --epochs 30) ;;
    # Warm restarts of gp16x's final weights (needs $out/gp16x/checkpoint.pt):
    # a second cosine cycle from lr 3e-4, with L_gp (gp16x-ft) and with
    # L_total, pairs of 4 scans 2 apart, β_rel and γ_rel floored at 0 (total-ft).
    gp16x-ft) extra=(--samples-per-batch 16 --scans-per-sample 1 --train $TRAIN $EXTRA --epochs 20
                     --lr 3e-4 --lr-min 1e-6 --warmup-steps 500 --init "$out/gp16x/checkpoint.pt") ;;
    total-ft) extra=(--geometric --rel-log-weight-min 0 --train $TRAIN $EXTRA --epochs 20
                     --lr 3e-4 --lr-min 1e-6 --warmup-steps 500 --init "$out/gp16x/checkpoint.pt") ;;
    # Quantization-aware fine-tuning of gp16x-ft's best weights (needs
    # $out/gp16x-ft/best.safetensors; the loss weights start where
    # gp16x-ft ended): pack's int8 simulated in the forward pass, BN frozen,
    # 12 epochs, lr 1e-4 (qat) or 3e-5 (qat-low) cosine to 1e-6.
    qat|qat-low)
      lr=1e-4; [ "$arm" = qat-low ] && lr=3e-5
      extra=(--samples-per-batch 16 --scans-per-sample 1 --train $TRAIN $EXTRA --epochs 12
             --lr "$lr" --lr-min 1e-6 --warmup-steps 200 --qat --beta0 -3.0 --gamma0 -4.8
             --init "$out/gp16x-ft/best.safetensors") ;;
    # A second quantization-aware cycle, a warm restart of qat's final
    # weights (needs $out/qat/epoch-012.safetensors; the loss weights start
    # where qat ended): lr 2e-4 cosine to 1e-6, 16 epochs. QAT's training
    # loss was still falling at its last epoch and the training scans' own
    # error is well above zero, so the model is short of steps, not data.
    qat-r2) extra=(--samples-per-batch 16 --scans-per-sample 1 --train $TRAIN $EXTRA --epochs 16
                   --lr 2e-4 --lr-min 1e-6 --warmup-steps 300 --qat --beta0 -3.355 --gamma0 -4.640
                   --init "$out/qat/epoch-012.safetensors") ;;
    # A third quantization-aware cycle, a warm restart of qat-r2's epoch 13
    # (the model shipped at a4942f0: `cp fixtures/models/micro.safetensors
    # $out/qat-r2/epoch-013.safetensors` where qat-r2 did not run), the
    # loss weights where that epoch ended: qat-r2's recipe again (qat-r3),
    # and with batches of 32 scans at the same images per epoch (qat-r3-b32:
    # whether gradient noise holds the training error up). Both write the
    # QAT ranges beside every epoch's weights (`pack --ranges`).
    qat-r3|qat-r3-b32)
      batch=(--samples-per-batch 16); [ "$arm" = qat-r3-b32 ] && batch=(--samples-per-batch 32 --steps-per-epoch 750)
      extra=("${batch[@]}" --scans-per-sample 1 --train $TRAIN $EXTRA --epochs 16
             --lr 2e-4 --lr-min 1e-6 --warmup-steps 300 --qat --beta0 -3.405 --gamma0 -4.588
             --init "$out/qat-r2/epoch-013.safetensors") ;;
    # The shipped epoch (qat-r3's 15th) fine-tuned with its trained ranges
    # held fixed (--init-ranges, momentum 0): whether the weights gain
    # once the ranges stop moving. 3 epochs, lr 1e-5 or 3e-5 cosine to 1e-6.
    frozen-1e-5|frozen-3e-5)
      lr=${arm#frozen-}
      extra=(--samples-per-batch 16 --scans-per-sample 1 --train $TRAIN $EXTRA --epochs 3
             --lr "$lr" --lr-min 1e-6 --warmup-steps 0 --qat --qat-momentum 0 --beta0 -3.527 --gamma0 -4.215
             --init "$out/qat-r3/epoch-015.safetensors" --init-ranges "$out/qat-r3/epoch-015.ranges.json") ;;
    # A fourth QAT cycle with the blob's own rounding simulated
    # (`--qat-rounding tflite`, the default since this cycle: TFLite's double
    # rounding, the int32 bias, rounded-mean pools): a warm restart of the
    # shipped epoch (qat-r3's 15th) from its trained ranges, lr 2e-4 cosine,
    # 8 epochs. qat-r4 in fp32 (the simulation is then bit-exact: the
    # trained network *is* the blob), qat-r4-bf16 under bf16 autocast (the
    # accumulators are not exact there; the rounding is applied to the
    # bf16 values).
    qat-r4|qat-r4-bf16)
      prec=(--fp32); [ "$arm" = qat-r4-bf16 ] && prec=()
      extra=("${prec[@]}" --samples-per-batch 16 --scans-per-sample 1 --train $TRAIN $EXTRA --epochs 8
             --lr 2e-4 --lr-min 1e-6 --warmup-steps 300 --qat --beta0 -3.528 --gamma0 -4.215
             --init "$out/qat-r3/epoch-015.safetensors" --init-ranges "$out/qat-r3/epoch-015.ranges.json") ;;
    # gp16x with twice the schedule (60 epochs, one cosine cycle): whether
    # the float model's error (the median target's limit) falls with steps.
    gp16x-long) extra=(--samples-per-batch 16 --scans-per-sample 1 --train $TRAIN $EXTRA --epochs 60) ;;
    *) echo "unknown arm $arm (gp, total, gp16, gp16x, gp16x-ft, total-ft, qat, qat-low, qat-r2, qat-r3, qat-r3-b32, frozen-1e-5, frozen-3e-5, qat-r4, qat-r4-bf16, gp16x-long)"; exit 2 ;;
  esac
  python3 -m radarloc_train.train "${common[@]}" "${extra[@]}" --out "$out/$arm" > "$out/$arm.log" 2>&1 &
done
wait
