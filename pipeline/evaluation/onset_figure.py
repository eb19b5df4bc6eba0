"""The onset study's figure: velocity, roll/pitch and the online module's readings over time
around the onset, one column per kept cell (a knee and a hip fault)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.evaluation.onset import METHODS  # noqa: E402
from pipeline.world.robots import LEGS  # noqa: E402

FILE = "onset_timeline.png"
LABELS = {"Ref-Only": "Ref-Only", "once": "Algorithm 2 (once)", "online": "online selection"}
COLORS = {"Ref-Only": "tab:gray", "once": "tab:blue", "online": "tab:red"}


def plot_onset_timeline(rollouts: dict, path: str, title: str) -> None:
    """``rollouts[(task, case, method)] = (data, metrics)`` of one seed."""
    cells = list(dict.fromkeys((task, case) for task, case, _ in rollouts))
    fig, axes = plt.subplots(3, len(cells), figsize=(6.5 * len(cells), 9), squeeze=False,
                             layout="constrained", sharex="col")
    for col, (task, case) in enumerate(cells):
        ax_v, ax_rp, ax_leg = axes[:, col]
        onset = None
        for method in METHODS:
            if (task, case, method) not in rollouts:
                continue
            data, m = rollouts[(task, case, method)]
            t = data["t"]
            heading = data["target_vel"][0] / max(np.linalg.norm(data["target_vel"][0]), 1e-9)
            ax_v.plot(t, data["base_lin_vel"][:, :2] @ heading, color=COLORS[method], lw=1.0,
                      label=LABELS[method] + (" (fell)" if m["fell"] else ""))
            ax_rp.plot(t, data["base_rpy"][:, 0], color=COLORS[method], lw=0.9)
            ax_rp.plot(t, data["base_rpy"][:, 1], color=COLORS[method], lw=0.9, ls="--")
            if m.get("onset_step") is not None:
                onset = m["onset_step"] * (t[1] - t[0])
            if method == "online":
                readings = m["adaptation"]["readings"]
                dt = t[1] - t[0]
                steps = np.array([r["step"] for r in readings]) * dt
                rows = np.array([LEGS.index(r["leg"]) for r in readings])
                gate = np.array([r["gate"] for r in readings], dtype=bool)
                # the still-joint gate's closed readings count for nothing: drawn apart, hollow
                ax_leg.scatter(steps[~gate], rows[~gate], facecolors="none", edgecolors="0.6", s=16,
                               label="reading, gate closed (no joint still)")
                probability = np.array([r["probability"] for r in readings])
                dots = ax_leg.scatter(steps[gate], rows[gate], c=probability[gate], cmap="plasma", vmin=0.25,
                                      vmax=1.0, s=16, label="reading that counts")
                fig.colorbar(dots, ax=ax_leg, label="recognizer probability")
                decided = [LEGS.index(r["decided"]) if r["decided"] else np.nan for r in readings]
                ax_leg.step(steps, decided, where="post", color="black", lw=1.5, label="decision (held)")
        ax_v.axhline(float(np.linalg.norm(data["target_vel"][0])), color="k", lw=0.6, ls=":")
        for ax in (ax_v, ax_rp, ax_leg):
            if onset is not None:
                ax.axvline(onset, color="tab:orange", lw=1.2)
        ax_v.set_title(f"{task} stuck (case {case}), onset at {onset:.2f} s" if onset else f"{task} ({case})")
        ax_v.set_ylabel("forward velocity (m/s)")
        ax_v.legend(fontsize=8, loc="lower left")
        ax_rp.set_ylabel("roll (solid) / pitch (dashed) (rad)")
        ax_leg.set_yticks(range(len(LEGS)), [f"{leg} injured" for leg in LEGS])
        ax_leg.set_ylim(-0.5, len(LEGS) - 0.5)
        ax_leg.set_xlabel("time (s); orange: onset")
        ax_leg.set_title("online module: recognizer readings and the held decision")
        ax_leg.legend(fontsize=8, loc="upper left")
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
