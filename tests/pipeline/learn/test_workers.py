"""Collection in worker processes: the worker's round policy, routing to per-task buffers, and the
same keys and shapes as the single-process loop."""

from __future__ import annotations

import functools

import pytest
import torch
from tensordict import TensorDict
from torch import nn

from pipeline.envs.stack import env_for_share
from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.buffers import TaskBuffers
from pipeline.learn.collection import make_rounds
from pipeline.learn.workers import RoundLatent, chunks
from pipeline.world import keys
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import FORWARD_TASKS
from pipeline.world.robots import JOINT_NAMES, make_robot
from pipeline.world.sim import SimConfig

SMALL = AgentConfig(encoder_hidden=(16,), recognizer_hidden=(16,), actor_hidden=(16,), critic_hidden=(16,))
TASKS = list(FORWARD_TASKS[:4])  # FL_hip, FL_knee, FR_hip, FR_knee
LEGS = ["HL", "HL", "HR", "HR"]
STEPS = 5


def test_chunks_are_equal_contiguous_shares():
    assert chunks(4, 2) == [range(0, 2), range(2, 4)]
    assert chunks(12, 3)[2] == range(8, 12)
    with pytest.raises(ValueError):
        chunks(4, 3)


class EchoEncoder(nn.Module):
    """loc = the mean of the context's first column, var ~ 0; keeps what it was given."""

    def __init__(self):
        super().__init__()
        self.seen = []

    def forward(self, context):
        self.seen.append(context.clone())
        loc = context[..., :1].mean(-2).expand(*context.shape[:-2], 2)
        return loc, torch.full_like(loc, 1e-12)


def _step(latent, step, value, n=2):
    td = TensorDict({keys.ROUND_STEP: torch.full((n, 1), step),
                     keys.LAST_TRANSITION: torch.full((n, 3), float(value)),
                     keys.ROBOT: torch.arange(n)[:, None]}, [n])
    return latent(td)


def test_round_latent_prior_then_posterior_of_the_prior_phase_only():
    encoder = EchoEncoder()
    latent = RoundLatent(encoder, latent_dim=2, steps_per_phase=STEPS, context_batch_size=8)
    latent.level.fill_(3)
    zs = []
    for t in range(2 * STEPS + 1):
        # the transition a step publishes is its predecessor's: tag it with its index t - 1
        out = _step(latent, t % (2 * STEPS), t - 1)
        zs.append(out[keys.Z])
        assert out[keys.CURRICULUM_LEVEL].tolist() == [[3], [3]]
    prior, posterior, next_prior = zs[0], zs[STEPS], zs[2 * STEPS]
    assert all(torch.equal(z, prior) for z in zs[:STEPS]) and prior.abs().sum() > 0
    assert all(torch.equal(z, posterior) for z in zs[STEPS:2 * STEPS])
    assert not torch.equal(next_prior, prior)  # a new round draws a new prior z
    (context,) = encoder.seen
    assert context.shape == (2, 8, 3)
    # sampled with replacement from the prior phase's transitions 0 .. STEPS - 1, nothing later
    assert set(context.unique().tolist()) <= set(range(STEPS))
    assert torch.allclose(posterior, context[:, :, :1].mean(1).expand(2, 2), atol=1e-5)


@pytest.mark.parametrize("context_phases", ["both", "prior"])
def test_round_latent_step_draws_from_the_round_so_far(context_phases):
    encoder = EchoEncoder()
    latent = RoundLatent(encoder, latent_dim=2, steps_per_phase=STEPS, context_batch_size=8,
                         latent_draw="step", context_phases=context_phases)
    zs = [_step(latent, t, t - 1)[keys.Z] for t in range(2 * STEPS)]
    assert len(encoder.seen) == 2 * STEPS - 1  # a posterior at every step after the first
    assert all(not torch.equal(a, b) for a, b in zip(zs[1:], zs[2:]))  # z moves as C_i grows
    for t, context in enumerate(encoder.seen, start=1):
        held = t if context_phases == "both" else min(t, STEPS)
        assert set(context.unique().tolist()) <= set(range(held)), t  # nothing C_i does not hold yet
    assert torch.allclose(zs[1], torch.zeros(2, 2), atol=1e-4)  # step 1 reads transition 0, tagged 0


def test_prior_only_context_keeps_the_posterior_phase_out_of_c_i():
    """WorkerRounds.collect with context_phases prior: B_i gets the whole round, C_i its prior phase."""
    from pipeline.learn.workers import WorkerRounds

    source = WorkerRounds.__new__(WorkerRounds)  # the routing alone, without worker processes
    source.kind = "multiprocess"
    source.latent = RoundLatent(EchoEncoder(), latent_dim=2, steps_per_phase=STEPS, context_batch_size=4,
                                context_phases="prior")
    steps = torch.arange(2 * STEPS, dtype=torch.float32)[None, :, None].expand(2, -1, 1)
    data = TensorDict({keys.OBSERVATION: steps.expand(2, -1, 37).clone(),
                       keys.OBSERVATION_ACTOR: steps.expand(2, -1, 37).clone(),
                       keys.ACTION: torch.zeros(2, 2 * STEPS, 12),
                       keys.ROBOT: torch.tensor([[1], [0]]).expand(2, 2 * STEPS),
                       keys.NEXT: {keys.OBSERVATION: torch.zeros(2, 2 * STEPS, 37),
                                   keys.OBSERVATION_ACTOR: torch.zeros(2, 2 * STEPS, 37),
                                   keys.REWARD: torch.zeros(2, 2 * STEPS, 1),
                                   keys.DONE: torch.zeros(2, 2 * STEPS, 1, dtype=torch.bool),
                                   keys.TERMINATED: torch.zeros(2, 2 * STEPS, 1, dtype=torch.bool)}},
                      [2, 2 * STEPS])
    source._batches = iter([data])
    buffers = TaskBuffers(2, capacity=100, context_capacity=4 * STEPS, batch_size=2, context_batch_size=2)
    frames, posterior, robots = source.collect(buffers)
    assert (frames, robots, posterior.shape[1]) == (4 * STEPS, [1, 0], STEPS)
    for task in range(2):
        assert len(buffers.replay[task]) == 2 * STEPS and len(buffers.context[task]) == STEPS
        held = buffers.context[task].storage[:STEPS][keys.CONTEXT][:, 0]  # s's first entry: the step
        assert held.tolist() == list(range(STEPS))


