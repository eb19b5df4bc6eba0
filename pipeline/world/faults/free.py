"""A free-swinging joint: its motor gives no torque at all (a cut power line or a broken driver)."""

from __future__ import annotations

from pipeline.world.faults.base import Actuation, FaultKind


class Free(FaultKind):
    name = "free"

    def apply(self, actuation: Actuation, index: int, value: float) -> None:
        actuation.driven[index] = False  # no PD torque, no holding motor: the joint swings
