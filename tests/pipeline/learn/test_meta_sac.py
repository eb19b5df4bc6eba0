"""The meta-SAC loss: gradient routing, target update, buffers that keep tasks apart, adaptation."""

import pytest
import torch
from tensordict import TensorDict

from pipeline.evaluation.episodes import run_episodes
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.buffers import TaskBuffers, transition_dim
from pipeline.learn.meta_sac import MetaSACLoss, total_loss
from pipeline.world import keys
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import parse_stuck
from pipeline.world.robots import make_robot
from pipeline.world.sim import SimConfig

T, B, C = 2, 8, 6
SMALL = AgentConfig(encoder_hidden=(16,), recognizer_hidden=(16,), actor_hidden=(16,), critic_hidden=(16,))


def _batch(tasks=T, size=B, fill=None):
    def x(*shape):
        return torch.full(shape, float(fill)) if fill is not None else torch.randn(*shape)
    return TensorDict({
        "observation": x(tasks, size, 37), "observation_actor": x(tasks, size, 37),
        "action": x(tasks, size, 12).clamp(-0.29, 0.29),
        "next": {"observation": x(tasks, size, 37), "observation_actor": x(tasks, size, 37),
                 "reward": x(tasks, size, 1), "done": torch.zeros(tasks, size, 1, dtype=torch.bool),
                 "terminated": torch.zeros(tasks, size, 1, dtype=torch.bool)}}, [tasks, size])


def _loss(**ensemble):
    torch.manual_seed(0)
    agent = Agent(SMALL)
    loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                       recognizer=agent.recognizer, **ensemble)
    return agent, loss


def _grads(module):
    return [p.grad for p in module.parameters()]


@pytest.mark.parametrize("ensemble", [{}, {"critic": "ensemble_v", "num_qvalue_nets": 10}],
                         ids=["meta_sac", "meta_redq"])
def test_gradient_routing(ensemble):
    agent, loss = _loss(**ensemble)
    out = loss(_batch(), torch.randn(T, C, transition_dim()), torch.tensor([0, 1]))
    out["loss_actor"].backward(retain_graph=True)
    assert all(g is None or g.abs().sum() == 0 for g in _grads(agent.encoder))  # actor: z detached
    assert any(g is not None and g.abs().sum() > 0 for g in _grads(agent.actor))
    agent.zero_grad()
    (out["loss_value"] + out["loss_recognizer"]).backward(retain_graph=True)
    assert all(g is None or g.abs().sum() == 0 for g in _grads(agent.encoder))
    agent.zero_grad()
    out["loss_qvalue"].backward(retain_graph=True)  # the critic trains the encoder (eq. 2)
    assert any(g is not None and g.abs().sum() > 0 for g in _grads(agent.encoder))
    assert all(g is None or g.abs().sum() == 0 for g in _grads(agent.actor))
    agent.zero_grad()
    out["loss_kl"].backward()
    assert any(g is not None and g.abs().sum() > 0 for g in _grads(agent.encoder))


def _value_losses(loss, calls: int = 6) -> set[float]:
    batch, context, legs = _batch(), torch.randn(T, C, transition_dim()), torch.tensor([0, 1])
    out = set()
    for _ in range(calls):
        torch.manual_seed(1)  # the same z and actions every call: only the critic subset may vary
        out.add(round(float(loss(batch, context, legs)["loss_value"].detach()), 6))
    return out


def test_meta_redq_has_ten_critics_and_a_fresh_target_subset_each_step():
    _, loss = _loss(critic="ensemble_v", num_qvalue_nets=10)
    assert loss.sac.qvalue_network_params.batch_size == torch.Size([10])
    assert len(_value_losses(loss)) > 1  # V's target: the minimum over a fresh 2 of the 10
    _, every = _loss(critic="ensemble_v", num_qvalue_nets=2)
    assert len(_value_losses(every)) == 1  # a subset of 2 of 2 is always both


def test_update_changes_weights_and_target_follows_slowly():
    agent, loss = _loss()
    updater = loss.target_updater(0.5)
    optim = torch.optim.Adam(loss.parameters(), lr=1e-2)
    target_before = loss.sac.target_value_network_params.clone()
    actor_before = [p.clone() for p in agent.actor.parameters()]
    out = loss(_batch(), torch.randn(T, C, transition_dim()), torch.tensor([0, 1]))
    optim.zero_grad()
    total_loss(out).backward()
    optim.step()
    updater.step()
    assert any(not torch.equal(a, b) for a, b in zip(actor_before, agent.actor.parameters()))
    diff = loss.sac.target_value_network_params - target_before
    assert sum(float(v.abs().sum()) for v in diff.values(True, True)) > 0


