"""What a fault kind is: how it changes a joint's motor (``Actuation``) and how its value is read."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.world.errors import BadInput
from pipeline.world.robots import RobotSpec


class FaultError(BadInput):
    """A fault description is invalid; the message names the valid choices."""


@dataclass
class Actuation:
    """How each of the 12 motors acts during an episode; the faults set it at reset."""

    start_q: np.ndarray
    """The pose the joints are reset to (paper convention, rad)."""
    driven: np.ndarray
    """Joints whose PD torque is applied."""
    locked: np.ndarray
    """Joints held at ``start_q`` by a stiff position motor; they ignore their command."""
    torque_limit: np.ndarray
    """Per joint, N m."""
    angle_offset: np.ndarray
    """Per joint, what its encoder adds to the true angle (rad, paper convention): the PD law and
    the state read the sum."""

    @classmethod
    def healthy(cls, robot: RobotSpec) -> Actuation:
        n = len(robot.torque_limit)
        return cls(start_q=np.array(robot.standing_pose, dtype=np.float64),
                   driven=np.ones(n, dtype=bool), locked=np.zeros(n, dtype=bool),
                   torque_limit=np.array(robot.torque_limit, dtype=np.float64), angle_offset=np.zeros(n))


NUM_LEVELS = 5
"""Curriculum levels (Table IV): level k during the k-th fifth of training, for every kind."""


def check_level(level: int) -> None:
    if not 0 <= level < NUM_LEVELS:
        raise FaultError(f"curriculum level {level} is invalid; valid choices: 0..{NUM_LEVELS - 1}")


def level_range(per_level, level: int) -> tuple[float, float]:
    """A kind's training range at ``level`` as (low, high), from a table with one entry per level:
    a fixed value (low == high) or a (low, high) pair, as Table IV writes its angles."""
    check_level(level)
    v = per_level[level]
    return (v, v) if isinstance(v, float) else v


class FaultKind:
    """One way a joint's motor fails. A new kind is a subclass in its own file plus a
    ``FAULT_KINDS`` entry; the sim, the env, ``FaultInjection``, the gymnasium env and
    the CLIs read the registry, and training samples its values from ``training_range``."""

    name: str = ""
    value_help: str = ""
    """What the value means, e.g. "angle (rad)"; empty for a kind without a value."""

    def parse_value(self, joint: str, text: str | None) -> float:
        """The kind's value from its text (``None`` when the spec gave none)."""
        if text is not None:
            raise FaultError(f"fault kind {self.name!r} takes no value, got {text!r} for {joint}; "
                             f"valid: {joint}={self.name}")
        return 0.0

    def check(self, joint: str, value: float, robot: RobotSpec | None) -> None:
        """``FaultError`` when ``value`` is not valid for ``joint`` (on ``robot`` when given)."""

    def apply(self, actuation: Actuation, index: int, value: float) -> None:
        raise NotImplementedError

    def training_range(self, joint: str, level: int) -> tuple[float, float] | None:
        """The (low, high) of this kind's value for ``joint`` at curriculum ``level`` (low ==
        high: a fixed value); None: the kind cannot be trained on. A kind without a value
        trains as it is."""
        return None if self.value_help else (0.0, 0.0)

    def training_value(self, joint: str, level: int, rng: np.random.Generator) -> float:
        """A training episode's value: uniform over ``training_range`` (no draw when fixed)."""
        check_level(level)
        bounds = self.training_range(joint, level)
        if bounds is None:
            raise FaultError(f"fault kind {self.name!r} declares no training range; valid: a kind "
                             "whose training_range gives one")
        lo, hi = bounds
        return float(lo if lo == hi else rng.uniform(lo, hi))

    def spec(self, joint: str, value: float) -> str:
        """The text that ``parse_faults`` reads back into this fault."""
        return f"{joint}={self.name}" if not self.value_help else f"{joint}={self.name}:{value:g}"


def finite_number(text: str | None, what: str, joint: str, example: str) -> float:
    if text is None:
        raise FaultError(f"{what} for {joint} is missing; valid: e.g. {example}")
    try:
        value = float(text)  # "" (JOINT=) is not a number either
    except ValueError:
        raise FaultError(f"{what} {text!r} for {joint} is not a number") from None
    if not math.isfinite(value):
        raise FaultError(f"{what} {text!r} for {joint} is not a finite number")
    return value
