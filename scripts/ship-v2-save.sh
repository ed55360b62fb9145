#!/usr/bin/env bash
# Copies the resumable state of scripts/ship-v2.sh's training runs (each
# run's checkpoint, config, history, best weights, and the quantization-aware
# run's epochs with their ranges, which the selection rule packs) into
# runs/v2-ship/, to be committed: a session on another machine then resumes
# them where they stopped (ship-v2.sh restores them).
#
#   bash scripts/ship-v2-save.sh [WORK]     (default: out/v2-ship)
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-out/v2-ship}
for dir in "$work"/runs/*/; do
  run=$(basename "$dir")
  [ -f "$dir/checkpoint.pt" ] || continue
  dest=runs/v2-ship/$run
  mkdir -p "$dest"
  cp -a "$dir"/{checkpoint.pt,config.json,history.json} "$dest/"
  [ -f "$dir/best.safetensors" ] && cp -a "$dir/best.safetensors" "$dest/"
  case $run in qat*) cp -a "$dir"/epoch-*.safetensors "$dir"/epoch-*.ranges.json "$dest/" 2>/dev/null || true ;; esac
  echo "$run: $(python3 -c "import json,sys; h=json.load(open(sys.argv[1])); print(len(h), 'epochs, last validation mean', round(h[-1]['val']['mean_m'], 2), 'm')" "$dest/history.json")"
done
