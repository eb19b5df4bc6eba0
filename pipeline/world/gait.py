"""Closed-loop reference action generator (RAG), section III-D, in plain numpy.

Shared by the TorchRL transform, the gymnasium env, the bare benchmark and the
deploy path, so it must stay free of torch. Decisions where the printed text is
ambiguous (see docs/reproduction.md):

* Eq. (13) is read as a wrap of each leg's clock into [0, T_stride]: a leg at
  tau < T_st is in stance with S = 1 + tau / T_st (S in [1, 2]); otherwise it
  swings with S = (tau - T_st) / T_sw (S in [0, 1]). Eq. (15) uses S - 1.
* A touch-down (eq. 9) counts only while the reference leg is in the second half
  of its swing, so contact flicker in stance cannot restart the clock; when the
  clock runs out (eq. 10 clips at T_stride) all legs wait at touch-down.
* T_st = 2 L_span / v_d is kept by fixing T_st = T_sw (duty 0.5, two feet down at
  any speed) and deriving L_span = v_d T_st / 2, capped at ``max_span``.
* Eq. (15)'s stance height uses the along-track coordinate L_span (1 - 2 (S - 1));
  the printed p_x + p_y equals it only at rho = 0.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from math import comb

import numpy as np

from pipeline.world.robots import LEG_SIDE, LEGS, RobotSpec

_SIDES = tuple(float(v) for v in LEG_SIDE)

# Eq. (12a)/(12b): phase offsets of (FL, FR, HL, HR) relative to the reference leg.
TROT_OFFSETS = {
    "FL": np.array([0.0, 0.5, 0.5, 0.0]),
    "HR": np.array([0.0, 0.5, 0.5, 0.0]),
    "FR": np.array([0.5, 0.0, 0.0, 0.5]),
    "HL": np.array([0.5, 0.0, 0.0, 0.5]),
}


@dataclass(frozen=True)
class GaitParams:
    """Trot parameters; lengths in m, times in s, angles in rad."""

    swing_time: float = 0.2
    stance_time: float = 0.2
    swing_height: float = 0.07
    stance_depth: float = 0.01
    """sigma of eq. (15): how far the stance foot presses below nominal mid-stance (m)."""
    max_span: float = 0.12
    bezier_xy: tuple[float, ...] = (-1.0, -1.0, 1.0, 1.0)
    """Swing control points along the track, in units of L_span (eq. 14)."""
    bezier_z: tuple[float, ...] = (0.0, 4.0 / 3.0, 4.0 / 3.0, 0.0)
    """Swing control points in height, in units of ``swing_height`` (peak = 1)."""
    touchdown_window: float = 0.5
    """A touch-down counts once the reference leg's swing phase S passes this."""
    lookahead: float = 0.02
    """The command targets the trajectory this far ahead (s): one 50 Hz step, so the
    PD's lag over the step does not shorten the stride (measured: +10-50% distance)."""

    @property
    def stride_time(self) -> float:
        return self.swing_time + self.stance_time


def half_span(speed: float, params: GaitParams) -> float:
    """L_span from T_st = 2 L_span / v_d, capped at ``params.max_span``."""
    span = min(max(abs(speed) * params.stance_time / 2.0, 0.0), params.max_span)
    return -span if speed < 0 else span


def elapsed_time(t: float, t_touchdown: float, stride_time: float) -> float:
    """Eq. (10): time since the reference leg's touch-down, clipped to [0, T_stride]."""
    return min(max(float(t - t_touchdown), 0.0), stride_time)  # np.clip costs ~5 us on a scalar


def leg_clocks(elapsed: float, ref_leg: str, params: GaitParams) -> np.ndarray:
    """Eq. (11): each leg's clock, wrapped into [0, T_stride]."""
    tau = elapsed - TROT_OFFSETS[ref_leg] * params.stride_time
    return np.where(tau < 0.0, tau + params.stride_time, tau)


def leg_phase(tau: np.ndarray, params: GaitParams) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (13): normalised phase S per leg and a stance mask (S in [1, 2] in stance)."""
    stance = tau < params.stance_time
    s = np.where(
        stance,
        1.0 + tau / params.stance_time,
        (tau - params.stance_time) / params.swing_time,
    )
    return s, stance


@functools.cache
def _bernstein(n: int) -> tuple[np.ndarray, np.ndarray]:
    k = np.arange(n + 1)
    return k, np.array([comb(n, i) for i in k], dtype=np.float64)


def bezier(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Sum_k c_k B_k^n(s) with Bernstein polynomials of degree n = len(points) - 1.

    ``points`` may be (n + 1,) or (n + 1, m) for m curves evaluated at once.
    """
    points = np.asarray(points, dtype=np.float64)
    k, binom = _bernstein(len(points) - 1)
    s = np.asarray(s, dtype=np.float64)[..., None]
    return (binom * s**k * (1.0 - s) ** k[::-1]) @ points


