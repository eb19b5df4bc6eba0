"""How many torch threads the learner runs while the collection worker collects, and while it waits.

With one collection worker on a 2-core machine the worker collects a round (about 1 s) while
the learner makes the round's updates (2-3 s): for most of the round the worker's core is idle.
``fixed`` keeps ``torch_threads`` throughout (a second learner thread beside a collecting
worker contends with it: 60.9 -> 56.3 s of updates, far from 2x). ``idle_core`` gives the
learner the worker's core while the worker waits for the next round: one thread while a round
is being collected, two once it is in (``WorkerRounds.worker_idle``: its batch waits in the
queue). ``python -m pipeline.bench loop`` measures each against the others in one run.
"""

from __future__ import annotations

import torch

THREAD_SCHEDULES = ("fixed", "idle_core")


class LearnerThreads:
    """``update(worker_idle)`` before each gradient step sets the learner's thread count."""

    def __init__(self, schedule: str, *, busy: int, idle: int):
        if schedule not in THREAD_SCHEDULES:
            raise ValueError(f"unknown thread schedule {schedule!r}; valid: {', '.join(THREAD_SCHEDULES)}")
        self.busy, self.idle = busy, (idle if schedule == "idle_core" else busy)
        self.current = busy
        torch.set_num_threads(busy)

    def update(self, worker_idle: bool) -> int:
        wanted = self.idle if worker_idle else self.busy
        if wanted != self.current:  # set only on a change: the call itself costs a few microseconds
            torch.set_num_threads(wanted)
            self.current = wanted
        return wanted
