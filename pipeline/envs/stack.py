"""Build the standard transformed env: sim + FaultInjection + ObservationNoise + RAGResidual.

Recipes may build their own stack instead; this is the default bill of materials.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from torchrl.envs import Compose, Transform, TransformedEnv

from pipeline.envs.quadruped import QuadrupedEnv
from pipeline.world.command import ACTION_MEANINGS, DEFAULT_RESIDUAL_BOUND
from pipeline.world.env_config import EnvConfig, make_gait
from pipeline.world.errors import BadInput
from pipeline.world.faults import Fault
from pipeline.world.gait import GaitParams
from pipeline.world.robots import RobotSpec
from transforms import FaultInjection, FootholdResidual, ObservationNoise, RAGResidual, StandingResidual

ResidualFactory = Callable[..., Transform]


def _joint(robot, config, *, bound, gait_params, ref_leg):
    return RAGResidual(gait=make_gait(robot, config, gait_params, ref_leg), bound=bound)


def _foothold(robot, config, *, bound, gait_params, ref_leg):
    return FootholdResidual(gait=make_gait(robot, config, gait_params, ref_leg), bound=bound)


def _standing(robot, config, *, bound, gait_params, ref_leg):
    return StandingResidual(robot=robot, bound=bound)


_TRANSFORMS: dict[str, ResidualFactory] = {"joint": _joint, "foothold": _foothold, "standing": _standing}
RESIDUALS: dict[str, ResidualFactory] = {name: _TRANSFORMS[name] for name in ACTION_MEANINGS}
"""The residual-writer registry: each action meaning's transform (``ACTION_MEANINGS`` in
``pipeline/world/command.py`` is the one list, with the deploy loop's command and the export's
text; a meaning without a transform here fails at import). A joint residual over the RAG (the
method), a foot-target residual over the RAG (Foothold ablation) or a joint residual over the
standing pose (NoRef). A new meaning is a transform file, its ``ACTION_MEANINGS`` entry and one
entry here."""


def make_env(robot: RobotSpec, config: EnvConfig = EnvConfig(), *,
             fault: Fault | Sequence[Fault] | None = None, tasks: Sequence[str | Sequence[str]] = (),
             level: int = 0, per_env: bool = False, noise: bool = True,
             residual: str = "joint", residual_bound: float = DEFAULT_RESIDUAL_BOUND,
             ref_leg: str | Sequence[str] = "FL",
             gait_params: GaitParams | None = None, num_envs: int = 1, seed: int = 0,
             fault_kind: str = "stuck", privileged: bool = False) -> TransformedEnv:
    """The env a policy sees: its action is a residual over the RAG; its state has a noisy copy.
    ``privileged``: every output also carries the true fault's vector (the oracle's input).

    ``fault`` is one fault for every robot or a sequence with one per robot; ``ref_leg``
    is one leg or a sequence with one per robot.
    """
    base = QuadrupedEnv(robot, config, num_envs=num_envs, seed=seed)
    if fault is None and not tasks:
        fault = Fault()  # healthy robot
    transforms = [FaultInjection(tasks=tasks, fault=fault, level=level, per_env=per_env, seed=seed,
                                 kind=fault_kind, privileged=privileged)]
    if noise:
        transforms.append(ObservationNoise(seed=seed))
    legs = [ref_leg] * num_envs if isinstance(ref_leg, str) else list(ref_leg)
    rag = make_residual(residual, robot, config, bound=residual_bound, gait_params=gait_params,
                        ref_leg=legs[0])
    transforms.append(rag)
    env = TransformedEnv(base, Compose(*transforms))
    if isinstance(rag, RAGResidual):
        set_reference_legs(rag, legs)
    return env


def set_reference_legs(residual, legs: Sequence[str]) -> None:
    """Robot i's RAG reference leg becomes ``legs[i]``: a phase-continuous switch, and a
    no-op for a robot already on that leg."""
    for i, leg in enumerate(legs):
        residual.set_reference_leg(leg, index=i)


def make_residual(kind: str, robot: RobotSpec, config: EnvConfig, *, bound: float,
                  gait_params: GaitParams | None = None, ref_leg: str = "FL") -> Transform:
    """The residual writer named ``kind`` (one of ``RESIDUALS``), the last transform of the stack."""
    if kind not in RESIDUALS:
        raise BadInput(f"unknown residual {kind!r}; valid choices: {', '.join(RESIDUALS)}")
    return RESIDUALS[kind](robot, config, bound=bound, gait_params=gait_params, ref_leg=ref_leg)


def find_transform(env: TransformedEnv, kind: type) -> Transform | None:
    """The env's first transform of type ``kind`` (``RAGResidual``, ``FaultInjection``, ...),
    or ``None``: transforms are found by type, never by their place in the stack."""
    transforms = env.transform if isinstance(env.transform, Compose) else [env.transform]
    return next((t for t in transforms if isinstance(t, kind)), None)


def find_rag(env: TransformedEnv) -> RAGResidual | None:
    """The env's RAG (its reference leg can be switched), or ``None`` without one (NoRef)."""
    return find_transform(env, RAGResidual)


def env_for_share(share: range, robot: RobotSpec, config: EnvConfig = EnvConfig(), *,
                  tasks: Sequence[str | Sequence[str]], per_env: bool, ref_legs: Sequence[str],
                  seed: int = 0, **kwargs) -> TransformedEnv:
    """The env of robots ``share`` (a range of a run's robot indices), as the whole run's
    env gives them: with ``per_env`` robot i runs ``tasks[i]``; robot i's simulator has seed
    ``seed + i``. A worker process builds its share with this (picklable with ``partial``)."""
    share_tasks = [tasks[i] for i in share] if per_env else tasks
    return make_env(robot, config, tasks=share_tasks, per_env=per_env, num_envs=len(share),
                    ref_leg=[ref_legs[i] for i in share], seed=seed + share.start, **kwargs)
