"""The fault-kind registry. Its order is the encoding of ``keys.FAULT_KIND`` (index + 1; 0 is healthy),
so a new kind goes at the end."""

from __future__ import annotations

from pipeline.world.faults.base import FaultKind
from pipeline.world.faults.free import Free
from pipeline.world.faults.offset import Offset
from pipeline.world.faults.stuck import Stuck
from pipeline.world.faults.weak import Weak

FAULT_KINDS: dict[str, FaultKind] = {kind.name: kind for kind in (
    Stuck(),
    Free(),
    Weak(),
    Offset(),
)}


def trainable_kinds() -> tuple[str, ...]:
    """The kinds a run can train on: those whose ``training_range`` gives a range."""
    return tuple(name for name, kind in FAULT_KINDS.items() if kind.training_range("FL_knee", 0) is not None)


def kind_code(name: str) -> int:
    """The ``keys.FAULT_KIND`` code of a registered kind (its place in ``FAULT_KINDS`` + 1)."""
    return list(FAULT_KINDS).index(name) + 1