def test_buffers_keep_tasks_apart():
    buffers = TaskBuffers(2, capacity=50, context_capacity=10, batch_size=4, context_batch_size=3)
    buffers.extend(0, _batch(1, 12, fill=0.0)[0])
    buffers.extend(1, _batch(1, 12, fill=1.0)[0])
    batch, context = buffers.sample()
    assert batch.shape == (2, 4) and context.shape == (2, 3, transition_dim())
    assert (batch[0]["observation"] == 0).all() and (batch[1]["observation"] == 1).all()
    assert (context[0] == 0).all() and (context[1, :, :37] == 1).all()  # s of (s, a, r, s')
    buffers.start_round(0)  # emptying C_0 leaves C_1 and both replay buffers alone
    assert len(buffers.context[0]) == 0 and len(buffers.context[1]) == 10
    assert len(buffers.replay[0]) == 12 and not buffers.ready(1)
    assert buffers.context[1].sample()[keys.CONTEXT].shape == (3, transition_dim())


def test_adaptation_runs_with_untrained_weights():
    torch.manual_seed(0)
    agent = Agent(SMALL)
    config = EnvConfig(sim=SimConfig(settle_time=0.05), episode_seconds=0.5)
    faults = [parse_stuck(["FL_knee=1.8"]), parse_stuck(["HR_hip=-1.2"])]
    controller = Adaptive(agent, adapt_steps=5, true_legs=["FL", "HR"])
    results = run_episodes(make_robot("a1"), faults, config, controller=controller)
    for (_, metrics), true in zip(results, ["FL", "HR"]):
        adaptation = metrics["adaptation"]
        assert adaptation["true_leg"] == true and adaptation["predicted_leg"] in ("FL", "FR", "HL", "HR")
        assert adaptation["reference_leg"] != adaptation["predicted_leg"]  # an uninjured leg by belief
        assert 0.0 <= metrics["MELV"] <= 1.0


def test_buffer_state_round_trip_keeps_data_and_cursor():
    buffers = TaskBuffers(2, capacity=10, context_capacity=5, batch_size=4, context_batch_size=2)
    buffers.extend(0, _batch(1, 12, fill=0.0)[0])  # wraps around: 12 into 10
    buffers.extend(1, _batch(1, 3, fill=1.0)[0])
    state = buffers.state_dict()
    assert state["replay"][0]["data"].shape == (10,)  # the filled part only, not the capacity
    restored = TaskBuffers(2, capacity=10, context_capacity=5, batch_size=4, context_batch_size=2)
    restored.load_state_dict(state)
    assert [len(b) for b in restored.replay] == [10, 3] and [len(c) for c in restored.context] == [5, 3]
    assert restored.replay[0]._writer._cursor == buffers.replay[0]._writer._cursor == 2
    kept, original = restored.replay[1].storage[:3], buffers.replay[1].storage[:3]
    assert torch.equal(kept["observation"], original["observation"])


def test_q_loss_is_eq4_with_both_nets_on_the_whole_batch():
    agent, loss = _loss()
    batch = _batch(1, B)[0]
    batch["next", "terminated"][:2] = True  # V_target(s') must not count after a fall
    z = torch.randn(B, SMALL.latent_dim)
    batch.set("z", z)
    batch.set(("next", "z"), z)
    got, _ = loss.sac.qvalue_loss(batch)
    with torch.no_grad():
        with loss.sac.target_value_network_params.to_module(agent.value):
            v_next = agent.value.module(batch["next", "observation"], z).squeeze(-1)
        alive = (~batch["next", "terminated"]).squeeze(-1).float()
        target = batch["next", "reward"].squeeze(-1) + loss.sac.gamma * alive * v_next
        errors = []
        for i in range(2):  # the twin Q nets, each regressed on all B samples
            with loss.sac.qvalue_network_params[i].to_module(agent.qvalue):
                q = agent.qvalue.module(batch["observation"], batch["action"], z).squeeze(-1)
            errors.append((q - target).pow(2).mean())
    assert torch.allclose(got, sum(errors) / 2, atol=1e-6)
    assert not torch.allclose(errors[0], errors[1])  # two different nets, not one counted twice


