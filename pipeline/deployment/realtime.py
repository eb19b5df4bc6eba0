"""The deploy loop on the wall clock (``pipeline.deploy --realtime``): a robot needs each 20 ms
control step on time, whatever else the computer runs.

Step k is released at ``t0 + k * period`` and due one period later. The loop sleeps until each
release; a step that finishes after its due time is a missed deadline, and the next step then
starts late (nothing is skipped: a late command is still the command). Per step it records the
wake-up lateness (release to start: the jitter), the controller's compute (everything but the
simulator's physics, which stands in for the robot) and the whole step. Where the OS allows, the
process first asks for a real-time scheduling class, as a robot's control process would.
"""

from __future__ import annotations

import os
import time

import numpy as np

REALTIME_PRIORITY = 10
"""SCHED_FIFO priority asked for (1..99); low, so it never starves the OS's own threads."""


def raise_priority() -> str:
    """The scheduling the process got: ``SCHED_FIFO`` where permitted, else ``nice -10``, else the
    default (``SCHED_OTHER``). Recorded in the metrics: a soak's result depends on it."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(REALTIME_PRIORITY))
        return f"SCHED_FIFO {REALTIME_PRIORITY}"
    except (AttributeError, OSError):
        pass
    try:
        os.nice(-10)
        return "nice -10"
    except OSError:
        return "SCHED_OTHER (default)"


class RealtimeClock:
    """Releases steps at ``hz`` on ``time.perf_counter`` and keeps each step's times."""

    def __init__(self, hz: float):
        self.period = 1.0 / hz
        self.t0: float | None = None
        self.lateness, self.control, self.whole = [], [], []
        self.missed = 0
        self._start = self._physics = 0.0

    def wait(self, step: int) -> None:
        """Sleep until step ``step``'s release (the first call starts the clock)."""
        now = time.perf_counter()
        if self.t0 is None:
            self.t0 = now
        release = self.t0 + step * self.period
        if release > now:
            time.sleep(release - now)
        self._start = time.perf_counter()
        self._physics = 0.0
        self.lateness.append(max(0.0, self._start - release))

    def physics(self, seconds: float) -> None:
        """Time spent in the simulator this step (not the controller's compute)."""
        self._physics += seconds

    def done(self, step: int) -> None:
        end = time.perf_counter()
        self.whole.append(end - self._start)
        self.control.append(end - self._start - self._physics)
        if end > self.t0 + (step + 1) * self.period:
            self.missed += 1

    def summary(self) -> dict:
        def ms(values):
            a = 1e3 * np.asarray(values)
            p50, p99 = np.percentile(a, [50, 99])
            return {"p50": round(float(p50), 3), "p99": round(float(p99), 3), "max": round(float(a.max()), 3),
                    "mean": round(float(a.mean()), 3)}

        return {"period_ms": round(1e3 * self.period, 3), "steps": len(self.whole),
                "missed_deadlines": self.missed, "control_ms": ms(self.control), "step_ms": ms(self.whole),
                "wake_lateness_ms": ms(self.lateness),
                "wall_s": round(time.perf_counter() - self.t0, 3) if self.t0 is not None else 0.0}
