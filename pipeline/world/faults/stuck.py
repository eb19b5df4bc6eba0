"""A stuck (locked) motor: the joint is held at an angle and ignores its command (the paper's fault)."""

from __future__ import annotations

from pipeline.world.faults.base import Actuation, FaultError, FaultKind, finite_number, level_range
from pipeline.world.robots import JOINT_NAMES, RobotSpec

# Table IV: per joint kind and level, a fixed angle or a (low, high) range.
CURRICULUM = {
    "ab": (0.0, (-0.1, 0.1), (-0.15, 0.15), (-0.2, 0.2), (-0.3, 0.2)),
    "hip": (-0.9, (-1.0, -0.8), (-1.1, -0.7), (-1.2, -0.6), (-1.4, -0.6)),
    "knee": (1.8, (1.7, 1.9), (1.7, 2.0), (1.7, 2.2), (1.7, 2.4)),
}


def curriculum_range(joint: str, level: int) -> tuple[float, float]:
    """Table IV's stuck angles of ``joint`` at ``level`` as (low, high)."""
    return level_range(CURRICULUM[joint.split("_")[1]], level)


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

    def training_range(self, joint: str, level: int) -> tuple[float, float]:
        return curriculum_range(joint, level)

    def spec(self, joint: str, value: float) -> str:
        return f"{joint}={value:g}"
