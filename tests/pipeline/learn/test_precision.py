"""bf16 autocast in the gradient step: parameters, gradients and Adam's state stay float32, and
the losses stay close to float32's on the same batch."""

import pytest
import torch

from pipeline.benchmarks.limit import QUICK, quick_batch
from pipeline.learn.agent import Agent
from pipeline.learn.meta_sac import MetaSACLoss
from pipeline.learn.precision import autocast
from pipeline.learn.update import make_optimizer, make_update_step


def _step(precision: str):
    torch.manual_seed(0)
    agent = Agent(QUICK)
    loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                       recognizer=agent.recognizer, recognizer_trains_encoder=True)
    optimizer = make_optimizer(loss, agent.actor, lr=3e-4, actor_lr=1e-4, adam="fused")
    step = make_update_step(loss, optimizer, loss.target_updater(5e-3), precision=precision)
    return agent, loss, optimizer, step


def test_bf16_keeps_parameters_gradients_and_adam_state_float32():
    agent, loss, optimizer, step = _step("bf16")
    td, context, legs, extra = quick_batch(tasks=2, batch=16, context=8, recognizer_per_task=2)
    before = [p.detach().clone() for p in loss.parameters()]
    step(td, context, legs, **extra)
    params = list(loss.parameters())
    assert all(p.dtype == torch.float32 for p in params)
    assert all(p.grad is None or p.grad.dtype == torch.float32 for p in params)
    state = [v for s in optimizer.state.values() for v in s.values()
             if torch.is_tensor(v) and v.is_floating_point()]
    assert state and all(v.dtype == torch.float32 for v in state)
    assert all(b.dtype == torch.float32 for b in agent.buffers() if b.is_floating_point())
    moved = sum(not torch.equal(a, b.detach()) for a, b in zip(before, params))
    assert moved > len(params) // 2  # it learned


def test_bf16_losses_are_close_to_float32_on_the_same_batch():
    td, context, legs, extra = quick_batch(tasks=2, batch=32, context=8, recognizer_per_task=2)
    out = {}
    for precision in ("fp32", "bf16"):
        _, loss, _, _ = _step(precision)
        torch.manual_seed(1)
        with autocast(precision):
            out[precision] = loss(td, context, legs, **extra)
    for key in ("loss_qvalue", "loss_actor", "loss_value", "loss_kl", "loss_recognizer"):
        a, b = float(out["fp32"][key].detach()), float(out["bf16"][key].detach())
        assert b == pytest.approx(a, rel=0.05, abs=1e-3), key
        assert out["bf16"][key].dtype == torch.float32, key


def test_an_unknown_precision_names_the_valid_ones():
    with pytest.raises(ValueError, match="unknown precision 'fp16'; valid: fp32, bf16"):
        autocast("fp16")
