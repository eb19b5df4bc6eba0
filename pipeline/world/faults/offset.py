"""A joint encoder offset: the motor works, but the angle it reports is off by a constant.

The reported angle is the true one plus the offset, in the state every reader sees and in the
PD law, which therefore holds the joint at its command minus the offset. A single state cannot
tell it: the reported angles look like a healthy gait's; only how the body moves against them
over time shows it (a hidden fault for the experiments of issue 58).
"""

from __future__ import annotations

from pipeline.world.faults.base import Actuation, FaultError, FaultKind, finite_number, level_range
from pipeline.world.robots import RobotSpec

MAX_OFFSET = 0.5
"""Largest offset accepted (rad); an encoder that far off is a broken one, not an offset."""
TRAINING_OFFSETS = (0.1, (0.05, 0.15), (-0.15, 0.15), (-0.2, 0.2), (-0.25, 0.25))
"""Offsets per curriculum level (ours): one value first, then ranges that reach both signs and
further from a healthy encoder, as Table IV does for stuck angles."""


class Offset(FaultKind):
    name = "offset"
    value_help = "encoder offset (rad): the reported angle minus the true one"

    def parse_value(self, joint: str, text: str | None) -> float:
        return finite_number(text, "encoder offset", joint, f"{joint}=offset:0.1")

    def check(self, joint: str, value: float, robot: RobotSpec | None) -> None:
        if abs(value) > MAX_OFFSET:
            raise FaultError(f"encoder offset {value} for {joint} is out of range; valid: -{MAX_OFFSET} to "
                             f"{MAX_OFFSET} rad (e.g. offset:0.1)")

    def training_range(self, joint: str, level: int) -> tuple[float, float]:
        return level_range(TRAINING_OFFSETS, level)

    def apply(self, actuation: Actuation, index: int, value: float) -> None:
        actuation.angle_offset[index] += value
