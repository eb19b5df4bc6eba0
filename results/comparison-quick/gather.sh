#!/bin/bash
# gather.sh [RUNS_DIR] [OUT]: compare the finished runs of RUNS_DIR (default runs/comparison; those
# with results.json) into OUT (default this folder), and keep each run's small files in OUT/runs
# (checkpoints stay out of git: 166 MB each). Run from anywhere; paths are from the repo root.
set -e
cd "$(dirname "$0")/../.."
RUNS_DIR=${1:-runs/comparison}
OUT=${2:-results/comparison-quick}
RUNS=$(for d in "$RUNS_DIR"/*/; do [ -f "$d/results.json" ] && echo "${d%/}"; done)
.venv/bin/python -m pipeline.compare --runs $RUNS --out "$OUT"
for d in $RUNS; do
  dest=$OUT/runs/$(basename "$d")
  mkdir -p "$dest"
  for f in config.json results.json metrics.csv fig3_bars.png learning_curves.png recognizer_confusion.png; do
    [ -f "$d/$f" ] && cp "$d/$f" "$dest/"
  done
done
