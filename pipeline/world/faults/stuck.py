"""A stuck (locked) motor: the joint is held at an angle and ignores its command (the paper's fault)."""

from __future__ import annotations

from pipeline.world.faults.base import Actuation, FaultError, FaultKind, finite_number
from pipeline.world.robots import JOINT_NAMES, RobotSpec


class Stuck(FaultKind):
    name = "stuck"
    value_help = "angle (rad, paper convention)"

    def parse_value(self, joint: str, text: str | None) -> float:
        return finite_number(text, "angle", joint, f"{joint}=stuck:1.8 or {joint}=1.8")

    def check(self, joint: str, value: float, robot: RobotSpec | None) -> None:
        if robot is None:
            return
        i = JOINT_NAMES.index(joint)
        lo, hi = robot.joint_lower[i], robot.joint_upper[i]
        if not lo <= value <= hi:
            raise FaultError(f"angle {value} for {joint} is outside {robot.name}'s limits "
                             f"[{lo:.3f}, {hi:.3f}] rad")

    def apply(self, actuation: Actuation, index: int, value: float) -> None:
        actuation.start_q[index] = value
        actuation.locked[index] = True
        actuation.driven[index] = False

    def spec(self, joint: str, value: float) -> str:
        return f"{joint}={value:g}"
