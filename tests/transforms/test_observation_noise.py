"""ObservationNoise: Table III noise on the actor's copy of the state, the critic's stays clean."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Composite, Unbounded
from torchrl.envs import EnvBase, TransformedEnv, check_env_specs

from pipeline.world import keys
from transforms import TABLE_III_STD, ObservationNoise


class ZeroStateEnv(EnvBase):
    """An env whose 37-dim state is always zero: any change in it is the transform's noise."""

    def __init__(self, batch_size=()):
        super().__init__(device="cpu", batch_size=torch.Size(batch_size))
        shape = self.batch_size
        self.observation_spec = Composite(
            {keys.OBSERVATION: Unbounded(shape=(*shape, keys.STATE_DIM), dtype=torch.float32)}, shape=shape)
        self.action_spec = Unbounded(shape=(*shape, 1), dtype=torch.float32)
        self.reward_spec = Unbounded(shape=(*shape, 1), dtype=torch.float32)

    def _state(self) -> TensorDict:
        shape = self.batch_size
        return TensorDict({
            keys.OBSERVATION: torch.zeros(*shape, keys.STATE_DIM),
            "done": torch.zeros(*shape, 1, dtype=torch.bool),
            "terminated": torch.zeros(*shape, 1, dtype=torch.bool),
        }, batch_size=shape)

    def _reset(self, tensordict=None, **kwargs):
        return self._state()

    def _step(self, tensordict):
        out = self._state()
        out.set(keys.REWARD, torch.zeros(*self.batch_size, 1))
        return out

    def _set_seed(self, seed):
        pass


def noisy_env(batch_size=(), **kwargs) -> TransformedEnv:
    return TransformedEnv(ZeroStateEnv(batch_size), ObservationNoise(**{"seed": 0, **kwargs}))


def slices():
    start = 0
    for name, n in keys.STATE_LAYOUT:
        yield name, slice(start, start + n)
        start += n


@pytest.mark.parametrize("batch_size", [(), (3,)])
def test_specs(batch_size):
    env = noisy_env(batch_size)
    check_env_specs(env)
    assert env.observation_spec[keys.OBSERVATION_ACTOR].shape == (*batch_size, keys.STATE_DIM)


def test_noise_matches_table_iii():
    env = noisy_env((2000,))
    td = env.reset()
    samples = [td]
    td = env.rand_step(td)
    samples.append(td["next"])
    noise = torch.cat([s[keys.OBSERVATION_ACTOR] - s[keys.OBSERVATION] for s in samples])
    assert noise.shape == (4000, keys.STATE_DIM)
    for s in samples:  # asymmetric: the critic's state stays exact
        assert torch.equal(s[keys.OBSERVATION], torch.zeros_like(s[keys.OBSERVATION]))
    std, mean = noise.std(dim=0), noise.mean(dim=0)
    for name, part in slices():
        expected = TABLE_III_STD[name]
        if expected == 0.0:
            assert torch.all(noise[:, part] == 0), name
            continue
        torch.testing.assert_close(std[part], torch.full_like(std[part], expected), rtol=0.1, atol=0.0)
        assert torch.all(mean[part].abs() < 0.1 * expected), name


def test_foot_contact_is_exact():
    assert TABLE_III_STD[keys.FOOT_CONTACT] == 0.0
    env = noisy_env((50,))
    td = env.rollout(3)
    part = dict(slices())[keys.FOOT_CONTACT]
    assert torch.all(td["next", keys.OBSERVATION_ACTOR][..., part] == 0)


def test_same_seed_same_noise():
    a, b, c = noisy_env((4,)), noisy_env((4,)), noisy_env((4,), seed=1)
    td_a, td_b, td_c = a.rollout(5), b.rollout(5), c.rollout(5)
    assert torch.equal(td_a[keys.OBSERVATION_ACTOR], td_b[keys.OBSERVATION_ACTOR])
    assert torch.equal(td_a["next", keys.OBSERVATION_ACTOR], td_b["next", keys.OBSERVATION_ACTOR])
    assert not torch.equal(td_a[keys.OBSERVATION_ACTOR], td_c[keys.OBSERVATION_ACTOR])
    # Successive steps draw fresh noise.
    assert not torch.equal(td_a[keys.OBSERVATION_ACTOR][:, 0], td_a[keys.OBSERVATION_ACTOR][:, 1])


def test_custom_std_per_part():
    env = noisy_env((1000,), std={keys.JOINT_POS: 0.5})
    noise = env.reset()[keys.OBSERVATION_ACTOR]
    for name, part in slices():
        if name == keys.JOINT_POS:
            assert noise[:, part].std().item() == pytest.approx(0.5, rel=0.1)
        else:
            assert torch.all(noise[:, part] == 0), name


def test_unknown_std_key():
    with pytest.raises(ValueError, match="joint_torque"):
        ObservationNoise(std={"joint_torque": 0.1})