def test_recognizer_trains_the_encoder_only_when_asked():
    torch.manual_seed(0)
    agent = Agent(SMALL)
    loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                       recognizer=agent.recognizer, recognizer_trains_encoder=True)
    out = loss(_batch(), torch.randn(T, C, transition_dim()), torch.tensor([0, 1]))
    out["loss_recognizer"].backward(retain_graph=True)
    assert any(g is not None and g.abs().sum() > 0 for g in _grads(agent.encoder))
    agent.zero_grad()
    (out["loss_actor"] + out["loss_value"]).backward()  # the actor and V still see z detached
    assert all(g is None or g.abs().sum() == 0 for g in _grads(agent.encoder))


def test_without_context_z_is_zero_and_the_encoder_gets_nothing():
    torch.manual_seed(0)
    agent = Agent(SMALL)
    loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                       recognizer=agent.recognizer, use_context=False)
    out = loss(_batch(), torch.randn(T, C, transition_dim()), torch.tensor([0, 1]))
    total_loss(out).backward()
    assert all(g is None for g in _grads(agent.encoder)) and float(out["loss_kl"]) == 0.0
    assert any(g is not None and g.abs().sum() > 0 for g in _grads(agent.actor))


@pytest.mark.parametrize("ensemble", [{}, {"critic": "ensemble_v", "num_qvalue_nets": 10}],
                         ids=["meta_sac", "meta_redq"])
def test_pearl_reductions_sum_the_q_nets_and_the_tasks_kl(ensemble):
    batch, context, legs = _batch(tasks=3), torch.randn(3, C, transition_dim()), torch.tensor([0, 1, 2])
    out = {}
    for kind in ("mean", "pearl"):
        _, loss = _loss(kl_weight=0.1, loss_reductions=kind, **ensemble)
        torch.manual_seed(1)
        out[kind] = loss(batch, context, legs)
    nets = ensemble.get("num_qvalue_nets", 2)
    assert torch.allclose(out["pearl"]["loss_qvalue"], nets * out["mean"]["loss_qvalue"])
    assert torch.allclose(out["pearl"]["loss_kl"], 3 * out["mean"]["loss_kl"])
    assert out["mean"]["loss_kl"] > 0
    for key in ("loss_actor", "loss_value", "loss_recognizer", "kl"):  # only the two sums change
        assert torch.equal(out["pearl"][key], out["mean"][key])


def test_unknown_loss_reductions_is_refused():
    with pytest.raises(ValueError, match="valid: mean, pearl"):
        _loss(loss_reductions="sum")


def test_vmapped_critics_compute_the_looped_losses():
    batch, context, legs = _batch(), torch.randn(T, C, transition_dim()), torch.tensor([0, 1])
    out = {}
    for vmap in (False, True):
        _, loss = _loss(critic="ensemble_v", num_qvalue_nets=10, vmap_critics=vmap)
        torch.manual_seed(1)
        out[vmap] = loss(batch, context, legs)
    for key in ("loss_qvalue", "loss_actor", "loss_value"):
        assert torch.allclose(out[True][key], out[False][key], atol=1e-5), key


@pytest.mark.parametrize("ensemble", [{}, {"critic": "ensemble_v", "num_qvalue_nets": 4}])
def test_shared_passes_give_the_old_steps_losses_and_gradients(ensemble):
    """``reuse_passes`` (V's target from the actor loss's (loc, scale); one encoder pass for both
    kinds of context) against the step that ran each pass apart, on one batch and one seed."""
    torch.manual_seed(3)
    batch, context, legs = _batch(), torch.randn(T, C, transition_dim()), torch.tensor([0, 1])
    extra = {"recognizer_context": torch.randn(4, 10, transition_dim()),
             "recognizer_legs": torch.tensor([0, 1, 2, 3]), "recognizer_with_tasks": True}
    grads, values = {}, {}
    for reuse in (False, True):
        torch.manual_seed(0)
        agent = Agent(SMALL)
        loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                           recognizer=agent.recognizer, recognizer_trains_encoder=True, reuse_passes=reuse,
                           **ensemble)
        if ensemble:
            loss.sac.subset_generator.manual_seed(5)
        torch.manual_seed(1)
        out = loss(batch, context, legs, **extra)
        total_loss(out).backward()
        values[reuse] = {k: out[k].detach() for k in out.keys()}
        grads[reuse] = {n: p.grad.clone() for n, p in loss.named_parameters() if p.grad is not None}
    for k, v in values[False].items():
        assert torch.allclose(values[True][k], v, rtol=1e-5, atol=1e-6), k
    assert grads[True].keys() == grads[False].keys() and len(grads[True]) > 10
    for n, g in grads[False].items():
        assert torch.allclose(grads[True][n], g, rtol=1e-4, atol=1e-6), n
