"""Fig. 4: training reward over environment steps, mean and min-max over training seeds."""

from __future__ import annotations

import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.evaluation.methods import method_color, method_order  # noqa: E402
from pipeline.evaluation.plots import moving_average  # noqa: E402

FILE = "fig4_learning.png"


def reward_series(run: dict) -> tuple[np.ndarray, np.ndarray] | None:
    path = os.path.join(run["path"], "metrics.csv")
    if not os.path.isfile(path):
        return None
    frames, reward = [], []
    with open(path) as f:
        for row in csv.DictReader(f):
            if row.get("train/reward_per_step"):
                frames.append(float(row["frames"]))
                reward.append(float(row["train/reward_per_step"]))
    return (np.asarray(frames), np.asarray(reward)) if frames else None



def plot_learning(runs: list[dict], path: str) -> None:
    """Fig. 4 style: episode return over training (reward per step x steps per episode)."""
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    methods = method_order(r["method"] for r in runs)
    for i, method in enumerate(methods):
        series = [s for s in (reward_series(r) for r in runs if r["method"] == method) if s is not None]
        if not series:
            continue
        steps = int(round(runs[0]["config"].get("episode_seconds", 10.0) / 0.02))
        grid = np.linspace(0, min(s[0][-1] for s in series), 200)
        curves = np.stack([np.interp(grid, f, moving_average(r, 15)) * steps for f, r in series])
        ax.plot(grid, curves.mean(0), color=method_color(method, i), label=f"{method} ({len(series)} seeds)")
        ax.fill_between(grid, curves.min(0), curves.max(0), color=method_color(method, i), alpha=0.2)
    ax.set_xlabel("environment steps (all robots)")
    ax.set_ylabel("episode return (reward per step x steps per episode)")
    ax.set_title("Training reward: mean over seeds, band min-max (15-round trailing mean)")
    if ax.get_legend_handles_labels()[0]:  # methods without a training-reward history draw nothing
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no run has a training-reward history", ha="center", transform=ax.transAxes)
    fig.savefig(path, dpi=110)
    plt.close(fig)




def draw(comparison, out_dir: str) -> str:
    plot_learning(comparison.runs, os.path.join(out_dir, FILE))
    return FILE
