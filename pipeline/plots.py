"""PNG plots a reader understands without the code (labelled axes, units, legends)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.robots import LEGS  # noqa: E402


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
