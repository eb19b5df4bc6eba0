"""Algorithm 1's round rules: the schedule, the two draws of z, and the context drawn as the
context buffers' sampler draws it (so the sync loop's runs stay bit-identical)."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from pipeline.learn.buffers import TaskBuffers, context_vector, transition_dim
from pipeline.learn.round import Algorithm1Round
from pipeline.world import keys

ROBOTS, STEPS, CONTEXT = 3, 7, 5


def _round(use_context=True, **variant):
    return Algorithm1Round(latent_dim=4, steps_per_phase=STEPS, context_batch_size=CONTEXT,
                           use_context=use_context, **variant)


def _phase_batch() -> TensorDict:
    def x(*shape):
        return torch.randn(ROBOTS, STEPS, *shape)
    return TensorDict({
        keys.OBSERVATION: x(37), keys.OBSERVATION_ACTOR: x(37), keys.ACTION: x(12),
        keys.NEXT: {keys.OBSERVATION: x(37), keys.OBSERVATION_ACTOR: x(37), keys.REWARD: x(1),
                    keys.DONE: torch.zeros(ROBOTS, STEPS, 1, dtype=torch.bool),
                    keys.TERMINATED: torch.zeros(ROBOTS, STEPS, 1, dtype=torch.bool)}}, [ROBOTS, STEPS])


def test_schedule_prior_at_the_first_step_posterior_at_the_second_phase():
    rule = _round()
    assert rule.steps == 2 * STEPS
    assert [t for t in range(rule.steps) if rule.starts_prior(t)] == [0]
    assert [t for t in range(rule.steps) if rule.starts_posterior(t)] == [STEPS]
    without = _round(use_context=False)
    assert not any(without.starts_prior(t) or without.starts_posterior(t) for t in range(rule.steps))
    assert without.prior_z(ROBOTS).abs().sum() == 0


def test_step_draws_read_c_i_so_far():
    """Algorithm 1, line 7: a posterior draw at every step after the first, from the transitions
    C_i holds by then (with context_phases prior, never past the prior phase)."""
    both = _round(latent_draw="step")
    assert [t for t in range(both.steps) if both.starts_prior(t)] == [0]
    assert [t for t in range(both.steps) if both.starts_posterior(t)] == list(range(1, 2 * STEPS))
    assert [both.context_steps(t) for t in (1, STEPS, 2 * STEPS - 1)] == [1, STEPS, 2 * STEPS - 1]
    prior_only = _round(latent_draw="step", context_phases="prior")
    assert [prior_only.context_steps(t) for t in (1, STEPS, 2 * STEPS - 1)] == [1, STEPS, STEPS]
    assert both.context_keeps_posterior and not prior_only.context_keeps_posterior
    phase = _round()  # the default: the whole prior phase, at the second phase's first step
    assert phase.context_steps(STEPS) == STEPS
    with pytest.raises(ValueError, match="valid: phase, step"):
        _round(latent_draw="episode")


def test_context_draws_what_the_context_buffers_sampler_draws():
    """The sync loop drew its posterior context from C_i (TorchRL's RandomSampler, torch's
    stream, task after task); the round's rule must draw the same transitions."""
    batch = _phase_batch()
    buffers = TaskBuffers(ROBOTS, capacity=100, context_capacity=4 * STEPS, batch_size=2,
                          context_batch_size=CONTEXT)
    for robot in range(ROBOTS):
        buffers.start_round(robot)
        buffers.extend(robot, batch[robot])
    torch.manual_seed(3)
    from_buffers = buffers.sample_context()
    torch.manual_seed(3)
    from_rule = _round().context(context_vector(batch))
    assert from_rule.shape == (ROBOTS, CONTEXT, transition_dim())
    assert torch.equal(from_rule, from_buffers)


def test_context_comes_from_each_robots_own_prior_phase():
    prior_phase = torch.arange(ROBOTS)[:, None, None].expand(ROBOTS, STEPS, 2).float()
    context = _round().context(prior_phase, torch.Generator().manual_seed(0))
    for robot in range(ROBOTS):
        assert torch.all(context[robot] == robot)


def test_posterior_z_is_a_draw_around_the_encoders_mean():
    def encode(context):
        loc = context.mean((-2, -1))[:, None].expand(-1, 4)
        return loc, torch.full_like(loc, 1e-8)
    context = torch.full((ROBOTS, CONTEXT, 2), 2.0)
    z = _round().posterior_z(encode, context, torch.Generator().manual_seed(0))
    assert torch.allclose(z, torch.full((ROBOTS, 4), 2.0), atol=1e-3)
    wide = _round().posterior_z(lambda c: (torch.zeros(ROBOTS, 4), torch.ones(ROBOTS, 4)), context,
                                torch.Generator().manual_seed(0))
    assert wide.std() > 0.3  # the variance is used, not only the mean
