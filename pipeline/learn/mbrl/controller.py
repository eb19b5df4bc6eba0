"""The MPC controller of the model-based baselines, for ``run_episodes``: at each step it
adapts the model to each robot's last M transitions, plans with TorchRL's ``CEMPlanner``
over the adapted model, and applies the first action.

It reads only what the robot observes (``OBSERVED``: its noisy state and the RAG's
reference command, which its own gait generator computes) and never the env: the true
fault (``fault_kind``, ``fault_value``, ``task_id``, or ``q_cmd``, which shows a locked
joint's held angle) stays out of its reach, in training and at test time.
"""

from __future__ import annotations

import warnings

import torch
from tensordict import TensorDict

from pipeline.learn.mbrl.learners import S_NEXT, A, Learner, S
from pipeline.learn.mbrl.planning import LearnedModelEnv, make_planner, plan_state, planning_input
from pipeline.world import keys

OBSERVED = (keys.OBSERVATION_ACTOR, keys.Q_REF)


class MPCController:
    """``random=True``: uniform residuals in the bound instead of planning (the first round
    of data collection, before any model exists). ``record=True`` keeps each robot's
    transitions up to its episode's end (``episodes()``)."""

    name = "mpc"

    def __init__(self, learner: Learner, *, bound: float, target_vel, history: int, horizon: int,
                 candidates: int, iterations: int, top_k: int, random: bool = False,
                 record: bool = False, seed: int = 0):
        self.learner, self.bound, self.history = learner, bound, history
        self.random, self.record = random, record
        self.target_vel = torch.as_tensor(target_vel, dtype=torch.float32)
        env = LearnedModelEnv(learner.transition, cond_dim=learner.cond_dim)
        self.planner = make_planner(env, horizon=horizon, candidates=candidates, iterations=iterations,
                                    top_k=top_k)
        self.generator = torch.Generator().manual_seed(seed)

    def reset(self, env) -> None:
        self.past: list[dict] = []
        self.recorded: list[dict] = []
        self.alive = None
        self._state = self._action = None

    def _history(self, n: int) -> dict:
        steps = self.past  # observe() keeps only the last M
        if not steps:
            return {S: torch.zeros(n, 0, self.learner.model.state_dim),
                    A: torch.zeros(n, 0, self.learner.model.action_dim),
                    S_NEXT: torch.zeros(n, 0, self.learner.model.state_dim)}
        return {k: torch.stack([step[k] for step in steps], 1) for k in (S, A, S_NEXT)}

    @torch.no_grad()
    def act(self, td):
        seen = td.select(*OBSERVED)
        state, n = plan_state(seen), seen.shape[0]
        if self.random:
            action = torch.rand(n, 12, generator=self.generator) * 2 - 1
        else:
            cond = self.learner.adapt(self._history(n))
            plan = planning_input(state, self.target_vel.expand(n, 2), cond)
            with warnings.catch_warnings():
                # Random shooting (one elite): CEMPlanner's std of one sample warns, unused.
                warnings.filterwarnings("ignore", message=r"std\(\): degrees of freedom")
                action = self.planner(plan)[keys.ACTION]
        self._state, self._action = state, action
        return td.set(keys.ACTION, self.bound * action)

    def observe(self, td, env) -> None:
        seen = td.select(*((keys.NEXT, k) for k in OBSERVED), (keys.NEXT, keys.DONE))
        step = {S: self._state, A: self._action, S_NEXT: plan_state(seen, (keys.NEXT,))}
        self.past.append(step)
        self.past = self.past[-self.history:]
        if self.record:
            alive = torch.ones(len(step[S]), dtype=torch.bool) if self.alive is None else self.alive
            self.recorded.append({**step, "alive": alive})
            self.alive = alive & ~seen[keys.NEXT, keys.DONE].reshape(-1)

    def episodes(self) -> list[TensorDict]:
        """Each robot's recorded transitions up to and including its first ``done``."""
        if not self.recorded:
            return []
        stacked = {k: torch.stack([r[k] for r in self.recorded], 1) for k in (S, A, S_NEXT, "alive")}
        out = []
        for i in range(stacked["alive"].shape[0]):
            steps = int(stacked["alive"][i].sum())
            out.append(TensorDict({k: stacked[k][i, :steps] for k in (S, A, S_NEXT)}, batch_size=[steps]))
        return out

    def summary(self) -> list[dict]:
        return []
