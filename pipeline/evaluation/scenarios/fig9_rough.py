"""Fig. 9: rough terrain. Ref+MetaRL trained on the forward tasks on the rough heightfield
(``--terrain rough``, seed 0 at the preset) against Ref-Only on the same ground: the COM in
3-D for the FL and HL hips and knees at both cases (a, c), and MELV/MERP on all 8 forward
tasks at both cases (b, d), from the run's own evaluation on rough ground."""

from __future__ import annotations

import json
import os

from pipeline.evaluation.evaluate import BASELINE
from pipeline.evaluation.plots import plot_fig3
from pipeline.evaluation.scenarios.common import case_means, read_json, trajectory_figure
from pipeline.evaluation.scenarios.runs import ROUGH
from pipeline.learn.runspec import RunSpec

RUNS = {"meta_sac": ROUGH}
PATH_TASKS = ("FL_hip", "FL_knee", "HL_hip", "HL_knee")


def draw(run_dirs: dict[str, str], out_dir: str) -> dict:
    """Writes ``fig9_com_trajectories.png``, ``fig9_bars.png`` and ``fig9.json``."""
    run_dir = run_dirs["meta_sac"]
    results = read_json(run_dir, "results.json")
    config = read_json(run_dir, "config.json")
    env = RunSpec(config).eval_env_config()
    os.makedirs(out_dir, exist_ok=True)
    ground = f"{env.sim.terrain} ground ({100 * env.sim.rough_amplitude:.0f} cm peak to peak)"
    plot_fig3(results, os.path.join(out_dir, "fig9_bars.png"),
              f"Fig. 9 (b, d): {config['robot']} on {ground}", methods=[BASELINE, results["method"]])
    paths = trajectory_figure(run_dir, PATH_TASKS, list(results["cases"]),
                              os.path.join(out_dir, "fig9_com_trajectories.png"),
                              f"Fig. 9 (a, c): COM on {ground}, {config['robot']}")
    method = results["method"]
    summary = {"run": os.path.basename(run_dir), "method": method, "terrain": env.sim.terrain,
               "rough_amplitude_m": env.sim.rough_amplitude, "cases": results["cases"],
               "means": case_means(results), "summary": results["summary"], "trajectories": paths}
    s = results["summary"]

    def change(split, metric):
        return f"{s[f'{split}/{BASELINE}'][metric]:.3f} -> {s[f'{split}/{method}'][metric]:.3f}"

    summary["headline"] = (f"test MELV {change('test', 'MELV')}, MERP {change('test', 'MERP')}; "
                           f"train MELV {change('train', 'MELV')}")
    with open(os.path.join(out_dir, "fig9.json"), "w") as f:
        json.dump(summary, f, indent=2)
    return summary
