"""Interleaved timing rounds, the one way the step benchmarks time their sides."""

from __future__ import annotations

import time
from collections.abc import Callable


def interleaved_rounds(fns: dict, *, rounds: int, steps: int,
                       before: Callable[[object], None] | None = None) -> dict[object, list[float]]:
    """Seconds per call of each of ``fns``, one entry per round: every round times ``steps`` calls
    of each in turn, so a burst of load on this shared machine lands on all of them, not one
    (the callers keep each side's best round). ``before(key)`` runs ahead of a side's calls, untimed
    (e.g. its thread count)."""
    times: dict[object, list[float]] = {key: [] for key in fns}
    for _ in range(rounds):
        for key, fn in fns.items():
            if before is not None:
                before(key)
            start = time.perf_counter()
            for _ in range(steps):
                fn()
            times[key].append((time.perf_counter() - start) / steps)
    return times