@functools.cache
def _swing_coefficients(params: GaitParams) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Bernstein-weighted swing control points: along-track (x L_span) and height (m)."""
    _, binom = _bernstein(len(params.bezier_xy) - 1)
    return (tuple(float(b * c) for b, c in zip(binom, params.bezier_xy)),
            tuple(float(b * c * params.swing_height) for b, c in zip(binom, params.bezier_z)))


def foot_offsets(s: np.ndarray, stance: np.ndarray, span: float, heading: float,
                 params: GaitParams) -> np.ndarray:
    """Eqs. (14)-(15): (legs, 3) foot offsets from each leg's nominal stance point."""
    # A loop in Python floats, not numpy: on four legs numpy's per-call overhead made this
    # and the IK most of the 50 Hz control step (0.06 ms of 0.12 ms with the paper's actor).
    xy, zc = _swing_coefficients(params)
    n = len(xy) - 1
    cos_h, sin_h = math.cos(heading), math.sin(heading)
    omega = math.pi / (2.0 * abs(span)) if span != 0 else math.pi / 2.0
    rows = []
    for si, st in zip(np.asarray(s, dtype=np.float64).tolist(), np.asarray(stance).tolist()):
        if st:
            track = span * (1.0 - 2.0 * (min(max(si, 1.0), 2.0) - 1.0))
            z = -params.stance_depth * math.cos(omega * track)
        else:
            u = min(max(si, 0.0), 1.0)
            basis = [u**k * (1.0 - u) ** (n - k) for k in range(n + 1)]
            track = span * sum(c * b for c, b in zip(xy, basis))
            z = sum(c * b for c, b in zip(zc, basis))
        rows.append((track * cos_h, track * sin_h, z))
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def forward_kinematics(q: np.ndarray, robot: RobotSpec) -> np.ndarray:
    """(4, 3) foot positions in each abduction-joint frame for paper-convention q (12,)."""
    q = np.asarray(q, dtype=np.float64).reshape(4, 3)
    ab, hip, knee = q[:, 0], q[:, 1], q[:, 2]
    l1, l2 = robot.thigh_length, robot.shank_length
    x = l1 * np.sin(hip) + l2 * np.sin(hip + knee)
    zs = -l1 * np.cos(hip) - l2 * np.cos(hip + knee)
    ys = LEG_SIDE * robot.ab_offset
    # Paper convention: the abduction axis is -x, so a positive ab angle rotates by -ab.
    y = ys * np.cos(ab) + zs * np.sin(ab)
    z = -ys * np.sin(ab) + zs * np.cos(ab)
    return np.stack([x, y, z], axis=-1)


def inverse_kinematics(p: np.ndarray, robot: RobotSpec) -> np.ndarray:
    """Eq. (16): joint angles (12,) placing each foot at p (4, 3) in its abduction frame.

    A general 2-link leg with abduction offset; unreachable points are clamped to
    the workspace boundary rather than producing NaN.
    """
    l1, l2 = robot.thigh_length, robot.shank_length
    out = []
    for (x, y, z), side in zip(np.asarray(p, dtype=np.float64).reshape(4, 3).tolist(), _SIDES):
        d = side * robot.ab_offset  # per leg in Python floats: 3x faster than numpy on 4 legs
        zs = -math.sqrt(max(y * y + z * z - d * d, 1e-12))
        ab = (math.atan2(zs, d) - math.atan2(z, y) + math.pi) % (2.0 * math.pi) - math.pi
        cos_knee = min(max((x * x + zs * zs - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -1.0), 1.0)
        knee = math.acos(cos_knee)
        hip = math.atan2(x, -zs) - math.atan2(l2 * math.sin(knee), l1 + l2 * math.cos(knee))
        out += (ab, hip, knee)
    return np.array(out)


class ReferenceGait:
    """Stateful RAG: clock, touch-down detection and the reference joint command.

    ``update`` advances the clock by one control step with the new foot contacts;
    ``command`` returns the reference joint angles (12, paper convention) now.
    """

    def __init__(self, robot: RobotSpec, params: GaitParams | None = None, *,
                 control_dt: float = 0.02, speed: float = 0.5, heading: float = 0.0,
                 ref_leg: str = "FL"):
        self.robot = robot
        self.params = params or GaitParams()
        self.control_dt = control_dt
        self.speed = speed
        self.heading = heading
        self.set_reference_leg(ref_leg)
        self.nominal = forward_kinematics(robot.standing_pose, robot)
        self.reset()

    def set_reference_leg(self, leg: str) -> None:
        """Switch the reference leg without a jump in any leg's phase.

        The new leg's clock becomes the elapsed time, so every leg keeps its phase
        (the trot pairs share offsets); only later touch-downs differ.
        """
        if leg not in LEGS:
            raise ValueError(f"unknown reference leg {leg!r}; valid choices: {', '.join(LEGS)}")
        if hasattr(self, "t") and leg != self.ref_leg:
            elapsed = elapsed_time(self.t, self.t_touchdown, self.params.stride_time)
            tau = leg_clocks(elapsed, self.ref_leg, self.params)[LEGS.index(leg)]
            self.t_touchdown = self.t - tau
        self.ref_leg = leg
        self.ref_index = LEGS.index(leg)

    def reset(self) -> None:
        self.t = 0.0
        self.t_touchdown = 0.0

    def phase(self) -> tuple[np.ndarray, np.ndarray]:
        elapsed = elapsed_time(self.t + self.params.lookahead, self.t_touchdown,
                               self.params.stride_time)
        return leg_phase(leg_clocks(elapsed, self.ref_leg, self.params), self.params)

    def update(self, foot_contact: np.ndarray) -> None:
        """Advance one control step; register a touch-down of the reference leg (eq. 9)."""
        self.t += self.control_dt
        s, stance = self.phase()
        i = self.ref_index
        if foot_contact[i] > 0.5 and not stance[i] and s[i] >= self.params.touchdown_window:
            self.t_touchdown = self.t

    def foot_targets(self) -> np.ndarray:
        s, stance = self.phase()
        span = half_span(self.speed, self.params)
        return self.nominal + foot_offsets(s, stance, span, self.heading, self.params)

    def command(self) -> np.ndarray:
        return inverse_kinematics(self.foot_targets(), self.robot)
