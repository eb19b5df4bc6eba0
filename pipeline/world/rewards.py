"""Table I reward terms and the MELV / MERP metrics, as plain numpy.

Where the table is ambiguous (docs/reproduction.md):
* r1: exp(-5 * ||v_hat - v||^2) on the world-frame planar velocity (squared norm,
  the form legged_gym uses); the desired yaw is the start heading (0).
* r3: per foot, the foot's world velocity along the target direction, capped at
  the target speed, averaged over the 4 feet.
* r4: absolute mechanical power |tau * qdot| integrated over the control step (J).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

WEIGHTS = np.array([1.0, 0.5, 0.2, -0.1, -0.1, -0.1])


@dataclass(frozen=True)
class RewardParams:
    yaw_weight: float = 1.0
    """w1 (and w3): yaw error scale in k1, k3."""
    posture_weight: float = 2.0
    """w2: roll/pitch scale in r2; 0.3 rad of tilt gives r2 = 0.65."""
    feet_yaw_weight: float = 1.0


def yaw_error(target_yaw: float, yaw: float) -> float:
    return float((target_yaw - yaw + np.pi) % (2 * np.pi) - np.pi)


def reward_terms(*, target_vel: np.ndarray, base_vel_xy: np.ndarray, rpy: np.ndarray,
                 target_yaw: float, feet_vel_xy: np.ndarray, energy: float,
                 body_contacts: int, feet_contact: np.ndarray,
                 params: RewardParams = RewardParams()) -> np.ndarray:
    """The six unweighted terms r1..r6 of Table I for one control step."""
    e_yaw = yaw_error(target_yaw, rpy[2])
    k1 = 1.0 - np.tanh((params.yaw_weight * e_yaw) ** 2)
    r1 = k1 * np.exp(-5.0 * np.sum((target_vel - base_vel_xy) ** 2))
    r2 = 1.0 - np.tanh((params.posture_weight * np.hypot(rpy[0], rpy[1])) ** 2)
    speed = float(np.linalg.norm(target_vel))
    direction = target_vel / speed if speed > 0 else np.zeros(2)
    k3 = 1.0 - np.tanh((params.feet_yaw_weight * e_yaw) ** 2)
    r3 = k3 * np.sum(np.minimum(speed, feet_vel_xy @ direction)) / 4.0
    r6 = max(float(np.sum(1.0 - feet_contact)) - 2.0, 0.0)
    return np.array([r1, r2, r3, energy, float(body_contacts), r6])


def total_reward(terms: np.ndarray) -> float:
    return float(terms @ WEIGHTS)


def episode_metrics(terms: np.ndarray, nominal_steps: int) -> dict[str, float]:
    """MELV / MERP: episode means of r1 / r2 over the nominal length (missing steps count 0)."""
    terms = np.asarray(terms).reshape(-1, 6)
    return {
        "MELV": float(terms[:, 0].sum() / nominal_steps),
        "MERP": float(terms[:, 1].sum() / nominal_steps),
    }
