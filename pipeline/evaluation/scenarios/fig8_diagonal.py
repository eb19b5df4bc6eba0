"""Fig. 8: diagonal motion. The diagonal model (all 12 joints at heading pi/4, seed 0 at the
preset) against Ref-Only: the COM in 3-D for the FL joints at both cases with the target
line (a, c), and MELV/MERP for all 12 joints at both cases (b, d), from the run's own
evaluation (three evaluation seeds)."""

from __future__ import annotations

import json
import os

from pipeline.evaluation.evaluate import BASELINE
from pipeline.evaluation.plots import plot_fig3
from pipeline.evaluation.scenarios.common import case_means, read_json, trajectory_figure
from pipeline.evaluation.scenarios.runs import DIAGONAL

RUNS = {"meta_sac": DIAGONAL}
PATH_TASKS = ("FL_ab", "FL_hip", "FL_knee")


def draw(run_dirs: dict[str, str], out_dir: str) -> dict:
    """Writes ``fig8_com_trajectories.png``, ``fig8_bars.png`` and ``fig8.json``."""
    run_dir = run_dirs["meta_sac"]
    results = read_json(run_dir, "results.json")
    robot = read_json(run_dir, "config.json")["robot"]
    os.makedirs(out_dir, exist_ok=True)
    plot_fig3(results, os.path.join(out_dir, "fig8_bars.png"),
              f"Fig. 8 (b, d): diagonal motion on {robot}, all 12 joints",
              methods=[BASELINE, results["method"]])
    paths = trajectory_figure(run_dir, PATH_TASKS, list(results["cases"]),
                              os.path.join(out_dir, "fig8_com_trajectories.png"),
                              f"Fig. 8 (a, c): COM with an FL joint stuck, heading pi/4, {robot}")
    means = case_means(results)["train"]
    method = results["method"]
    melv = {(r["task"], r["case"], r["method"]): r["MELV"] for r in results["records"]}
    joints = results["splits"]["train"]
    improved = {case: sum(melv[(t, case, method)] > melv[(t, case, BASELINE)] for t in joints)
                for case in results["cases"]}
    summary = {"run": os.path.basename(run_dir), "method": method, "cases": results["cases"],
               "means_over_12_joints": means, "trajectories": paths, "joints_improved": improved}
    summary["headline"] = "; ".join(
        f"case {c}: MELV {v[BASELINE]['MELV']:.3f} -> {v[method]['MELV']:.3f}, "
        f"MERP {v[BASELINE]['MERP']:.3f} -> {v[method]['MERP']:.3f} "
        f"({summary['joints_improved'][c]}/12 joints better in MELV)"
        for c, v in means.items())
    with open(os.path.join(out_dir, "fig8.json"), "w") as f:
        json.dump(summary, f, indent=2)
    return summary
