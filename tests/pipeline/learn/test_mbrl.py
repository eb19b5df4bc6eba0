"""The model-based baselines' parts: the planner, the three adaptations, and the controller's
blindness to the true fault."""

from __future__ import annotations

import warnings

import pytest
import torch
from tensordict import TensorDict

from pipeline.learn.mbrl.controller import MPCController
from pipeline.learn.mbrl.learners import S_NEXT, A, S, damage_features, make_learner
from pipeline.learn.mbrl.planning import (
    OBS_DIM,
    STATE_DIM,
    LearnedModelEnv,
    make_planner,
    planning_input,
    planning_reward,
)
from pipeline.world import keys

SMALL = dict(hidden=(32, 32), members=1, bound=0.15, inner_lr=0.01, gru_hidden=8, rollout_weight=0.0)


def _history(robots: int, steps: int, seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    s = torch.randn(robots, steps, STATE_DIM, generator=g)
    a = torch.rand(robots, steps, 12, generator=g) * 2 - 1
    return {S: s, A: a, S_NEXT: s + 0.1 * torch.randn(robots, steps, STATE_DIM, generator=g)}


class _VelocityFromAction(torch.nn.Module):
    """A known 'model': the body's forward speed becomes 0.4 * action[0], the rest stays."""

    def forward(self, state, action, cond):
        out = state.clone()
        out[..., 0] = 0.4 * action[..., 0]
        return out


def test_cem_over_a_model_env_finds_the_action_that_maximises_the_reward():
    # r1 = exp(-5 (0.3 - vx)^2) is a quadratic cost in log form, best at action[0] = 0.75.
    torch.manual_seed(0)
    env = LearnedModelEnv(_VelocityFromAction())
    planner = make_planner(env, horizon=1, candidates=200, iterations=4, top_k=20)
    state = torch.zeros(2, STATE_DIM)
    state[:, OBS_DIM - 4:OBS_DIM] = 1.0  # all four feet down
    action = planner(planning_input(state, torch.tensor([[0.3, 0.0]] * 2), None))[keys.ACTION]
    assert action[:, 0].sub(0.75).abs().max() < 0.05, action[:, 0]
    assert planning_reward(state, torch.tensor([0.3, 0.0]))[0, 0] == pytest.approx(0.5 + torch.exp(
        torch.tensor(-5 * 0.09)).item(), abs=1e-5)  # standing still: r2 = 1, r1 from the speed error


def test_grbal_one_inner_step_lowers_the_loss_on_its_adaptation_batch():
    torch.manual_seed(0)
    learner = make_learner("grbal", **SMALL)
    history = _history(3, 16)
    learner.fit_normalizer(*(history[k].reshape(-1, history[k].shape[-1]) for k in (S, A, S_NEXT)))
    learner.adapt(history)
    for r in range(3):
        rows = [history[k][r] for k in (S, A, S_NEXT)]
        before = learner.model.loss(*rows)
        after = learner.model.loss(*rows, params={k: v[r] for k, v in learner.adapted.items()})
        assert after < before


def test_grbal_meta_gradient_reaches_the_weights_through_the_inner_step():
    learner = make_learner("grbal", **SMALL)
    loss = learner.loss(_history(4, 8), past=4)
    loss.backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in learner.trainable_parameters())


def test_rebal_predictions_follow_its_recent_transitions():
    torch.manual_seed(0)
    learner = make_learner("rebal", **SMALL)
    state, action = torch.randn(2, STATE_DIM), torch.zeros(2, 12)
    first, same, other = _history(2, 8, seed=0), _history(2, 8, seed=0), _history(2, 8, seed=1)
    with torch.no_grad():
        p_first = learner.predict(state, action, first)
        assert torch.equal(p_first, learner.predict(state, action, same))
        assert not torch.allclose(p_first, learner.predict(state, action, other))


def test_fadm_damage_features_tell_a_stuck_joint_from_a_moving_one():
    steps = 16
    s = torch.zeros(1, steps, STATE_DIM)
    a = torch.zeros(1, steps, 12)
    s[0, :, OBS_DIM:] = torch.linspace(-0.5, 0.5, steps)[:, None]  # the reference sweeps every joint
    s_next = torch.zeros(1, steps, STATE_DIM)
    s_next[0, :, 9:21] = s[0, :, OBS_DIM:]  # joints follow their command ...
    s_next[0, :, 21:33] = 1.0
    s_next[0, :, 9 + 4] = 0.2  # ... except joint 4, held at 0.2 rad
    s_next[0, :, 21 + 4] = 0.0
    features = damage_features(s, a, s_next, bound=0.15)[0]
    error, speed = features[:12], features[12:]
    assert error.argmax() == 4 and error[4] > 0.2 and error[[i for i in range(12) if i != 4]].max() < 1e-6
    assert speed.argmin() == 4 and speed[4] == 0


def _observed_td(fault_value: float) -> TensorDict:
    g = torch.Generator().manual_seed(0)
    td = TensorDict({keys.OBSERVATION_ACTOR: torch.randn(2, OBS_DIM, generator=g),
                     keys.Q_REF: torch.randn(2, 12, generator=g),
                     keys.OBSERVATION: torch.randn(2, OBS_DIM, generator=g)}, batch_size=[2])
    # What the env also carries: the true fault, and q_cmd (a locked joint's held angle).
    td[keys.FAULT_KIND] = torch.full((2, 12), 1 if fault_value else 0)
    td[keys.FAULT_VALUE] = torch.full((2, 12), fault_value)
    td[keys.TASK_ID] = torch.full((2, 1), int(10 * fault_value))
    td[keys.Q_CMD] = td[keys.Q_REF] + fault_value
    return td


@pytest.mark.parametrize("kind", ["fadm", "grbal", "rebal"])
def test_the_controller_cannot_read_the_true_fault(kind):
    """Two robots that observe the same but carry different faults get the same actions, at
    the first step and after transitions that differ only in fault keys; the controller is
    never handed the env (``None``) and still runs."""
    actions = []
    for fault_value in (0.0, 0.7):
        torch.manual_seed(0)
        learner = make_learner(kind, **{**SMALL, "members": 2 if kind == "fadm" else 1})
        controller = MPCController(learner, bound=0.15, target_vel=(0.5, 0.0), history=4, horizon=2,
                                   candidates=8, iterations=2, top_k=2)
        controller.reset(None)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for _ in range(3):
                td = controller.act(_observed_td(fault_value))
                td["next"] = _observed_td(fault_value).set(keys.DONE, torch.zeros(2, 1, dtype=torch.bool))
                controller.observe(td, None)
                actions.append(td[keys.ACTION].clone())
    healthy, faulty = actions[:3], actions[3:]
    for x, y in zip(healthy, faulty):
        assert torch.equal(x, y)


def test_recorded_episodes_end_at_each_robots_first_done():
    learner = make_learner("grbal", **SMALL)
    controller = MPCController(learner, bound=0.15, target_vel=(0.5, 0.0), history=4, horizon=1,
                               candidates=4, iterations=1, top_k=1, random=True, record=True)
    controller.reset(None)
    for step in range(5):
        td = controller.act(_observed_td(0.0))
        done = torch.tensor([[step == 1], [False]])
        td["next"] = _observed_td(0.0).set(keys.DONE, done)
        controller.observe(td, None)
        assert td[keys.ACTION].abs().max() <= 0.15  # random residuals inside the bound
    lengths = [e.shape[0] for e in controller.episodes()]
    assert lengths == [2, 5]
