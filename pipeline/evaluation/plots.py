"""PNG plots a reader understands without the code (labelled axes, units, legends)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.evaluation.methods import LEGEND_COLUMNS, method_color  # noqa: E402
from pipeline.world.robots import LEGS  # noqa: E402


def plot_rollout(data: dict[str, np.ndarray], title: str, path: str) -> None:
    """Base trajectory, roll/pitch and a gait diagram of one rollout."""
    t = data["t"]
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), constrained_layout=True)
    ax = axes[0]
    ax.plot(data["base_pos"][:, 0], data["base_pos"][:, 1], label="base")
    target = np.cumsum(data["target_vel"], axis=0) * (t[1] - t[0] if len(t) > 1 else 0.02)
    start = data["base_pos"][0, :2]
    ax.plot(start[0] + target[:, 0], start[1] + target[:, 1], "--", label="target motion")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Base trajectory (top view)")
    ax.axis("equal")
    ax.legend()
    ax = axes[1]
    ax.plot(t, data["base_rpy"][:, 0], label="roll")
    ax.plot(t, data["base_rpy"][:, 1], label="pitch")
    ax.axhline(0.3, color="grey", lw=0.5, ls=":")
    ax.axhline(-0.3, color="grey", lw=0.5, ls=":")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angle (rad)")
    ax.set_title("Base roll and pitch (dotted: +-0.3 rad)")
    ax.legend()
    ax = axes[2]
    dt = t[1] - t[0] if len(t) > 1 else 0.02
    for i in range(len(LEGS)):
        down = data["foot_contact"][:, i] > 0.5
        ax.broken_barh(_runs(t, down, dt), (len(LEGS) - 1 - i - 0.4, 0.8), color=f"C{i}")
    ax.set_yticks(range(len(LEGS)), labels=list(reversed(LEGS)))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("foot")
    ax.set_title("Gait diagram (bars: foot on the ground)")
    ax.set_xlim(t[0] - dt, t[-1])
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _runs(t: np.ndarray, on: np.ndarray, dt: float) -> list[tuple[float, float]]:
    """(start, width) of each run of True in ``on``, in seconds."""
    runs, start = [], None
    for k, value in enumerate(on):
        if value and start is None:
            start = k
        if not value and start is not None:
            runs.append((t[start] - dt, (k - start) * dt))
            start = None
    if start is not None:
        runs.append((t[start] - dt, (len(on) - start) * dt))
    return runs


def case_text(values: dict) -> str:
    """A case's values for a title: ``ab 0.0, hip -0.9, knee 1.8 rad`` (stuck angles by joint type),
    or per kind its distinct values (``weak 0.25, free, offset 0.2``) for a case of several kinds."""
    if not any(isinstance(v, dict) for v in values.values()):
        return ", ".join(f"{k} {v}" for k, v in values.items()) + " rad"
    parts = []
    for kind, table in values.items():
        distinct = sorted({float(v) for v in table.values()})
        parts.append(kind if distinct == [0.0] else f"{kind} {'/'.join(f'{v:g}' for v in distinct)}")
    return ", ".join(parts)


def plot_fig3(results: dict, path: str, title: str, methods: list[str] | None = None) -> None:
    """Fig. 3 style: MELV and MERP per stuck joint (train tasks, then test), one bar per method.

    Error bars: ``METRIC_min``/``METRIC_max`` when records have them (over training
    seeds, ``pipeline.compare``), else +-``METRIC_std`` (over evaluation seeds)."""
    records = results["records"]
    cases = list(results["cases"])
    tasks = [t for split in results["splits"].values() for t in split]
    # An experiment with its own cases per split (``split_cases``): each case's panel holds the
    # tasks of the split it belongs to, which may repeat another split's tasks at other values.
    owner = {c: s for s, owned in results.get("split_cases", {}).items() for c in owned}
    methods = methods or list(dict.fromkeys(r["method"] for r in records))
    fig, axes = plt.subplots(2, len(cases), figsize=(6 * len(cases), 7.5), layout="constrained",
                             squeeze=False)
    width = 0.8 / max(len(methods), 1)
    for col, case in enumerate(cases):
        panel_tasks = list(results["splits"][owner[case]]) if case in owner else tasks
        x = np.arange(len(panel_tasks))
        for row, metric in enumerate(("MELV", "MERP")):
            ax = axes[row, col]
            for k, method in enumerate(methods):
                vals, lo, hi = [], [], []
                for task in panel_tasks:
                    rec = next((r for r in records if r["task"] == task and r["case"] == case
                                and r["method"] == method), None)
                    v = rec[metric] if rec else np.nan
                    vals.append(v)
                    if rec and f"{metric}_min" in rec:
                        lo.append(v - rec[f"{metric}_min"])
                        hi.append(rec[f"{metric}_max"] - v)
                    else:
                        lo.append(rec[f"{metric}_std"] if rec else 0.0)
                        hi.append(lo[-1])
                ax.bar(x + (k - (len(methods) - 1) / 2) * width, vals, width, yerr=[lo, hi], capsize=2,
                       label=method, color=method_color(method, k))
            n_train = len(next(iter(results["splits"].values())))
            if len(results["splits"]) > 1 and case not in owner:
                ax.axvline(n_train - 0.5, color="grey", lw=0.8, ls="--")
            ax.set_xticks(x, panel_tasks, rotation=30)
            ax.set_ylim(0, 1.05)
            ax.set_ylabel(f"{metric} (mean of r{1 if metric == 'MELV' else 2}, 0..1)")
            ax.set_title(f"Case {case} ({case_text(results['cases'][case])}): {metric}")
            ax.set_xlabel(f"task ({owner[case]} split)" if case in owner else
                          "stuck joint (left of dashed line: train tasks; right: test tasks)"
                          if len(results["splits"]) > 1 else "stuck joint (every task trained on)")
    # One legend below the panels: inside, it hid the bars of some tasks.
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center",
               ncol=min(len(methods), LEGEND_COLUMNS),
               fontsize=9)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_confusion(recognizer: dict, path: str) -> None:
    """Fig. 10(b) style confusion matrix of the selection module."""
    m = np.array(recognizer["confusion"])
    legs = recognizer["legs"]
    fig, ax = plt.subplots(figsize=(4.5, 4), constrained_layout=True)
    ax.imshow(m, cmap="Blues")
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            ax.text(j, i, str(m[i, j]), ha="center", va="center")
    ax.set_xticks(range(len(legs)), legs)
    ax.set_yticks(range(len(legs)), legs)
    ax.set_xlabel("predicted injured leg")
    ax.set_ylabel("true injured leg")
    acc = recognizer.get("accuracy")
    ax.set_title(f"Recognizer (accuracy {acc:.2f})" if acc is not None else "Recognizer")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_learning_curves(history: dict, task_names: list[str], path: str, title: str) -> None:
    """Fig. 4 style: reward per step and MELV per task over training frames."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    for i, name in enumerate(task_names):
        for ax, key in zip(axes, ("reward_per_step", "MELV")):
            series = history.get(f"task/{name}/{key}", [])
            if series:
                steps, values = (np.asarray(v) for v in zip(*series))
                ax.plot(steps, values, color=f"C{i}", alpha=0.2, lw=0.8)
                ax.plot(steps, moving_average(values, 15), color=f"C{i}", label=f"{name} (15-round mean)")
    axes[0].set_ylabel("reward per control step (Table I weights)")
    axes[1].set_ylabel("MELV per step (mean r1, 0..1)")
    for ax in axes:
        ax.set_xlabel("environment steps (all robots)")
        ax.legend(fontsize=8)
    axes[0].set_title("Training reward per task (stochastic policy)")
    axes[1].set_title("Velocity tracking per task during training")
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` points (shorter at the start)."""
    cumsum = np.cumsum(np.insert(values, 0, 0.0))
    idx = np.arange(1, len(values) + 1)
    lo = np.maximum(idx - window, 0)
    return (cumsum[idx] - cumsum[lo]) / (idx - lo)
