"""One episode's arrays and metrics; torch-free.

``pipeline.rollout`` (TorchRL env) and ``pipeline.deploy`` (onnxruntime) both end here,
so their ``rollout.npz`` and ``metrics.json`` have the same keys and meaning.
"""

from __future__ import annotations

import numpy as np

from pipeline.world import keys
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import Fault
from pipeline.world.rewards import episode_metrics
from pipeline.world.robots import LEGS

STEP_ARRAYS = {
    "base_pos": keys.BASE_POS, "base_rpy": keys.BASE_RPY, "base_lin_vel": keys.BASE_LIN_VEL,
    "base_ang_vel": keys.BASE_ANG_VEL, "q": keys.JOINT_POS, "dq": keys.JOINT_VEL,
    "q_cmd": keys.Q_CMD, "foot_contact": keys.FOOT_CONTACT, "reward_terms": keys.REWARD_TERMS,
    "foot_pos": keys.FOOT_POS,
}
"""``rollout.npz`` name -> the state key it records after each control step."""


ONSET_SETTLE_STEPS = 2
"""Control steps after a mid-episode onset that ``stuck_max_error`` leaves out: the position
motor stops a joint that was moving (it holds within 0.02 rad from the second step on)."""


def episode_record(arrays: dict[str, np.ndarray], start_pos: np.ndarray, fault: Fault,
                   config: EnvConfig, onset_step: int | None = None) -> tuple[dict[str, np.ndarray], dict]:
    """``rollout.npz`` arrays and ``metrics.json`` entries of one episode.

    ``onset_step``: the step at which ``fault`` (as it struck) began; before it the robot was
    healthy, so the stuck joints' error counts from ``ONSET_SETTLE_STEPS`` after it.

    ``arrays`` holds, per control step, the ``STEP_ARRAYS`` names plus ``q_ref`` (the RAG's
    command for that step), ``reward``, ``done``, ``terminated`` and ``sim_unstable``.
    """
    steps = len(arrays["reward"])
    dt = config.sim.control_dt
    data = {"t": dt * np.arange(1, steps + 1)}
    data.update({name: np.asarray(arrays[name]) for name in (*STEP_ARRAYS, "q_ref", "reward")})
    data["target_vel"] = np.tile(config.target_vel.astype(np.float32), (steps, 1))
    data["done"] = np.asarray(arrays["done"], dtype=bool)
    data["foot_pos"] = data["foot_pos"].reshape(steps, 4, 3)
    metrics = episode_metrics(data["reward_terms"], config.max_steps)
    stuck = fault.stuck_mask
    held = data["q"][0 if onset_step is None else onset_step + ONSET_SETTLE_STEPS:]
    stuck_err = (np.abs(held[:, stuck] - fault.angle_vector[stuck]).max()
                 if stuck.any() and len(held) else 0.0)
    metrics.update({
        "return": float(data["reward"].sum()),
        "steps": int(steps),
        "nominal_steps": config.max_steps,
        "fell": bool(arrays["terminated"][-1]),
        "sim_unstable": bool(np.any(arrays["sim_unstable"])),
        "distance": [float(v) for v in data["base_pos"][-1, :2] - start_pos[:2]],
        "max_abs_roll": float(np.abs(data["base_rpy"][:, 0]).max()),
        "max_abs_pitch": float(np.abs(data["base_rpy"][:, 1]).max()),
        "contact_correlation": contact_correlation(data["foot_contact"]),
        "stuck_max_error": float(stuck_err),
        "foot_clearance": swing_clearance(data["foot_pos"][..., 2], data["foot_contact"]),
    })
    if config.onset_seconds is not None or config.onset_range is not None:
        data["onset_step"] = np.array(-1 if onset_step is None else onset_step)
        seconds = config.onset_seconds if config.onset_range is None else (
            None if onset_step is None else onset_step * dt)  # a drawn onset: when it struck
        metrics.update({"onset_seconds": seconds, "onset_step": onset_step,
                        "struck": fault.specs() if onset_step is not None else []})
        if onset_step is not None:
            metrics["after_onset"] = after_onset(data["reward_terms"], onset_step, config.max_steps,
                                                 int(round(AFTER_ONSET_SECONDS / dt)), metrics["fell"])
    return data, metrics


AFTER_ONSET_SECONDS = 5.0
"""The window after a mid-episode onset that ``after_onset`` scores apart (the issue's 5 s)."""


def after_onset(terms: np.ndarray, onset_step: int, nominal_steps: int, window: int, fell: bool) -> dict:
    """MELV / MERP over the ``window`` steps from the onset, over the rest of the nominal episode
    and over both (``after``; missing steps count 0, as in ``episode_metrics``), and whether the
    robot fell within the window. A window cut by the episode's nominal end counts only the steps it has."""
    terms = np.asarray(terms).reshape(-1, 6)
    first_end = min(onset_step + window, nominal_steps)
    out = {"window_seconds": AFTER_ONSET_SECONDS, "fell_in_window": bool(fell and len(terms) <= first_end)}
    for name, lo, hi in (("window", onset_step, first_end), ("rest", first_end, nominal_steps),
                         ("after", onset_step, nominal_steps)):
        part = terms[lo:hi]
        span = max(hi - lo, 1)
        out[f"MELV_{name}"] = float(part[:, 0].sum() / span) if hi > lo else None
        out[f"MERP_{name}"] = float(part[:, 1].sum() / span) if hi > lo else None
    return out


def swing_clearance(foot_z: np.ndarray, contact: np.ndarray, min_steps: int = 3) -> dict:
    """Each foot's mean clearance per swing (m): the peak height of a swing (a run of steps
    without contact between two touchdowns) above the height where that foot last stood.

    Relative to the last stance, so it needs neither the foot's radius nor a flat ground. A
    swing shorter than ``min_steps`` control steps is contact chatter, not a step (on the
    A1 those lasted 1-2 steps and rose under 7 mm; its steps lasted 5-17), and a swing still
    open when the episode ends is left out. ``mean`` is over all swings of all
    feet; a foot that never lifted off has no entry and 0 swings."""
    per_foot, peaks_all = {}, []
    for i, leg in enumerate(LEGS):
        on = contact[:, i] > 0.5
        peaks, stance_z, peak, length = [], None, None, 0
        for z, touching in zip(foot_z[:, i], on):
            if touching:
                if peak is not None and stance_z is not None and length >= min_steps:
                    peaks.append(peak - stance_z)
                stance_z, peak, length = float(z), None, 0
            else:
                peak = float(z) if peak is None else max(peak, float(z))
                length += 1
        if peaks:
            per_foot[leg] = float(np.mean(peaks))
        peaks_all += peaks
    return {"mean": float(np.mean(peaks_all)) if peaks_all else 0.0, "swings": len(peaks_all), **per_foot}


def contact_correlation(contact: np.ndarray) -> dict[str, float]:
    """Pearson correlation of foot contacts: trot pairs near +1, the others near -1."""
    def corr(a: int, b: int) -> float:
        x, y = contact[:, a], contact[:, b]
        if x.std() == 0 or y.std() == 0:
            return 0.0
        return float(np.corrcoef(x, y)[0, 1])

    return {"FL_HR": corr(0, 3), "FR_HL": corr(1, 2), "FL_FR": corr(0, 1)}
