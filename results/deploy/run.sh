#!/bin/bash
# The ONNX deploy loop on Fig. 3's 16 cells (8 joints x 2 cases), seeds 0-2, 10 s each:
# default (Butterworth 2nd order at 20 Hz + linear ramp to 1000 Hz), without the filter, and
# with neither (each command held over the substeps, as in training).
# Compare with the eager-torch evaluation of the same checkpoint (results.json of the run).
set -e
cd "$(dirname "$0")/../.."
CKPT=${1:-runs/quick-recB/checkpoints/last.pt}
ONNX=${2:-runs/quick-recB/onnx}
[ -f "$ONNX/deploy.json" ] || .venv/bin/python -m pipeline.export --checkpoint "$CKPT" --out "$ONNX"
for seed in 0 1 2; do
  for task in FL_hip=-0.9 FL_knee=1.8 FR_hip=-0.9 FR_knee=1.8 HL_hip=-0.9 HL_knee=1.8 HR_hip=-0.9 HR_knee=1.8 \
              FL_hip=-1.2 FL_knee=2.1 FR_hip=-1.2 FR_knee=2.1 HL_hip=-1.2 HL_knee=2.1 HR_hip=-1.2 HR_knee=2.1; do
    .venv/bin/python -m pipeline.deploy --onnx "$ONNX" --stuck $task --seconds 10 --seed $seed \
        --out runs/deploy-eval/filter-$task-$seed > /dev/null 2>&1
    .venv/bin/python -m pipeline.deploy --onnx "$ONNX" --stuck $task --seconds 10 --seed $seed --no-filter \
        --out runs/deploy-eval/nofilter-$task-$seed > /dev/null 2>&1
    .venv/bin/python -m pipeline.deploy --onnx "$ONNX" --stuck $task --seconds 10 --seed $seed --no-filter \
        --no-interpolation --out runs/deploy-eval/hold-$task-$seed > /dev/null 2>&1
  done
done
echo done
