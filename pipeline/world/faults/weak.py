"""A weak motor: it still follows the PD law, but its torque limit is cut to a fraction."""

from __future__ import annotations

from pipeline.world.faults.base import Actuation, FaultError, FaultKind, finite_number, level_range
from pipeline.world.robots import RobotSpec

TRAINING_FRACTIONS = (0.5, (0.4, 0.6), (0.3, 0.6), (0.2, 0.6), (0.1, 0.6))
"""Torque fractions per curriculum level (ours; the paper trains stuck motors only). As Table IV
does for angles: one value first, then ranges that reach further from a healthy motor (at 0.1
a knee holds about 3 N m of the A1's 33.5, too little to carry its share of the body)."""


class Weak(FaultKind):
    name = "weak"
    value_help = "fraction of the torque limit, in (0, 1]"

    def parse_value(self, joint: str, text: str | None) -> float:
        return finite_number(text, "torque fraction", joint, f"{joint}=weak:0.3")

    def check(self, joint: str, value: float, robot: RobotSpec | None) -> None:
        if not 0.0 < value <= 1.0:
            raise FaultError(f"torque fraction {value} for {joint} is out of range; valid: more than 0, "
                             "at most 1 (e.g. weak:0.3)")

    def training_range(self, joint: str, level: int) -> tuple[float, float]:
        return level_range(TRAINING_FRACTIONS, level)

    def apply(self, actuation: Actuation, index: int, value: float) -> None:
        actuation.torque_limit[index] *= value
