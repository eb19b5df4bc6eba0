"""The Decision Transformer's parts: returns-to-go, the dataset on disk, the loss, the rolling context."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torch import nn
from torchrl.objectives import DTLoss

from modules.decision_transformer import DTPolicy, make_dt_module
from pipeline.evaluation.episodes import run_episodes
from pipeline.learn import dt_dataset
from pipeline.learn.dt_controller import DTController
from pipeline.world import keys
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import parse_stuck
from pipeline.world.robots import make_robot


def test_returns_to_go_sum_the_rest_of_the_episode():
    assert dt_dataset.returns_to_go([1.0, 2.0, 3.0, -1.0]).tolist() == [5.0, 4.0, 2.0, -1.0]
    assert dt_dataset.returns_to_go([0.5]).tolist() == [0.5]


def _episode(steps: int, seed: int) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(steps, keys.STATE_DIM, generator=g)
    reward = torch.rand(steps, 1, generator=g)
    return TensorDict({keys.OBSERVATION_ACTOR: obs, keys.ACTION: 0.1 * torch.tanh(obs[:, :12]),
                       keys.REWARD: reward,
                       keys.RETURN_TO_GO: torch.as_tensor(dt_dataset.returns_to_go(reward[:, 0].numpy()),
                                                          dtype=torch.float32)[:, None],
                       keys.EPISODE_STEP: torch.arange(steps)}, batch_size=[steps])


def test_dataset_round_trips_through_disk_and_samples_contexts_inside_one_episode(tmp_path):
    buffer = dt_dataset.build_dataset([_episode(30, 0), _episode(25, 1)], context=5, batch_size=8)
    manifest = {"frames": len(buffer), "episodes": 2}
    dt_dataset.save_dataset(buffer, str(tmp_path / "data"), manifest)
    loaded, read = dt_dataset.load_dataset(str(tmp_path / "data"), context=5, batch_size=8)
    assert read == manifest and len(loaded) == 55
    assert (loaded[:] == buffer[:]).all()
    batch = dt_dataset.sample_contexts(loaded, 8, 5)
    assert batch.shape == (8, 5)
    assert (batch[keys.EPISODE] == batch[keys.EPISODE][:, :1]).all()
    assert (batch[keys.EPISODE_STEP].diff(dim=1) == 1).all()


def test_a_missing_dataset_is_one_clear_error(tmp_path):
    from pipeline.world.errors import BadInput

    with pytest.raises(BadInput, match="no DT dataset"):
        dt_dataset.load_dataset(str(tmp_path), context=5, batch_size=8)


def test_dt_loss_falls_on_a_small_dataset():
    torch.manual_seed(0)
    buffer = dt_dataset.build_dataset([_episode(40, s) for s in range(4)], context=4, batch_size=16)
    policy = DTPolicy(keys.STATE_DIM, 12, bound=0.15, return_scale=10.0, embed=32, layers=1, heads=1,
                      context=4, dropout=0.0)
    loss = DTLoss(make_dt_module(policy), loss_function="l2")
    loss.set_keys(action_pred=keys.ACTION_PRED, action_target=keys.ACTION)
    optimizer = torch.optim.AdamW(loss.parameters(), lr=1e-3)
    values = []
    for _ in range(150):
        value = loss(dt_dataset.sample_contexts(buffer, 16, 4))["loss"]
        optimizer.zero_grad()
        value.backward()
        optimizer.step()
        values.append(float(value.detach()))
    assert np.mean(values[-10:]) < 0.5 * np.mean(values[:10])
    # The optimizer moved the policy's own weights (the ones checkpoints save).
    fresh = DTPolicy(keys.STATE_DIM, 12, bound=0.15, return_scale=10.0, embed=32, layers=1, heads=1,
                     context=4, dropout=0.0)
    assert not torch.equal(fresh.dt.action_layer.weight, policy.dt.action_layer.weight)


class Echo(nn.Module):
    """A fake DT: records every window it is given, acts with its context length as a number."""

    def __init__(self, context: int):
        super().__init__()
        self.context = context
        self.dt = nn.Module()
        self.dt.action_layer = nn.Linear(1, 12)
        self.windows = []

    def forward(self, observation, action, return_to_go):
        self.windows.append((observation.clone(), action.clone(), return_to_go.clone()))
        return torch.full((*observation.shape[:-1], 12), 0.01 * len(self.windows))


def test_the_rolling_context_feeds_the_last_k_steps_oldest_first():
    k, target = 3, 50.0
    echo = Echo(k)
    controller = DTController(echo, target_return=target, context=k)
    [(data, _)] = run_episodes(make_robot("a1"), [parse_stuck(["FL_knee=1.8"])],
                               EnvConfig(episode_seconds=0.12), controller=controller)
    rewards = data["reward"]
    steps = len(echo.windows)
    assert steps == len(rewards) == 6
    for t, (obs, act, rtg) in enumerate(echo.windows):
        assert obs.shape[-2] == min(t + 1, k)
        assert (act[0, -1] == 0).all()  # the current step's action slot
        if t:
            prev_obs, _, prev_rtg = echo.windows[t - 1]
            assert torch.equal(obs[0, -2], prev_obs[0, -1])  # shifted by one, oldest first
            assert torch.allclose(act[0, -2], torch.full((12,), 0.01 * t))  # the action taken at t - 1
            assert float(rtg[0, -1, 0]) == pytest.approx(float(prev_rtg[0, -1, 0]) - rewards[t - 1], abs=1e-5)
        else:
            assert float(rtg[0, -1, 0]) == pytest.approx(target)
