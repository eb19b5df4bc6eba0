"""Ref+Oracle: z from the true fault (the privileged vector), in the env, the buffers, the loss and
the evaluation controller."""

import pytest
import torch

from pipeline.envs.stack import find_rag, make_env
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.buffers import TaskBuffers, transition_dim
from pipeline.learn.meta_sac import MetaSACLoss
from pipeline.world import keys
from pipeline.world.faults import fault_vector_dim, parse_faults, parse_stuck
from pipeline.world.robots import JOINT_NAMES, make_robot
from tests.pipeline.learn.test_meta_sac import SMALL, C, T, _batch

ORACLE = AgentConfig(**{**SMALL.__dict__, "latent_source": "oracle"})


def _oracle(seed: int = 0) -> Agent:
    torch.manual_seed(seed)
    return Agent(ORACLE)


def test_the_vector_names_each_joints_kind_and_value():
    fault = parse_faults(["FL_knee=stuck:1.2", "HR_hip=weak:0.4"])
    rows = fault.vector().reshape(12, -1)
    assert fault.vector().shape == (fault_vector_dim(),)
    knee, hip = JOINT_NAMES.index("FL_knee"), JOINT_NAMES.index("HR_hip")
    assert rows[knee, -1] == pytest.approx(1.2) and rows[knee, :-1].argmax() != 0
    assert rows[hip, -1] == pytest.approx(0.4)
    assert rows[hip, :-1].argmax() not in (0, rows[knee, :-1].argmax())  # another kind, another slot
    assert (rows[0, :-1].argmax(), rows[0, -1]) == (0, 0.0)  # a healthy joint: slot 0, no value


def test_swapping_two_robots_faults_swaps_their_latents_and_nothing_else_moves_them():
    agent, robot = _oracle(), make_robot("a1")
    a, b = parse_stuck(["FL_knee=1.2"]), parse_stuck(["HR_hip=-0.6"])
    latents, legs = [], []
    for faults in ([a, b], [b, a]):
        env = make_env(robot, fault=faults, num_envs=2)
        controller = Adaptive(agent, adapt_steps=5, use_context=False)
        controller.reset(env)
        td = env.reset()
        for _ in range(3):  # steps change the state, not z
            td = env.step(controller.act(td))
            controller.observe(td, env)
            td = td["next"]
        latents.append(controller.z.clone())
        legs.append(find_rag(env).reference_legs)
        env.close()
    first, swapped = latents
    assert not torch.allclose(first[0], first[1])
    assert torch.equal(swapped, first.flip(0))
    assert legs[0] == ["FR", "FL"]  # the oracle knows the leg: the RAG avoids each fault's


def test_the_privileged_env_writes_the_vector_and_the_buffers_keep_it():
    fault = parse_stuck(["FR_knee=2.0"])
    env = make_env(make_robot("a1"), fault=[fault], num_envs=1, privileged=True)
    td = env.rollout(3, break_when_any_done=False)
    env.close()
    assert torch.equal(td[keys.FAULT_VECTOR][0, 0], torch.from_numpy(fault.vector()))
    buffers = TaskBuffers(1, capacity=10, context_capacity=10, batch_size=2, context_batch_size=2)
    buffers.extend(0, td[0])
    batch, _ = buffers.sample()
    assert (batch[keys.FAULT_VECTOR] == torch.from_numpy(fault.vector())).all()
    assert keys.FAULT_VECTOR not in make_env(make_robot("a1"), num_envs=1).reset().keys()  # only if asked


def test_the_critic_trains_the_extrinsics_and_the_actor_reads_z_detached():
    agent = _oracle()
    loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                       recognizer=agent.recognizer, use_context=False, extrinsics=agent.extrinsics)
    batch = _batch()
    for key in (keys.FAULT_VECTOR, (keys.NEXT, keys.FAULT_VECTOR)):
        batch.set(key, torch.rand(*batch.shape, fault_vector_dim()))
    out = loss(batch, torch.randn(T, C, transition_dim()), torch.tensor([0, 1]))
    out["loss_actor"].backward(retain_graph=True)
    assert all(p.grad is None or p.grad.abs().sum() == 0 for p in agent.extrinsics.parameters())
    out["loss_qvalue"].backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.extrinsics.parameters())
    assert float(out["loss_recognizer"]) == 0.0 and float(out["loss_kl"]) == 0.0

