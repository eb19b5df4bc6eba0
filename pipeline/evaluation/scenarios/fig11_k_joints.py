"""Fig. 11: one to six stuck joints. A model per k (``--experiment stuckK``: 8 drawn
combinations of k distinct joints to train on, 8 held out; ``combo_splits``), each evaluated
against Ref-Only by its own run on the held-out combinations at both of Fig. 3's cases and
three evaluation seeds. MELV and MERP against k (held-out solid, training combinations dashed)."""

from __future__ import annotations

import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipeline.evaluation.evaluate import BASELINE  # noqa: E402
from pipeline.evaluation.methods import method_color  # noqa: E402
from pipeline.evaluation.scenarios.common import read_json  # noqa: E402
from pipeline.evaluation.scenarios.runs import STUCK  # noqa: E402

RUNS = {f"stuck{k}": run for k, run in STUCK.items()}
NEEDS_CHECKPOINT = False
"""``draw`` reads only each run's ``results.json``, so a run whose small files were kept (the
six take 4-6 h here, more than one sitting) counts as finished without its checkpoint."""


def draw(run_dirs: dict[str, str], out_dir: str) -> dict:
    """Writes ``fig11_k_joints.png`` and ``fig11.json``."""
    rows = {}
    for key, run_dir in run_dirs.items():
        results = read_json(run_dir, "results.json")
        k = int(key[len("stuck"):])
        rows[k] = {"run": os.path.basename(run_dir), "method": results["method"],
                   "summary": results["summary"], "splits": results["splits"],
                   "recognizer_accuracy": results["recognizer"]["accuracy"]}
    ks = sorted(rows)
    method = rows[ks[0]]["method"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for ax, metric in zip(axes, ("MELV", "MERP")):
        for name in (BASELINE, method):
            for split, style in (("test", "-o"), ("train", "--")):
                ax.plot(ks, [rows[k]["summary"][f"{split}/{name}"][metric] for k in ks], style,
                        color=method_color(name, 0), alpha=1.0 if split == "test" else 0.5,
                        label=f"{name} ({'held-out' if split == 'test' else 'training'} combinations)")
        ax.set_xticks(ks)
        ax.set_xlabel("stuck joints k")
        ax.set_ylabel(f"{metric} (mean of r{1 if metric == 'MELV' else 2}, 0..1)")
        ax.set_ylim(0, 1.05)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Fig. 11: performance against the number of stuck joints (8 combinations per k and split)")
    os.makedirs(out_dir, exist_ok=True)
    fig.savefig(os.path.join(out_dir, "fig11_k_joints.png"), dpi=120)
    plt.close(fig)
    summary = {"method": method, "rows": {str(k): rows[k] for k in ks}}
    held_out = {k: tuple(rows[k]["summary"][f"test/{name}"]["MELV"] for name in (BASELINE, method))
                for k in ks}
    summary["headline"] = "held-out MELV by k: " + ", ".join(f"{k}: {a:.2f} -> {b:.2f}"
                                                             for k, (a, b) in held_out.items())
    with open(os.path.join(out_dir, "fig11.json"), "w") as f:
        json.dump(summary, f, indent=2)
    return summary
