"""Episodes of a controller on the batched TorchRL env, one robot per fault, with their records.


A controller has ``reset(env)``, ``act(td)``, ``observe(td, env)`` and ``summary()``;
``RefOnly`` is the RAG alone, ``pipeline.learn.adaptation.Adaptive`` a learned policy
with Algorithm 2.
"""

from __future__ import annotations

import numpy as np
import torch
from torchrl.envs.utils import step_mdp

from pipeline.envs.stack import find_rag, make_env
from pipeline.world import keys
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND
from pipeline.world.env_config import EnvConfig
from pipeline.world.episode import STEP_ARRAYS, episode_record
from pipeline.world.faults import Fault
from pipeline.world.robots import RobotSpec


class RefOnly:
    """The RAG alone: a zero residual (the paper's lower bound)."""

    name = "ref-only"

    def reset(self, env) -> None:
        pass

    def act(self, td):
        return td.set(keys.ACTION, torch.zeros(*td.batch_size, 12))

    def observe(self, td, env) -> None:
        pass

    def summary(self) -> list[dict]:
        return []


def run_episodes(robot: RobotSpec, faults: list[Fault], config: EnvConfig, *, ref_leg: str = "FL",
                 seed: int = 0, controller=None, residual: str = "joint",
                 residual_bound: float = DEFAULT_RESIDUAL_BOUND,
                 progress=None) -> list[tuple[dict[str, np.ndarray], dict]]:
    """One episode per fault, all robots stepped together in one batched env.

    ``controller`` has ``reset(env)``, ``act(td)``, ``observe(td, env)`` and
    ``summary()`` (a list with one dict per robot); without one, Ref-Only. A robot's
    episode ends at its first ``done``; the others go on. ``progress`` (a tqdm bar) advances
    by one per control step and by the steps left when every episode ended early.
    """
    # Why not ``env.rollout(..., break_when_any_done=False, break_when_all_done=True,
    # callback=...)``: it resets a robot whose episode ended while the others go on, and
    # that partial reset draws fresh observation noise for the whole batch, so the other
    # robots' episodes (and every committed evaluation figure) would change. Here a
    # finished robot is stepped on, unreset, and its steps after ``done`` are dropped.
    torch.manual_seed(seed)
    controller = controller or RefOnly()
    n = len(faults)
    env = make_env(robot, config, fault=list(faults), ref_leg=ref_leg, num_envs=n, seed=seed,
                   residual=residual, residual_bound=residual_bound)
    env.set_seed(seed)
    controller.reset(env)
    td, steps_td = env.reset(), []
    ended = torch.zeros(n, dtype=torch.bool)
    for step in range(config.max_steps):
        td = env.step(controller.act(td))
        controller.observe(td, env)
        steps_td.append(td)
        ended |= td[keys.NEXT, keys.DONE].reshape(n)
        if progress is not None:
            progress.update(1 if not ended.all() else config.max_steps - step)
        if ended.all():
            break
        td = step_mdp(td)
    rag = find_rag(env)
    legs = rag.reference_legs if rag is not None else [None] * n  # None: no RAG (NoRef)
    struck = [(sim.fault, sim.onset_step) for sim in env.base_env.sims]  # onset_step None: no onset
    env.close()
    history = torch.stack(steps_td, -1)
    summaries = controller.summary() or [{}] * n
    results = []
    for i in range(n):
        done = history[keys.NEXT, keys.DONE][i].reshape(-1)
        steps = int(done.nonzero()[0, 0]) + 1 if done.any() else done.numel()
        # A fault that struck mid-episode is recorded as it struck; otherwise (no onset, or the
        # episode ended before it) as asked.
        struck_fault, onset_step = struck[i]
        fault = struck_fault if onset_step is not None else faults[i]
        data, metrics = _episode(history[i, :steps], fault, config, onset_step)
        metrics["reference_leg"] = legs[i]
        if summaries[i]:
            metrics["adaptation"] = summaries[i]
        results.append((data, metrics))
    return results


def run_episode(robot: RobotSpec, fault: Fault, config: EnvConfig,
                **kwargs) -> tuple[dict[str, np.ndarray], dict]:
    """One robot, one episode (see ``run_episodes`` for the keyword arguments)."""
    return run_episodes(robot, [fault], config, **kwargs)[0]


def _episode(td, fault: Fault, config: EnvConfig,
             onset_step: int | None = None) -> tuple[dict[str, np.ndarray], dict]:
    """The rollout arrays and metrics of one robot's episode, ``td`` of shape [steps]."""
    nxt = td[keys.NEXT]
    arrays = {name: nxt[key].numpy() for name, key in STEP_ARRAYS.items()}
    arrays.update(q_ref=td[keys.Q_REF].numpy(), reward=nxt[keys.REWARD].numpy()[:, 0],
                  done=nxt[keys.DONE].numpy()[:, 0], terminated=nxt[keys.TERMINATED].numpy()[:, 0],
                  sim_unstable=nxt[keys.UNSTABLE].numpy()[:, 0])
    return episode_record(arrays, td[keys.BASE_POS][0].numpy(), fault, config, onset_step)
