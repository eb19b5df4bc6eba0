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
