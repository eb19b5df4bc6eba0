"""Fig. 6: MELV and MERP per stuck joint, one box per method over training seeds and both cases."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipeline.evaluation.evaluate import fig3_records  # noqa: E402
from pipeline.evaluation.methods import LEGEND_COLUMNS, method_color, method_order  # noqa: E402

FILE = "fig6_boxes.png"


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
                    patch.set_facecolor(method_color(method, k))
                    patch.set_alpha(0.6)
                ax.plot([], [], color=method_color(method, k), lw=6, alpha=0.6, label=method)
        n_train = len(next(iter(splits.values())))
        ax.axvline(n_train - 0.5, color="grey", lw=0.8, ls="--")
        ax.set_xticks(range(len(tasks)), tasks, rotation=30)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel(f"{metric} (0..1)")
        ax.set_xlabel("stuck joint (left of dashed line: train tasks; right: test tasks)")
        ax.set_title(f"{metric} per stuck joint over training seeds and both cases")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center",
               ncol=min(len(methods), LEGEND_COLUMNS),
               fontsize=9)  # below the panels: inside, it hid boxes
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw(comparison, out_dir: str) -> str:
    plot_boxes(fig3_records(comparison.result), comparison.result["splits"], os.path.join(out_dir, FILE))
    return FILE
