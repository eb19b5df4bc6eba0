"""How many torch threads the learner runs while the collection worker collects, and while it waits.

With one collection worker on a 2-core machine the worker collects a round (about 1 s) while
the learner makes the round's updates (2-3 s): for most of the round the worker's core is idle.
``fixed`` keeps ``torch_threads`` throughout (a second learner thread beside a collecting
worker contends with it: 60.9 -> 56.3 s of updates, far from 2x). ``idle_core`` gives the
learner the worker's core while the worker waits for the next round: one thread while a round
is being collected, two once it is in (``WorkerRounds.worker_idle``: its batch waits in the
queue). ``python -m pipeline.bench loop`` measures each against the others in one run.

The idle core is idle only if nothing else runs. When another process holds it, torch's second
thread spin-waits at every barrier and a step takes many times longer (a round took 28 s instead
of 1.5 s beside a one-core test script: ``results/critic-study/beside.md``). So ``idle_core``
times its steps (``step_done``) and backs off to the busy count for ``BACKOFF_STEPS`` steps
whenever its recent steps with the extra threads are ``SLOW_FACTOR`` times slower than its
recent steps without them; then it tries again.
"""

from __future__ import annotations

import time
from collections import deque
from statistics import median

import torch

THREAD_SCHEDULES = ("fixed", "idle_core")
SLOW_FACTOR = 2.0
"""Steps with the extra threads this many times slower than without: the core is not idle. On a
quiet machine they are faster (bench loop), so the guard never trips there."""
BACKOFF_STEPS = 200
"""Steps on the busy count after a trip, before the extra threads are tried again."""
WINDOW = 8
"""Recent steps per thread count that the medians compare."""


class LearnerThreads:
    """``update(worker_idle)`` before each gradient step sets the learner's thread count;
    ``step_done()`` after it records the step's time for the guard."""

    def __init__(self, schedule: str, *, busy: int, idle: int, clock=time.perf_counter):
        if schedule not in THREAD_SCHEDULES:
            raise ValueError(f"unknown thread schedule {schedule!r}; valid: {', '.join(THREAD_SCHEDULES)}")
        self.busy, self.idle = busy, (idle if schedule == "idle_core" else busy)
        self.current = busy
        self.clock, self._started = clock, None
        self.times = {busy: deque(maxlen=WINDOW), self.idle: deque(maxlen=WINDOW)}
        self.backoff = 0  # steps left on the busy count
        self.trips = 0
        """How often the guard backed off (recorded in a run's results: ``learner_thread_trips``)."""
        torch.set_num_threads(busy)

    def update(self, worker_idle: bool) -> int:
        wanted = self.idle if worker_idle and not self.backoff else self.busy
        if self.backoff:
            self.backoff -= 1
        if wanted != self.current:  # set only on a change: the call itself costs a few microseconds
            torch.set_num_threads(wanted)
            self.current = wanted
        self._started = self.clock()
        return wanted

    def step_done(self) -> None:
        if self._started is None or self.idle == self.busy:
            return
        self.times[self.current].append(self.clock() - self._started)
        self._started = None
        extra, plain = self.times[self.idle], self.times[self.busy]
        if len(extra) == WINDOW and len(plain) >= 2 and median(extra) > SLOW_FACTOR * median(plain):
            self.backoff, self.trips = BACKOFF_STEPS, self.trips + 1
            extra.clear()  # the next try is judged on its own steps
