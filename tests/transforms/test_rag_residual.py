"""RAGResidual on the real env: q* = clip(a) + a', the bounded action and the reference leg."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs import check_env_specs
from torchrl.envs.utils import step_mdp

from pipeline.envs.stack import make_gait
from pipeline.world import keys
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import parse_stuck
from pipeline.world.gait import ReferenceGait
from pipeline.world.robots import make_robot
from pipeline.world.sim import SimConfig
from transforms import RAGResidual

ROBOT = make_robot("a1")
SHORT = EnvConfig(sim=SimConfig(settle_time=0.05), episode_seconds=0.2)
LOWER = torch.as_tensor(ROBOT.joint_lower, dtype=torch.float32)
UPPER = torch.as_tensor(ROBOT.joint_upper, dtype=torch.float32)
FAULT = parse_stuck(["FL_knee=2.0"])
STUCK = torch.from_numpy(FAULT.mask)


@pytest.fixture
def build(env_factory):
    """make_env with the a1, a fixed FL_knee fault and short episodes."""
    return lambda **kwargs: env_factory(SHORT, **{"fault": FAULT, **kwargs})


def residual(env) -> RAGResidual:
    return next(t for t in env.transform if isinstance(t, RAGResidual))


@pytest.mark.parametrize("bound", [0.3, 0.1])
def test_action_spec_is_the_residual_bound(build, bound):
    env = build(residual_bound=bound, num_envs=2)
    space = env.action_spec.space
    assert env.action_spec.shape == (2, 12)
    assert torch.all(space.low == -bound) and torch.all(space.high == bound)
    check_env_specs(env)


def test_bound_must_be_positive():
    gait = ReferenceGait(ROBOT)
    with pytest.raises(ValueError, match="positive"):
        RAGResidual(gait=gait, bound=0.0)


@pytest.mark.parametrize("num_envs", [1, 2])
def test_q_ref_in_reset_and_step(build, num_envs):
    env = build(num_envs=num_envs)
    td = env.reset()
    assert td[keys.Q_REF].shape == (num_envs, 12)
    td = env.rand_step(td)
    assert td["next", keys.Q_REF].shape == (num_envs, 12)
    assert env.observation_spec[keys.Q_REF].shape == (num_envs, 12)


def test_zero_residual_sends_the_reference(build):
    env = build(num_envs=2)
    td = env.reset()
    refs = []
    for _ in range(15):
        td[keys.ACTION] = torch.zeros(2, 12)
        td = env.step(td)
        q_ref, q_cmd = td[keys.Q_REF], td["next", keys.Q_CMD]
        expected = torch.clamp(q_ref, LOWER, UPPER)
        torch.testing.assert_close(q_cmd[:, ~STUCK], expected[:, ~STUCK], rtol=0.0, atol=1e-6)
        torch.testing.assert_close(q_cmd[:, STUCK], torch.full((2, 1), 2.0))
        refs.append(q_ref)
        td = step_mdp(td)
    refs = torch.stack(refs)
    assert (refs.max(dim=0).values - refs.min(dim=0).values).max() > 0.1  # the gait does move


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_residual_is_clamped_to_the_bound(build, sign):
    env = build(residual_bound=0.2)
    td = env.reset()
    for _ in range(5):
        td[keys.ACTION] = torch.full((1, 12), 5.0 * sign)
        td = env.step(td)
        assert torch.all(td[keys.ACTION] == 5.0 * sign)  # the policy's action is kept as given
        expected = torch.clamp(td[keys.Q_REF] + 0.2 * sign, LOWER, UPPER)
        q_cmd = td["next", keys.Q_CMD]
        torch.testing.assert_close(q_cmd[:, ~STUCK], expected[:, ~STUCK], rtol=0.0, atol=1e-6)
        td = step_mdp(td)


def test_set_reference_leg_for_every_robot(build):
    env = build(num_envs=2)
    env.reset()
    rag = residual(env)
    assert rag.reference_legs == ["FL", "FL"]
    rag.set_reference_leg("HR")
    assert rag.reference_legs == ["HR", "HR"]
    with pytest.raises(ValueError, match="FL, FR, HL, HR"):
        rag.set_reference_leg("XX")


def test_set_reference_leg_for_one_robot(build):
    env = build(num_envs=2, ref_leg="FL")
    rag = residual(env)
    td = env.reset()
    torch.testing.assert_close(td[keys.Q_REF][0], td[keys.Q_REF][1])
    rag.set_reference_leg("FR", index=1)
    assert rag.reference_legs == ["FL", "FR"]
    td = env.reset()
    # Robot 1 now follows a FR-referenced gait, robot 0 still the FL one.
    for i, leg in enumerate(["FL", "FR"]):
        expected = torch.as_tensor(make_gait(ROBOT, SHORT, ref_leg=leg).command(), dtype=torch.float32)
        torch.testing.assert_close(td[keys.Q_REF][i], expected)
    assert not torch.allclose(td[keys.Q_REF][0], td[keys.Q_REF][1])
