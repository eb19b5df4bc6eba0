"""The fault-kind registry. Its order is the encoding of ``keys.FAULT_KIND`` (index + 1; 0 is healthy),
so a new kind goes at the end."""

from __future__ import annotations

from pipeline.world.faults.base import FaultKind
from pipeline.world.faults.free import Free
from pipeline.world.faults.stuck import Stuck
from pipeline.world.faults.weak import Weak

FAULT_KINDS: dict[str, FaultKind] = {kind.name: kind for kind in (
    Stuck(),
    Free(),
    Weak(),
)}
KIND_CODES = {name: i + 1 for i, name in enumerate(FAULT_KINDS)}
