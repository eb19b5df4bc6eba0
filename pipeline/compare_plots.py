"""Comparison plots over training seeds: Fig. 4 (learning curves) and Fig. 6 (box plots)."""

from __future__ import annotations

import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.plots import _moving_average  # noqa: E402

METHODS = ("Ref-Only", "Ref+MetaRL", "Ref+FullSAC", "Ref+PartSAC", "REDQ", "NoRef+MetaRL", "Foothold+MetaRL")
"""The order of methods in tables and plots (others follow, by name)."""


def method_order(methods) -> list[str]:
    return sorted(set(methods), key=lambda m: (METHODS.index(m) if m in METHODS else len(METHODS), m))


def _reward_series(run: dict) -> tuple[np.ndarray, np.ndarray] | None:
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
        series = [s for s in (_reward_series(r) for r in runs if r["method"] == method) if s is not None]
        if not series:
            continue
        steps = int(round(runs[0]["config"].get("episode_seconds", 10.0) / 0.02))
        grid = np.linspace(0, min(s[0][-1] for s in series), 200)
        curves = np.stack([np.interp(grid, f, _moving_average(r, 15)) * steps for f, r in series])
        ax.plot(grid, curves.mean(0), color=f"C{i}", label=f"{method} ({len(series)} seeds)")
        ax.fill_between(grid, curves.min(0), curves.max(0), color=f"C{i}", alpha=0.2)
    ax.set_xlabel("environment steps (all robots)")
    ax.set_ylabel("episode return (reward per step x steps per episode)")
    ax.set_title("Training reward: mean over seeds, band min-max (15-round trailing mean)")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_boxes(records: list[dict], splits: dict, path: str) -> None:
    """Fig. 6 style: per stuck joint, one box per method over training seeds and both cases."""
    tasks = [t for ts in splits.values() for t in ts]
    methods = method_order(r["method"] for r in records)
    width_in = min(18, max(8, 0.3 * len(tasks) * max(1, len(methods))))
    fig, axes = plt.subplots(2, 1, figsize=(width_in, 8.5), layout="constrained")
    width = 0.8 / max(len(methods), 1)
    for ax, metric in zip(axes, ("MELV", "MERP")):
        for k, method in enumerate(methods):
            data, pos = [], []
            for j, task in enumerate(tasks):
                vals = [v for r in records if r["method"] == method and r["task"] == task
                        for v in r[f"{metric}_values"]]
                if vals:
                    data.append(vals)
                    pos.append(j + (k - (len(methods) - 1) / 2) * width)
            if data:
                box = ax.boxplot(data, positions=pos, widths=width * 0.9, patch_artist=True,
                                 manage_ticks=False)
                for patch in box["boxes"]:
                    patch.set_facecolor(f"C{k}")
                    patch.set_alpha(0.6)
                ax.plot([], [], color=f"C{k}", lw=6, alpha=0.6, label=method)
        n_train = len(next(iter(splits.values())))
        ax.axvline(n_train - 0.5, color="grey", lw=0.8, ls="--")
        ax.set_xticks(range(len(tasks)), tasks, rotation=30)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel(f"{metric} (0..1)")
        ax.set_xlabel("stuck joint (left of dashed line: train tasks; right: test tasks)")
        ax.set_title(f"{metric} per stuck joint over training seeds and both cases")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=len(methods),
               fontsize=9)  # below the panels: inside, it hid boxes
    fig.savefig(path, dpi=110)
    plt.close(fig)
