"""Draws this folder's figures from its runs' small files (python results/learner-speed/plot.py).

learning.png: the training reward per step of each run against frames (fp32 and bf16, seeds
0 and 1), a 10-round trailing mean (Fig. 4's series and smoothing). wall.png: where the loop's
time went in the runs of `make train` before and after the change (results.json ``wall_s``).
whole.png: the whole command's wall time (time.txt) of each before/after pair measured one
after the other, split into the loop, the evaluation, the wait for the closing diagnostics and
the rest (start-up, and for runs that do not time it, the evaluation)."""

from __future__ import annotations

import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(os.path.dirname(HERE)))  # the checkout's pipeline

from pipeline.evaluation.figures.fig4_learning import reward_series  # noqa: E402
from pipeline.evaluation.plots import moving_average  # noqa: E402

RUNS = {"bf16-seed0": ("bf16, seed 0 (make train)", "C0", "-"), "bf16-seed1": ("bf16, seed 1", "C0", "--"),
        "fp32-seed0": ("fp32, seed 0", "C3", "-"), "fp32-seed1": ("fp32, seed 1", "C3", "--"),
        "before-make-train": ("before (fp32, earlier commit), seed 0", "0.5", ":")}


def _curve(run: str):
    """(frames, the reward per step's 10-round trailing mean): Fig. 4's reading of metrics.csv."""
    frames, reward = reward_series({"path": os.path.join(HERE, "runs", run)})
    return frames, moving_average(reward, 10)


def learning() -> None:
    fig, ax = plt.subplots(figsize=(7, 4))
    for run, (label, color, style) in RUNS.items():
        if os.path.isfile(os.path.join(HERE, "runs", run, "metrics.csv")):
            x, y = _curve(run)
            ax.plot(x / 1e3, y, color=color, linestyle=style, label=label)
    ax.set_xlabel("environment frames (thousands, all robots)")
    ax.set_ylabel("training reward per step (10-round mean)")
    ax.set_title("Ref+MetaRL, quick preset, A1: bf16 against fp32")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(HERE, "learning.png"), dpi=120)


def wall() -> None:
    parts = ("update", "collect", "adaptation_contexts", "adaptation_contexts_wait", "diagnose")
    runs = {"before": "before-make-train", "after": "bf16-seed0"}
    fig, ax = plt.subplots(figsize=(7, 3))
    for i, run in enumerate(runs.values()):
        with open(os.path.join(HERE, "runs", run, "results.json")) as f:
            wall_s = json.load(f)["wall_s"]
        left = 0.0
        for j, part in enumerate(parts):
            value = wall_s.get(part, 0.0)
            ax.barh(i, value, left=left, color=f"C{j}", label=part if i == 0 else None)
            left += value
        ax.text(left + 10, i, f"loop {wall_s['train']:.0f} s", va="center", fontsize=8)
    ax.set_yticks(range(len(runs)), list(runs))
    ax.set_xlim(0, 1.9 * ax.get_xlim()[1])  # room on the right for the legend
    ax.set_xlabel("seconds of the learner's time (results.json wall_s; the loop is 'train')")
    ax.set_title("make train: where the learner's time went")
    ax.legend(fontsize=7, loc="center right")
    fig.tight_layout()
    fig.savefig(os.path.join(HERE, "wall.png"), dpi=120)


PAIRS = {"make train": ("final-before-make-train", "final-after-make-train"),
         "diagonal, quick": ("final-before-diagonal", "final-after-diagonal")}


def elapsed_s(run: str) -> float:
    """The whole command's wall time from ``/usr/bin/time -v`` (time.txt), in seconds."""
    with open(os.path.join(HERE, "runs", run, "time.txt")) as f:
        line = next(ln for ln in f if "Elapsed (wall clock)" in ln)
    seconds = 0.0
    for part in line.rsplit(" ", 1)[1].strip().split(":"):
        seconds = 60 * seconds + float(part)
    return seconds


def whole() -> None:
    sides = ("before", "after")
    rows = [(f"{pair}: {side}", run) for pair, runs in PAIRS.items() for side, run in zip(sides, runs)
            if os.path.isfile(os.path.join(HERE, "runs", run, "time.txt"))]
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(8, 3.2))
    for i, (_, run) in enumerate(rows):
        with open(os.path.join(HERE, "runs", run, "results.json")) as f:
            wall_s = json.load(f)["wall_s"]
        total = elapsed_s(run)
        parts = {"loop": wall_s["train"], "evaluation": wall_s.get("evaluate", 0.0),
                 "diagnostics (wait)": wall_s.get("diagnose", 0.0)}
        parts["rest (before: with the evaluation)"] = total - sum(parts.values())
        left = 0.0
        for j, (part, value) in enumerate(parts.items()):
            ax.barh(i, value, left=left, color=f"C{j}", label=part if i == 0 else None)
            left += value
        ax.text(left + 15, i, f"{total / 60:.1f} min", va="center", fontsize=8)
    ax.set_yticks(range(len(rows)), [label for label, _ in rows])
    ax.invert_yaxis()
    ax.set_xlim(0, 1.25 * ax.get_xlim()[1])
    ax.set_xlabel("seconds, whole command (time.txt); parts from results.json wall_s")
    ax.set_title("Before (a791f3f) and after, one after the other on one machine")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(os.path.join(HERE, "whole.png"), dpi=120)


if __name__ == "__main__":
    learning()
    wall()
    whole()
