#!/bin/bash
# Compare the finished runs of runs/comparison (those with results.json) into this folder, and
# keep each run's small files (checkpoints stay out of git: 166 MB each).
set -e
cd "$(dirname "$0")/../.."
OUT=results/comparison-quick
RUNS=$(for d in runs/comparison/*/; do [ -f "$d/results.json" ] && echo "${d%/}"; done)
.venv/bin/python -m pipeline.compare --runs $RUNS --out $OUT
for d in $RUNS; do
  dest=$OUT/runs/$(basename "$d")
  mkdir -p "$dest"
  for f in config.json results.json metrics.csv fig3_bars.png learning_curves.png recognizer_confusion.png; do
    [ -f "$d/$f" ] && cp "$d/$f" "$dest/"
  done
done
