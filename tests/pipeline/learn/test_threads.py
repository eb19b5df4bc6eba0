"""The learner's thread schedule: one more thread while the collection worker waits."""

import pytest
import torch

from pipeline.learn.threads import LearnerThreads


@pytest.fixture(autouse=True)
def _restore_threads():
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


def test_idle_core_adds_the_workers_core_while_it_waits():
    learner = LearnerThreads("idle_core", busy=1, idle=2)
    assert torch.get_num_threads() == 1
    assert learner.update(worker_idle=True) == 2 and torch.get_num_threads() == 2
    assert learner.update(worker_idle=False) == 1 and torch.get_num_threads() == 1


def test_fixed_keeps_its_threads():
    learner = LearnerThreads("fixed", busy=1, idle=2)
    assert learner.update(worker_idle=True) == 1 and torch.get_num_threads() == 1


def test_an_unknown_schedule_names_the_valid_ones():
    with pytest.raises(ValueError, match="unknown thread schedule 'greedy'; valid: fixed, idle_core"):
        LearnerThreads("greedy", busy=1, idle=2)


class _Clock:
    """A step's time is whatever the test says the step with that many threads took."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def _steps(learner, clock, n, *, worker_idle, seconds):
    used = []
    for _ in range(n):
        threads = learner.update(worker_idle)
        clock.now += seconds[threads]
        learner.step_done()
        used.append(threads)
    return used


def test_idle_core_backs_off_while_its_extra_thread_is_slower_then_tries_again():
    from pipeline.learn.threads import BACKOFF_STEPS, WINDOW

    clock = _Clock()
    learner = LearnerThreads("idle_core", busy=1, idle=2, clock=clock)
    _steps(learner, clock, 10, worker_idle=False, seconds={1: 0.04, 2: 0.025})
    quiet = _steps(learner, clock, 50, worker_idle=True, seconds={1: 0.04, 2: 0.025})
    assert set(quiet) == {2} and learner.trips == 0  # faster with the idle core: kept
    # another process takes the core: the second thread's steps take 20x as long
    busy = _steps(learner, clock, WINDOW + 5, worker_idle=True, seconds={1: 0.04, 2: 0.8})
    first = busy.index(1)  # backed off within a window of slow steps, and stays off
    assert busy[0] == 2 and first <= WINDOW and set(busy[first:]) == {1} and learner.trips == 1
    rest = _steps(learner, clock, BACKOFF_STEPS, worker_idle=True, seconds={1: 0.04, 2: 0.025})
    assert rest[-1] == 2 and learner.trips == 1  # tried again after the back-off, and kept
