"""The engine registry: ``make_sim`` builds the world of ``SimConfig.engine``.

The engine-neutral world (``QuadrupedWorld``, ``SimConfig``) is ``pipeline/world/world.py``; each
engine is its own file (``pybullet_sim.py``, ``mujoco_sim.py``), importing the world and never
this registry, so the layers have no circle. The names below are re-exported for the many
readers of ``pipeline.world.sim``.
"""

from __future__ import annotations

from pipeline.world.robots import RobotSpec
from pipeline.world.world import (  # noqa: F401  (re-exported)
    CONTACT_FORCE,
    MAX_JOINT_VEL,
    MAX_LIN_VEL,
    ONSET_LOCKS,
    STUCK_FORCE,
    TERRAINS,
    Observed,
    QuadrupedWorld,
    SimConfig,
    interpolate,
)

ENGINES = ("pybullet", "mujoco")
"""The physics engines a sim can run on (``SimConfig.engine``)."""


def make_sim(robot: RobotSpec, config: SimConfig = SimConfig(), **kwargs) -> QuadrupedWorld:
    """The sim of ``config.engine``; MuJoCo loads only when asked for (an optional extra)."""
    if config.engine == "pybullet":
        from pipeline.world.pybullet_sim import QuadrupedSim

        return QuadrupedSim(robot, config, **kwargs)
    if config.engine == "mujoco":
        from pipeline.world.mujoco_sim import MujocoSim

        return MujocoSim(robot, config, **kwargs)
    raise ValueError(f"unknown engine {config.engine!r}; valid choices: {', '.join(ENGINES)}")


def __getattr__(name: str):
    """``pipeline.world.sim.QuadrupedSim``, the PyBullet engine, for code written before the split
    (loaded on first use, so importing the registry loads no engine)."""
    if name == "QuadrupedSim":
        from pipeline.world.pybullet_sim import QuadrupedSim

        return QuadrupedSim
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
