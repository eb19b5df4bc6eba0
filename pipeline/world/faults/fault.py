"""A robot's fault: which joints fail, how (a registered kind) and with which value; parsing and checks."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from pipeline.world.faults.base import Actuation, FaultError
from pipeline.world.faults.registry import FAULT_KINDS, kind_code
from pipeline.world.robots import JOINT_NAMES, NUM_JOINTS, RobotSpec

MAX_STUCK = 6
"""Section IV-E2: with 12 actuators and 6 DoF, at most 6 joints may be stuck (or otherwise faulty)."""
STUCK = "stuck"


@dataclass(frozen=True)
class Fault:
    """Joints, their values and their kinds (``kinds`` empty: every joint stuck, the paper's fault).

    For a stuck joint the value is its angle (paper convention, rad); see each kind for its value.
    """

    joints: tuple[str, ...] = ()
    values: tuple[float, ...] = ()
    kinds: tuple[str, ...] = ()

    def __post_init__(self):
        if not self.kinds:
            object.__setattr__(self, "kinds", (STUCK,) * len(self.joints))

    @property
    def angles(self) -> tuple[float, ...]:
        """The values; for a fault of stuck joints only, their angles."""
        return self.values

    @property
    def mask(self) -> np.ndarray:
        """Joints with any fault."""
        m = np.zeros(NUM_JOINTS, dtype=bool)
        for j in self.joints:
            m[JOINT_NAMES.index(j)] = True
        return m

    @property
    def stuck_mask(self) -> np.ndarray:
        return self.to_arrays()[0] == kind_code(STUCK)

    @property
    def angle_vector(self) -> np.ndarray:
        """Stuck angles by joint (0 elsewhere)."""
        code, value = self.to_arrays()
        return np.where(code == kind_code(STUCK), value, 0.0)

    @property
    def injured_legs(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(j.split("_")[0] for j in self.joints))

    def as_dict(self) -> dict[str, float]:
        """Stuck joints and their angles (the ``stuck`` entry of metrics files)."""
        return {j: float(v) for j, v, k in zip(self.joints, self.values, self.kinds) if k == STUCK}

    def specs(self) -> list[str]:
        """One ``JOINT=KIND[:VALUE]`` text per joint; ``parse_faults`` reads them back."""
        return [FAULT_KINDS[k].spec(j, v) for j, v, k in zip(self.joints, self.values, self.kinds)]

    def label(self) -> str:
        return ", ".join(self.specs()) or "healthy"

    def actuation(self, robot: RobotSpec) -> Actuation:
        """How every motor acts under this fault on ``robot``."""
        act = Actuation.healthy(robot)
        for joint, value, kind in zip(self.joints, self.values, self.kinds):
            FAULT_KINDS[kind].apply(act, JOINT_NAMES.index(joint), value)
        return act

    def to_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(kind code per joint, int64; value per joint, float64): the ``keys.FAULT_KIND`` /
        ``keys.FAULT_VALUE`` encoding that carries a fault through a reset tensordict."""
        code, value = np.zeros(NUM_JOINTS, dtype=np.int64), np.zeros(NUM_JOINTS)
        for joint, v, kind in zip(self.joints, self.values, self.kinds):
            i = JOINT_NAMES.index(joint)
            code[i], value[i] = kind_code(kind), v
        return code, value

    def vector(self) -> np.ndarray:
        """The privileged fault vector an oracle reads (``keys.FAULT_VECTOR``, float32,
        ``fault_vector_dim()``): per joint, its kind one-hot (healthy first) and its value."""
        code, value = self.to_arrays()
        out = np.zeros((NUM_JOINTS, len(FAULT_KINDS) + 2), dtype=np.float32)
        out[np.arange(NUM_JOINTS), code] = 1.0
        out[:, -1] = value
        return out.reshape(-1)

    @classmethod
    def from_arrays(cls, code: Iterable[int], value: Iterable[float]) -> Fault:
        names = list(FAULT_KINDS)
        items = [(j, float(v), names[int(c) - 1]) for j, c, v in zip(JOINT_NAMES, code, value) if int(c)]
        return cls(tuple(i[0] for i in items), tuple(i[1] for i in items), tuple(i[2] for i in items))


def fault_vector_dim() -> int:
    """Length of ``Fault.vector``: per joint, the registered kinds' one-hot (and healthy) and a value."""
    return NUM_JOINTS * (len(FAULT_KINDS) + 2)


def check_joint(joint: str) -> str:
    if joint not in JOINT_NAMES:
        raise FaultError(f"unknown joint {joint!r}; valid choices: {' '.join(JOINT_NAMES)}")
    return joint


def make_fault(items: Mapping[str, float | tuple[str, float]], robot: RobotSpec | None = None) -> Fault:
    """A validated fault from ``{joint: angle}`` (stuck) or ``{joint: (kind, value)}``."""
    if len(items) > MAX_STUCK:
        every_stuck = all(not isinstance(v, tuple) or v[0] == STUCK for v in items.values())
        what = "stuck" if every_stuck else "faulty"
        raise FaultError(f"{len(items)} {what} joints given; at most {MAX_STUCK} may be stuck or faulty")
    joints, values, kinds = [], [], []
    for joint, item in items.items():
        check_joint(joint)
        kind, value = item if isinstance(item, tuple) else (STUCK, item)
        if kind not in FAULT_KINDS:
            raise FaultError(f"unknown fault kind {kind!r} for {joint}; "
                             f"valid choices: {', '.join(FAULT_KINDS)}")
        FAULT_KINDS[kind].check(joint, float(value), robot)
        joints.append(joint)
        values.append(float(value))
        kinds.append(kind)
    return Fault(tuple(joints), tuple(values), tuple(kinds))


def parse_faults(specs: Iterable[str], robot: RobotSpec | None = None) -> Fault:
    """Parse ``JOINT=ANGLE`` (stuck) and ``JOINT=KIND[:VALUE]`` texts into a validated fault.

    ``FL_knee=1.8`` and ``FL_knee=stuck:1.8`` lock FL's knee at 1.8 rad; ``FL_knee=free``
    cuts its motor; ``HR_hip=weak:0.3`` leaves it 30 % of its torque limit. A joint
    named twice is an error, never a silent override.
    """
    items: dict[str, tuple[str, float]] = {}
    for spec in specs:
        joint, sep, rest = spec.partition("=")
        if not sep:
            raise FaultError(f"fault {spec!r} must read JOINT=ANGLE or JOINT=KIND[:VALUE], e.g. FL_knee=1.8, "
                             f"FL_knee=free, HR_hip=weak:0.3; kinds: {', '.join(FAULT_KINDS)}")
        check_joint(joint)
        if joint in items:
            raise FaultError(f"joint {joint} is named twice ({spec!r}); valid: each joint at most once")
        kind, colon, text = rest.partition(":")
        if kind not in FAULT_KINDS:
            if colon:
                raise FaultError(f"unknown fault kind {kind!r} for {joint}; valid choices: "
                                 f"{', '.join(FAULT_KINDS)}")
            kind, text = STUCK, rest  # the short form: JOINT=ANGLE
        given = text if (colon or kind == STUCK) else None
        items[joint] = (kind, FAULT_KINDS[kind].parse_value(joint, given))
    return make_fault(items, robot)


def check_stuck_only(specs: Iterable[str]) -> None:
    """``FaultError`` for a text naming a kind other than stuck (the ``--stuck`` flag's rule)."""
    for spec in specs:
        kind = spec.partition("=")[2].partition(":")[0]
        if kind in FAULT_KINDS and kind != STUCK:
            raise FaultError(f"--stuck takes JOINT=ANGLE, got {spec!r}; valid: --fault {spec} for a "
                             f"{kind} joint")


def parse_stuck(specs: Iterable[str], robot: RobotSpec | None = None) -> Fault:
    """``["FL_knee=1.8", ...]``: stuck joints only (the ``--stuck`` flag)."""
    specs = list(specs)
    check_stuck_only(specs)
    return parse_faults(specs, robot)
