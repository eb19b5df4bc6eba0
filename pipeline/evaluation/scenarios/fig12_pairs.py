"""Fig. 12: every pair of stuck joints. The k = 2 model of Fig. 11 (trained on 8 drawn pairs)
and Ref-Only on all 66 pairs at case one's angles, the model over three evaluation seeds;
two 12x12 heat maps (MELV, MERP), Ref-Only below the diagonal and Ref+MetaRL above it as
the paper lays them out, the values in the cells, the training pairs outlined."""

from __future__ import annotations

import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from pipeline.evaluation.evaluate import BASELINE, evaluate  # noqa: E402
from pipeline.evaluation.scenarios.common import checkpoint_path  # noqa: E402
from pipeline.evaluation.scenarios.runs import STUCK  # noqa: E402
from pipeline.learn.runspec import agent_from_checkpoint  # noqa: E402
from pipeline.world.faults import pair_tasks, task_joints  # noqa: E402
from pipeline.world.robots import JOINT_NAMES  # noqa: E402

RUNS = {"meta_sac": STUCK[2]}
CASE = "one"


def pair_grid(records, method: str, metric: str) -> np.ndarray:
    """12x12: Ref-Only below the diagonal, ``method`` above it, NaN on it."""
    grid = np.full((len(JOINT_NAMES), len(JOINT_NAMES)), np.nan)
    for r in records:
        i, j = sorted(JOINT_NAMES.index(x) for x in task_joints(r["task"]))
        if r["method"] == method:
            grid[i, j] = r[metric]
        elif r["method"] == BASELINE:
            grid[j, i] = r[metric]
    return grid


def draw(run_dirs: dict[str, str], out_dir: str) -> dict:
    """Writes ``fig12_pairs.png`` and ``fig12.json`` (with every pair's record)."""
    run_dir = run_dirs["meta_sac"]
    agent, robot, spec = agent_from_checkpoint(checkpoint_path(run_dir))
    results = evaluate(agent, robot, splits={"pairs": pair_tasks()}, env_config=spec.eval_env_config(),
                       seeds=tuple(spec.config["eval_seeds"]), cases=(CASE,), **spec.method_kwargs())
    method, records = results["method"], results["records"]
    trained = set(spec.splits()["train"])
    fig, axes = plt.subplots(1, 2, figsize=(17, 7.5), constrained_layout=True)
    for ax, metric in zip(axes, ("MELV", "MERP")):
        grid = pair_grid(records, method, metric)
        image = ax.imshow(grid, cmap="viridis", vmin=0, vmax=1)
        for i in range(len(JOINT_NAMES)):
            for j in range(len(JOINT_NAMES)):
                if not np.isnan(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:.2f}", ha="center", va="center", fontsize=6.5,
                            color="black" if grid[i, j] > 0.6 else "white")
        for task in trained:
            i, j = sorted(JOINT_NAMES.index(x) for x in task_joints(task))
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="red", lw=1.5))
        ax.set_xticks(range(len(JOINT_NAMES)), JOINT_NAMES, rotation=60, fontsize=8)
        ax.set_yticks(range(len(JOINT_NAMES)), JOINT_NAMES, fontsize=8)
        ax.set_xlabel("stuck joint")
        ax.set_ylabel("stuck joint")
        ax.set_title(f"{metric}: {BASELINE} below the diagonal, {method} above (red: training pairs)",
                     fontsize=10)
        fig.colorbar(image, ax=ax, shrink=0.8, label=f"{metric} (0..1)")
    fig.suptitle(f"Fig. 12: every pair of stuck joints at case {CASE} ({spec.config['robot']})")
    os.makedirs(out_dir, exist_ok=True)
    fig.savefig(os.path.join(out_dir, "fig12_pairs.png"), dpi=120)
    plt.close(fig)

    def mean(name, metric, keep):
        vals = [r[metric] for r in records if r["method"] == name and keep(r["task"])]
        return float(np.mean(vals)) if vals else None

    groups = {"all_66": lambda t: True, "training_8": lambda t: t in trained,
              "not_trained_58": lambda t: t not in trained}
    means = {g: {name: {m: mean(name, m, keep) for m in ("MELV", "MERP")} for name in (BASELINE, method)}
             for g, keep in groups.items()}
    melv = {name: {r["task"]: r["MELV"] for r in records if r["method"] == name}
            for name in (BASELINE, method)}
    better = sum(melv[method][t] > melv[BASELINE][t] for t in melv[BASELINE])
    summary = {"run": os.path.basename(run_dir), "method": method, "case": CASE, "seeds": results["seeds"],
               "training_pairs": sorted(trained), "means": means, "pairs_better_in_MELV": better,
               "recognizer_accuracy": results["recognizer"]["accuracy"], "records": records}
    a = means["not_trained_58"]
    summary["headline"] = (f"58 pairs not trained on: MELV {a[BASELINE]['MELV']:.3f} -> "
                           f"{a[method]['MELV']:.3f}, MERP {a[BASELINE]['MERP']:.3f} -> "
                           f"{a[method]['MERP']:.3f}; "
                           f"{better}/66 pairs better in MELV")
    with open(os.path.join(out_dir, "fig12.json"), "w") as f:
        json.dump(summary, f, indent=2)
    return summary
