"""Robot specs and their registry: a robot is one file stating only what differs, plus one line here.

Every public angle uses the paper's convention, which is Lite3's URDF convention
(standing: ab 0, hip -0.9, knee 1.8). ``joint_sign`` maps it to a URDF:
``q_urdf = joint_sign * q_paper``.
"""

from __future__ import annotations

from collections.abc import Callable

from pipeline.world.robots.a1 import a1
from pipeline.world.robots.lite3 import lite3
from pipeline.world.robots.spec import (  # noqa: F401  (the public names of robot specs)
    JOINT_KINDS,
    JOINT_NAMES,
    LEG_SIDE,
    LEGS,
    LITE3_ENV_VAR,
    NUM_JOINTS,
    STANDING_POSE,
    RobotError,
    RobotSpec,
)

ROBOTS: dict[str, Callable[[str | None], RobotSpec]] = {
    "a1": a1,
    "lite3": lite3,
}
"""The robot registry: name -> builder taking an optional URDF path."""


def make_robot(name: str, urdf: str | None = None) -> RobotSpec:
    """Build a spec by name; ``urdf`` overrides the URDF path (required for lite3)."""
    if name not in ROBOTS:
        raise RobotError(f"unknown robot {name!r}; valid choices: {', '.join(ROBOTS)}")
    return ROBOTS[name](urdf)
