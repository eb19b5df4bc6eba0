"""A weak motor: it still follows the PD law, but its torque limit is cut to a fraction."""

from __future__ import annotations

from pipeline.world.faults.base import Actuation, FaultError, FaultKind, finite_number
from pipeline.world.robots import RobotSpec


class Weak(FaultKind):
    name = "weak"
    value_help = "fraction of the torque limit, in (0, 1]"

    def parse_value(self, joint: str, text: str | None) -> float:
        return finite_number(text, "torque fraction", joint, f"{joint}=weak:0.3")

    def check(self, joint: str, value: float, robot: RobotSpec | None) -> None:
        if not 0.0 < value <= 1.0:
            raise FaultError(f"torque fraction {value} for {joint} is out of range; valid: more than 0, "
                             "at most 1 (e.g. weak:0.3)")

    def apply(self, actuation: Actuation, index: int, value: float) -> None:
        actuation.torque_limit[index] *= value
