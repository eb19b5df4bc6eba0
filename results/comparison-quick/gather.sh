#!/bin/bash
# gather.sh [RUNS_DIR] [OUT] [COMPARE ARGS...]: copy the small files of each finished run of
# RUNS_DIR (default runs/comparison; those with results.json) into OUT/runs (default this
# folder; checkpoints stay out of git: 166 MB each), then compare every run in OUT/runs into OUT.
# Extra arguments go to pipeline.compare, e.g. --allow-mixed commit. Paths are from the repo root.
set -e
cd "$(dirname "$0")/../.."
RUNS_DIR=${1:-runs/comparison}
OUT=${2:-results/comparison-quick}
shift $(( $# < 2 ? $# : 2 ))
for d in "$RUNS_DIR"/*/; do
  [ -f "$d/results.json" ] || continue
  dest=$OUT/runs/$(basename "$d")
  mkdir -p "$dest"
  for f in config.json results.json metrics.csv fig3_bars.png learning_curves.png recognizer_confusion.png; do
    [ -f "$d/$f" ] && cp "$d/$f" "$dest/"
  done
done
.venv/bin/python -m pipeline.compare --runs "$OUT"/runs/* --out "$OUT" "$@"
