"""What several scenario figures share: a run's files, its policy's episodes beside
Ref-Only's, and the base (COM) trajectories drawn in 3-D against the target line."""

from __future__ import annotations

import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.evaluation.episodes import run_episodes  # noqa: E402
from pipeline.evaluation.evaluate import BASELINE  # noqa: E402
from pipeline.evaluation.policy_rollout import checkpoint_episodes  # noqa: E402
from pipeline.learn.runspec import agent_from_checkpoint  # noqa: E402
from pipeline.world.env_config import EnvConfig  # noqa: E402
from pipeline.world.faults import case_fault, task_leg  # noqa: E402


def read_json(run_dir: str, name: str) -> dict:
    with open(os.path.join(run_dir, name)) as f:
        return json.load(f)


def checkpoint_path(run_dir: str) -> str:
    return os.path.join(run_dir, "checkpoints", "last.pt")


def policy_episodes(run_dir: str, tasks, case: str, config: EnvConfig | None = None, *, seed: int = 0):
    """(Ref-Only's, the run's policy's) episodes, one per task at Fig. 3's ``case``, each a
    list of (arrays, metrics); the policy adapts as in evaluation (Algorithm 2). ``config``
    defaults to the run's own evaluation env (heading, terrain, command ramp)."""
    agent, robot, spec = agent_from_checkpoint(checkpoint_path(run_dir))
    config = config or spec.eval_env_config()
    faults = [case_fault(t, case) for t in tasks]
    ref = run_episodes(robot, faults, config, seed=seed)
    learned, _ = checkpoint_episodes(agent, spec, robot, faults, config, seed=seed,
                                     true_legs=[task_leg(t) for t in tasks])
    return ref, learned, spec.method, config


def tracking(base_pos: np.ndarray, config: EnvConfig) -> dict:
    """How the base followed the target line from its start: progress along the target
    direction at the end (m, the target's own is ``speed * seconds``), and the mean and
    largest distance across it (m)."""
    d = base_pos[:, :2] - base_pos[0, :2]
    heading = np.array([np.cos(config.heading), np.sin(config.heading)])
    across = d @ np.array([-heading[1], heading[0]])
    return {"along_m": float(d[-1] @ heading), "target_along_m": config.speed * config.episode_seconds,
            "cross_mean_m": float(np.abs(across).mean()), "cross_max_m": float(np.abs(across).max()),
            "seconds": float(len(base_pos) * config.sim.control_dt)}


def draw_com_paths(ax, paths: dict[tuple[str, str], np.ndarray], config: EnvConfig, title: str) -> None:
    """``paths``: (task, method) -> base positions (T, 3), drawn from a common origin with
    the target line (the commanded velocity from the start at the start height)."""
    tasks = list(dict.fromkeys(t for t, _ in paths))
    styles = {BASELINE: ":", "target": "--"}
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    start = next(iter(paths.values()))[0]
    t = np.arange(config.max_steps + 1) * config.sim.control_dt
    ax.plot(t * config.target_vel[0], t * config.target_vel[1], np.full_like(t, start[2]), "--",
            color="black", lw=1.5, label="target")
    for (task, method), pos in paths.items():
        p = pos - np.array([*pos[0, :2], 0.0])
        ax.plot(p[:, 0], p[:, 1], p[:, 2], styles.get(method, "-"),
                color=colours[tasks.index(task) % len(colours)], lw=1.3, label=f"{method}: {task}")
        if len(pos) < config.max_steps:  # fell: mark where
            ax.scatter(p[-1, 0], p[-1, 1], p[-1, 2], marker="x",
                       color=colours[tasks.index(task) % len(colours)])
    # Height from the ground up, as the paper draws it: on an axis of a few cm the trot's
    # bobbing would fill the panel and hide the path.
    ax.set_zlim(0.0, max(0.4, float(max(p[:, 2].max() for p in paths.values()))))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("COM height (m)")
    ax.set_title(title, fontsize=10)


def trajectory_figure(run_dir: str, tasks, cases, path: str, title: str) -> dict:
    """One 3-D panel per case: each task's COM path under Ref-Only (dotted) and the run's
    policy (solid), x marking a fall. Returns tracking figures per case, task and method."""
    fig = plt.figure(figsize=(7 * len(cases), 6))
    out: dict = {}
    for col, case in enumerate(cases):
        ref, learned, method, config = policy_episodes(run_dir, tasks, case)
        paths, rows = {}, {}
        for task, (rd, rm), (ld, lm) in zip(tasks, ref, learned):
            paths[(task, BASELINE)], paths[(task, method)] = rd["base_pos"], ld["base_pos"]
            rows[task] = {name: {**tracking(d["base_pos"], config), "MELV": m["MELV"], "fell": m["fell"]}
                          for name, d, m in ((BASELINE, rd, rm), (method, ld, lm))}
        ax = fig.add_subplot(1, len(cases), col + 1, projection="3d")
        draw_com_paths(ax, paths, config, f"Case {case}: dotted {BASELINE}, solid {method}, x: fell")
        out[case] = rows
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), fontsize=8)
    fig.suptitle(title)
    fig.subplots_adjust(bottom=0.18)
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return out


def case_means(results: dict) -> dict:
    """Mean MELV and MERP per split, case and method over the run's evaluation records."""
    out: dict = {}
    for r in results["records"]:
        cell = out.setdefault(r["split"], {}).setdefault(r["case"], {}).setdefault(r["method"], [])
        cell.append((r["MELV"], r["MERP"]))
    def mean(vals):
        return {"MELV": float(np.mean([v[0] for v in vals])), "MERP": float(np.mean([v[1] for v in vals])),
                "tasks": len(vals)}

    return {s: {c: {m: mean(vals) for m, vals in cs.items()} for c, cs in cases.items()}
            for s, cases in out.items()}
