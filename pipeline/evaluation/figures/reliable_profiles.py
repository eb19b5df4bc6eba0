"""The comparison's statistics drawn (rliable): per split, each method's IQM of MELV with its
stratified bootstrap 95 % interval, and its performance profile (the share of runs x cells
whose MELV exceeds tau, with 95 % bands)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipeline.evaluation.methods import method_color, method_order  # noqa: E402

FILE = "reliable_profiles.png"


def draw(comparison, out_dir: str) -> str:
    stats = comparison.result["reliable"]
    splits = list(stats["splits"])
    metric = stats["metric"]
    fig, axes = plt.subplots(len(splits), 2, figsize=(13, 4.6 * len(splits)), squeeze=False,
                             layout="constrained")
    for row, split in zip(axes, splits):
        aggregates, profiles = stats["splits"][split]["aggregates"], stats["splits"][split]["profiles"]
        order = method_order(aggregates)
        for k, method in enumerate(order):
            point, low, high = aggregates[method]["IQM"]
            color = method_color(method, k)
            row[0].errorbar(point, k, xerr=[[point - low], [high - point]], fmt="o", color=color, capsize=4)
            p = profiles[method]
            row[1].plot(stats["taus"], p["share"], color=color, label=method)
            row[1].fill_between(stats["taus"], p["low"], p["high"], color=color, alpha=0.15)
        row[0].set_yticks(range(len(order)), order)
        row[0].invert_yaxis()
        row[0].set_xlabel(f"IQM of {metric} over runs x cells (95 % CI)")
        row[0].set_title(f"({split}) interquartile mean, stratified bootstrap")
        row[0].grid(axis="x", alpha=0.3)
        row[1].set_xlabel(f"{metric} threshold tau")
        row[1].set_ylabel(f"share of runs x cells with {metric} > tau")
        row[1].set_title(f"({split}) performance profile")
        row[1].grid(alpha=0.3)
    axes[0][1].legend(fontsize=7, ncol=2, loc="lower left")
    fig.suptitle(f"{metric} on Fig. 3's cells: every method, {stats['reps']} bootstrap replicates (rliable)")
    path = os.path.join(out_dir, FILE)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return FILE