def test_round_latent_without_context_keeps_z_zero():
    latent = RoundLatent(EchoEncoder(), latent_dim=2, steps_per_phase=STEPS, context_batch_size=4,
                         use_context=False)
    for t in range(2 * STEPS):
        assert _step(latent, t, t)[keys.Z].abs().sum() == 0


def _source(kind, workers=1):
    torch.manual_seed(0)
    config = EnvConfig(sim=SimConfig(settle_time=0.05), episode_seconds=1.0)
    share = functools.partial(env_for_share, robot=make_robot("a1"), config=config, tasks=TASKS, per_env=True,
                              ref_legs=LEGS, seed=0, level=0)
    agent = Agent(SMALL)
    buffers = TaskBuffers(4, capacity=200, context_capacity=2 * STEPS, batch_size=4, context_batch_size=4)
    source = make_rounds(kind, share, agent, num_robots=4, num_workers=workers, steps_per_phase=STEPS,
                         context_batch_size=4, use_context=True, ref_legs=LEGS)
    return source, buffers


def _joint_velocity(obs: torch.Tensor, joint: str) -> torch.Tensor:
    start = 0
    for name, size in keys.STATE_LAYOUT:
        if name == keys.JOINT_VEL:
            return obs[..., start + JOINT_NAMES.index(joint)]
        start += size
    raise AssertionError("no joint velocity in the state layout")


@pytest.fixture(scope="module")
def collected():
    out = {}
    for kind, workers in (("sync", 1), ("multiprocess", 2)):
        source, buffers = _source(kind, workers)
        try:
            rounds = [0] * 4
            for _ in range(20):  # async workers finish in any order: until every robot has 2 rounds
                frames, data, robots = source.collect(buffers)
                for robot in robots:
                    rounds[robot] += 1
                source.publish()
                if min(rounds) >= 2:
                    break
        finally:
            source.shutdown()
        out[kind] = (buffers, rounds, frames, data)
    return out


def test_workers_fill_the_same_buffers_as_sync(collected):
    sync, workers = collected["sync"][0], collected["multiprocess"][0]
    rounds = collected["multiprocess"][1]
    assert collected["sync"][1] == [2, 2, 2, 2] and min(rounds) >= 2
    assert rounds[0] == rounds[1] and rounds[2] == rounds[3]  # a worker's robots collect together
    for task in range(4):
        a, b = sync.replay[task], workers.replay[task]
        assert len(a) == 2 * 2 * STEPS and len(b) == rounds[task] * 2 * STEPS
        assert set(a.storage[:len(a)].keys(True, True)) == set(b.storage[:len(b)].keys(True, True))
        for key in a.storage[:1].keys(True, True):  # same entries; a fast worker may hold a round more
            assert a.storage[:len(a)][key].shape[1:] == b.storage[:len(b)][key].shape[1:], key
            assert b.storage[:len(b)][key].shape[0] == len(b), key
        # C_i holds this task's latest round only (emptied at the round's start)
        assert len(sync.context[task]) == len(workers.context[task]) == 2 * STEPS


def test_workers_route_each_robot_to_its_own_tasks_buffers(collected):
    """Robot i runs task i: in B_i, and only there, task i's joint never moves (it is stuck)."""
    buffers = collected["multiprocess"][0]
    for task, joint in enumerate(TASKS):
        for other in range(4):
            obs = buffers.replay[other].storage[:len(buffers.replay[other])][keys.NEXT, keys.OBSERVATION]
            speed = float(_joint_velocity(obs, joint).abs().mean())  # rad/s; a fall jolts even a locked joint
            assert (speed < 0.05) if other == task else (speed > 0.5), (joint, other, speed)


def test_worker_rounds_follow_the_learners_level_and_weights():
    source, buffers = _source("multiprocess", 1)
    try:
        source.collect(buffers)
        source.set_level(4)
        with torch.no_grad():  # the learner's actor now asks for the largest residual everywhere
            for p in source.policy.parameters():
                p.zero_()
            last = [m for m in source.policy.modules() if isinstance(m, nn.Linear)][-1]
            last.bias[:12].fill_(100.0)  # the loc half of the Gaussian's parameters
        source.publish()
        levels, saturated = set(), False
        for _ in range(3):  # the round in flight may still carry the old state; later ones the new
            _, data, _ = source.collect(buffers)
            levels |= set(data[keys.CURRICULUM_LEVEL].unique().tolist())
            saturated |= bool((data[keys.ACTION] > 0.99 * SMALL.residual_bound).all())
        assert 4 in levels and saturated
    finally:
        source.shutdown()


def test_worker_idle_says_when_the_next_round_waits_in_the_queue():
    import time

    source, buffers = _source("multiprocess", 1)
    try:
        source.collect(buffers)  # the worker starts the next round now
        deadline = time.monotonic() + 60
        while not source.worker_idle() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert source.worker_idle()  # its round is in: its core is free until the learner takes it
        source.collect(buffers)
    finally:
        source.shutdown()
    sync, _ = _source("sync", 1)
    try:
        assert not sync.worker_idle()
    finally:
        sync.shutdown()
