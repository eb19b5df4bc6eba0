"""RoundContext on the real env: the round's step count, the previous transition (kept across an
auto-reset) and the robot's index over all workers."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs import check_env_specs

from pipeline.learn.buffers import context_vector, transition_dim
from pipeline.world import keys
from pipeline.world.faults import FORWARD_TASKS
from transforms import RoundContext


@pytest.fixture
def env(env_factory):
    env = env_factory(tasks=FORWARD_TASKS[:2], per_env=True, num_envs=2)
    env.append_transform(RoundContext(steps_per_round=6, robot_offset=4))
    return env


def test_specs(env):
    check_env_specs(env)
    td = env.reset()
    assert td[keys.LAST_TRANSITION].shape == (2, transition_dim())
    assert td[keys.ROUND_STEP].tolist() == [[0], [0]]


def test_step_count_robot_index_and_previous_transition(env):
    torch.manual_seed(0)
    # 0.2 s episodes at 50 Hz: robots reset every 10 steps inside the 25 steps
    data = env.rollout(25, break_when_any_done=False)
    assert data[keys.NEXT, keys.DONE].any(), "the test needs an auto-reset inside the rollout"
    steps = data[keys.ROUND_STEP][0, :, 0].tolist()
    assert steps == [t % 6 for t in range(25)]
    assert data[keys.ROBOT][:, 0, 0].tolist() == [4, 5]
    for t in range(1, 25):
        # the previous step's (s, a, r, s'), with s' the terminal state where the robot was reset
        expected = context_vector(data[:, t - 1])
        assert torch.allclose(data[:, t][keys.LAST_TRANSITION], expected), t
