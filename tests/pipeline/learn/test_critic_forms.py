"""The critic forms of meta-SAC (pipeline/learn/critic_forms.py) on a tiny batch: where the target
bootstraps from, the ensemble's fresh subset, and the encoder's gradient path in every form."""

import pytest
import torch
from torchrl.objectives.sac import compute_rsample_log_prob

from pipeline.learn.agent import Agent
from pipeline.learn.buffers import transition_dim
from pipeline.learn.critic_forms import CRITIC_FORMS, critic_form, critic_nets
from pipeline.learn.meta_sac import MetaSACLoss, total_loss
from pipeline.world.errors import ConfigError
from tests.pipeline.learn.test_meta_sac import SMALL, C, T, _batch

NETS = {"twin_v": 2, "twin": 2, "ensemble_v": 6, "ensemble": 6}


def _loss(critic: str, seed: int = 0, **kwargs):
    torch.manual_seed(seed)
    agent = Agent(SMALL)
    loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                       recognizer=agent.recognizer, critic=critic, num_qvalue_nets=NETS[critic], **kwargs)
    return agent, loss


def _inputs():
    torch.manual_seed(7)
    return _batch(), torch.randn(T, C, transition_dim()), torch.tensor([0, 1])


def _q_loss(loss, inputs, seed: int = 1) -> float:
    torch.manual_seed(seed)  # the same z and actions on every call
    return float(loss(*inputs)["loss_qvalue"].detach())


def _shift(params) -> None:
    with torch.no_grad():
        for p in params.values(True, True):
            p.add_(0.5)


def test_every_form_is_named_once_and_bad_names_are_refused():
    assert set(CRITIC_FORMS) == set(NETS) and critic_form("twin_v").value_net
    with pytest.raises(ConfigError, match="valid choices: twin_v, twin, ensemble_v, ensemble"):
        critic_form("quad")
    assert critic_nets("twin", 10, 3) == (2, 2) and critic_nets("ensemble", 10, 3) == (10, 3)
    agent = Agent(SMALL)
    with pytest.raises(ValueError, match="has 2 Q nets"):
        MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                    recognizer=agent.recognizer, critic="twin", num_qvalue_nets=10)


@pytest.mark.parametrize("critic", list(CRITIC_FORMS))
def test_the_target_uses_v_exactly_when_the_form_says_so(critic):
    agent, loss = _loss(critic)
    form, inputs = critic_form(critic), _inputs()
    before = _q_loss(loss, inputs)
    assert ("loss_value" in loss(*inputs).keys()) == form.value_net
    value_params = {id(p) for p in agent.value.parameters()}
    assert any(id(p) in value_params for p in loss.parameters()) == form.value_net  # V trains only with V
    if form.value_net:
        _shift(loss.sac.target_value_network_params)  # V's target net moves the Q target
        assert _q_loss(loss, inputs) != pytest.approx(before, abs=1e-6)
    else:
        assert not hasattr(loss.sac, "value_network")  # TorchRL's SAC v2
        _shift(loss.sac.target_qvalue_network_params)  # the target Q nets do (SAC v2)
        assert _q_loss(loss, inputs) != pytest.approx(before, abs=1e-6)


@pytest.mark.parametrize("critic", ["twin", "ensemble"])
def test_without_v_the_target_is_the_soft_value_of_the_target_nets(critic):
    """r + gamma (min over the target nets in the subset of Q(s', a') - alpha log pi(a'|s')), with
    a' drawn from the actor at s' (no V anywhere)."""
    agent, loss = _loss(critic, alpha_init=0.3)
    _shift(loss.sac.target_qvalue_network_params)  # target nets apart from the online ones
    batch = _batch(1, 8)[0]
    z = torch.randn(8, SMALL.latent_dim)
    batch.set("z", z)
    batch.set(("next", "z"), z)
    torch.manual_seed(3)
    got = loss.sac._next_value(batch["next"])
    nets = loss.sac.last_subset.tolist() if critic == "ensemble" else [0, 1]
    assert len(nets) == 2
    torch.manual_seed(3)  # the same draw of a'
    dist = agent.actor.get_dist(batch["next"].copy())
    action, log_p = compute_rsample_log_prob(dist)
    qs = []
    for i in nets:
        with torch.no_grad(), loss.sac.target_qvalue_network_params[i].to_module(agent.qvalue):
            qs.append(agent.qvalue.module(batch["next", "observation"], action, z).squeeze(-1))
    want = torch.stack(qs).min(0)[0] - loss.sac._alpha * log_p
    assert torch.allclose(got, want, atol=1e-5)


@pytest.mark.parametrize("critic", ["ensemble_v", "ensemble"])
def test_the_subset_is_drawn_afresh_at_each_step(critic):
    _, loss = _loss(critic)
    inputs, subsets, values = _inputs(), set(), set()
    for _ in range(8):
        torch.manual_seed(1)  # only the subset's own stream moves
        out = loss(*inputs)
        subset = loss.sac.last_subset.tolist()
        assert len(subset) == 2 and len(set(subset)) == 2 and all(0 <= i < NETS[critic] for i in subset)
        subsets.add(tuple(sorted(subset)))
        values.add(round(float(out["loss_value" if critic == "ensemble_v" else "loss_qvalue"].detach()), 6))
    assert len(subsets) > 1 and len(values) > 1


@pytest.mark.parametrize("critic", list(CRITIC_FORMS))
def test_the_critic_loss_trains_the_encoder_in_every_form(critic):
    agent, loss = _loss(critic)
    out = loss(*_inputs())
    out["loss_qvalue"].backward(retain_graph=True)
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.encoder.parameters())
    assert all(p.grad is None or p.grad.abs().sum() == 0 for p in agent.actor.parameters())
    agent.zero_grad()
    out["loss_actor"].backward(retain_graph=True)  # the actor reads z detached in every form
    assert all(p.grad is None or p.grad.abs().sum() == 0 for p in agent.encoder.parameters())
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.actor.parameters())


@pytest.mark.parametrize("critic", ["twin", "ensemble"])
def test_without_v_the_target_q_nets_follow_slowly(critic):
    _, loss = _loss(critic)
    optimizer = torch.optim.Adam(loss.parameters(), lr=1e-2)
    updater = loss.target_updater(0.5)
    online, target = loss.sac.qvalue_network_params, loss.sac.target_qvalue_network_params
    assert all(torch.equal(a, b) for a, b in zip(online.values(True, True), target.values(True, True)))
    before = target.clone()
    total_loss(loss(*_inputs())).backward()
    optimizer.step()
    updater.step()
    def distance(x, y):
        return sum(float((a - b).abs().sum()) for a, b in zip(x.values(True, True), y.values(True, True)))

    moved, gap = distance(target, before), distance(online, target)
    assert moved > 0 and gap > 0  # halfway, not all the way
