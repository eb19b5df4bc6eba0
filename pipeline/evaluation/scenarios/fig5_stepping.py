"""Fig. 5: feet that step (Ref+MetaRL) against feet that shuffle (NoRef+MetaRL), knee stuck.

Each method's seed-0 quick-preset model walks 4 s on the A1 with FL's knee stuck at Fig. 3's
case-one angle (1.8 rad); the figure draws each foot's forward position against its height
from 1 s (after Algorithm 2's adaptation) to 3 s, and the JSON gives each method's mean foot
clearance per swing (``pipeline.world.episode.swing_clearance``) beside its MELV and MERP.
"""

from __future__ import annotations

import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipeline.evaluation.policy_rollout import run_checkpoint  # noqa: E402
from pipeline.evaluation.scenarios.runs import FigureRun  # noqa: E402
from pipeline.world.env_config import EnvConfig  # noqa: E402
from pipeline.world.faults import parse_stuck  # noqa: E402
from pipeline.world.robots import LEGS, make_robot  # noqa: E402

RUNS = {"noref_meta_sac": FigureRun("noref_meta_sac"), "meta_sac": FigureRun("meta_sac")}
STUCK = "FL_knee=1.8"
SECONDS, WINDOW = 4.0, (1.0, 3.0)


def draw(run_dirs: dict[str, str], out_dir: str) -> dict:
    """``run_dirs``: key of ``RUNS`` -> its run folder (with ``checkpoints/last.pt``). Writes
    ``fig5_foot_trajectories.png`` and ``fig5.json``; returns the JSON's content (with a
    one-line ``headline``)."""
    fault = parse_stuck([STUCK])
    summary = {"stuck": STUCK, "seconds": SECONDS, "window_s": list(WINDOW), "methods": {}}
    fig, axes = plt.subplots(len(RUNS), 1, figsize=(9, 3.2 * len(RUNS)), sharex=True, sharey=True)
    for ax, recipe in zip(axes, RUNS):
        with open(os.path.join(run_dirs[recipe], "config.json")) as f:
            robot = make_robot(json.load(f)["robot"])
        data, metrics, label, _ = run_checkpoint(os.path.join(run_dirs[recipe], "checkpoints", "last.pt"),
                                                 robot, fault, EnvConfig(episode_seconds=SECONDS))
        shown = (data["t"] >= WINDOW[0]) & (data["t"] <= WINDOW[1])
        if not shown.any():  # fell before the window opened: draw the whole (short) episode
            shown = data["t"] <= WINDOW[1]
        x0 = data["base_pos"][shown][0, 0]
        for i, leg in enumerate(LEGS):
            ax.plot(data["foot_pos"][shown, i, 0] - x0, data["foot_pos"][shown, i, 2], label=leg, lw=1.2)
        clearance = metrics["foot_clearance"]
        fell = f", fell after {data['t'][-1]:.2f} s" if metrics["fell"] else ""
        ax.set_title(f"{label}: mean clearance {100 * clearance['mean']:.1f} cm per swing "
                     f"({clearance['swings']} swings), MELV {metrics['MELV']:.3f}{fell}")
        ax.set_ylabel("foot height (m)")
        ax.grid(alpha=0.3)
        summary["methods"][label] = {"recipe": recipe, "run": os.path.basename(run_dirs[recipe]),
                                     "MELV": metrics["MELV"],
                                     "MERP": metrics["MERP"], "fell": metrics["fell"],
                                     "seconds_walked": float(data["t"][-1]), "foot_clearance": clearance}
    summary["headline"] = "; ".join(f"{k} mean clearance {100 * v['foot_clearance']['mean']:.1f} cm per swing"
                                    for k, v in summary["methods"].items())
    axes[0].legend(ncol=4, fontsize=8)
    axes[-1].set_xlabel(f"foot forward position from the base at t = {WINDOW[0]:.0f} s (m)")
    fig.suptitle(f"Fig. 5: foot trajectories with {STUCK} (rad), A1, {WINDOW[0]:.0f}-{WINDOW[1]:.0f} s")
    fig.tight_layout()
    os.makedirs(out_dir, exist_ok=True)
    fig.savefig(os.path.join(out_dir, "fig5_foot_trajectories.png"), dpi=120)
    plt.close(fig)
    with open(os.path.join(out_dir, "fig5.json"), "w") as f:
        json.dump(summary, f, indent=2)
    return summary
