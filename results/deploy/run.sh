#!/bin/bash
# The ONNX deploy loop on Fig. 3's 16 cells (8 joints x 2 cases), seeds 0-2, 10 s each:
# default (Butterworth 2nd order at 20 Hz + linear ramp to 1000 Hz), without the filter, and
# with neither (each command held over the substeps, as in training).
#   results/deploy/run.sh [CKPT] [ONNX] [DEST] [VARIANTS]     e.g. ... runs/deploy-ramp "filter hold"
# Then compare with the eager-torch evaluation of the same checkpoint (the run's results.json):
#   .venv/bin/python results/deploy/summarize.py --results runs/<run>/results.json --deploy-dir DEST
set -e
cd "$(dirname "$0")/../.."
CKPT=${1:-runs/quick-recB/checkpoints/last.pt}
ONNX=${2:-runs/quick-recB/onnx}
DEST=${3:-runs/deploy-eval}
VARIANTS=${4:-filter nofilter hold}
[ -f "$ONNX/deploy.json" ] || .venv/bin/python -m pipeline.export --checkpoint "$CKPT" --out "$ONNX"
declare -A FLAGS=([filter]="" [nofilter]="--no-filter" [hold]="--no-filter --no-interpolation")
for seed in 0 1 2; do
  for task in FL_hip=-0.9 FL_knee=1.8 FR_hip=-0.9 FR_knee=1.8 HL_hip=-0.9 HL_knee=1.8 HR_hip=-0.9 HR_knee=1.8 \
              FL_hip=-1.2 FL_knee=2.1 FR_hip=-1.2 FR_knee=2.1 HL_hip=-1.2 HL_knee=2.1 HR_hip=-1.2 HR_knee=2.1; do
    for v in $VARIANTS; do
      # shellcheck disable=SC2086  # FLAGS holds several words on purpose
      .venv/bin/python -m pipeline.deploy --onnx "$ONNX" --stuck $task --seconds 10 --seed $seed ${FLAGS[$v]} \
          --out "$DEST/$v-$task-$seed" > /dev/null 2>&1
    done
  done
done
echo done
