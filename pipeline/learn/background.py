"""Work the learner hands to one background process, so its own loop keeps updating.

The collection worker idles for most of a round (collection is shorter than the round's
updates), so on a 2-core machine a second process has a core most of the time. The recipe
hands it the Algorithm-2 contexts of eq. (17) (``recognizer_contexts`` adaptation or both),
which the learner used to collect itself while no update ran (447 s of a 2,404 s loop).

Each job gets a copy of what it reads (the weights at submission), so its result depends on
the submission alone; the result is taken at a fixed round after it (``lag`` rounds: the
learner then waits if it is not done), so a run's data does not depend on how fast the job
ran. ``drain(everything=True)`` takes every pending result, as a checkpoint needs.
"""

from __future__ import annotations

import multiprocessing
import pickle
from collections import deque
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

import torch


def can_ship(*objects) -> bool:
    """Whether ``objects`` reach the background process: a class defined inside a function (a
    fault kind registered from a test, say) does not pickle, and the recipe then keeps the job."""
    try:
        pickle.dumps(objects)
    except (pickle.PicklingError, AttributeError, TypeError):
        return False
    return True


def _start() -> None:
    from pipeline.learn.workers import exit_with_parent

    exit_with_parent()  # a learner killed with kill -9 leaves no background process behind
    torch.set_num_threads(1)  # the learner and the collection worker keep the rest


class BackgroundJobs:
    """One spawned process that runs ``job(*args)`` for each ``submit``; ``drain(round)`` gives
    the results due by ``round``, in submission order."""

    def __init__(self, job: Callable, *, lag: int):
        if lag < 1:
            raise ValueError(f"lag {lag} must be at least 1 round")
        self.job, self.lag = job, lag
        self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                                         initializer=_start)
        self._pending: deque = deque()

    def submit(self, round_: int, *args) -> None:
        self._pending.append((round_ + self.lag, self._pool.submit(self.job, *args)))

    def drain(self, round_: int = 0, *, everything: bool = False) -> list:
        out = []
        while self._pending and (everything or self._pending[0][0] <= round_):
            out.append(self._pending.popleft()[1].result())
        return out

    @property
    def pending(self) -> int:
        return len(self._pending)

    def shutdown(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
