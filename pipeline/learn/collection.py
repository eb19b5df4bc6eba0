"""Collection for Algorithm 1: the z source, the TorchRL collector, routing a round to B_i and C_i.

``SyncRounds`` runs a round (``pipeline.learn.round``) in this process (the reference loop;
the tests' determinism checks use it); ``pipeline.learn.workers.WorkerRounds`` runs rounds in
worker processes or on Ray. Both offer ``collect(buffers)``, ``set_level``, ``publish``, ``worker_idle``
and ``shutdown``.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torchrl.collectors import Collector

from pipeline.envs.stack import find_rag, find_transform, set_reference_legs
from pipeline.learn.buffers import TaskBuffers, context_vector
from pipeline.learn.round import Algorithm1Round
from pipeline.world import keys
from transforms import FaultInjection


class ZSource(TensorDictModuleBase):
    """Writes each robot's current task latent into the tensordict (the policy's first stage)."""

    in_keys: list = []
    out_keys = [keys.Z]

    def __init__(self, num_envs: int, latent_dim: int):
        super().__init__()
        self.register_buffer("z", torch.zeros(num_envs, latent_dim))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict.set(keys.Z, self.z.clone())


def make_collector(env, policy, num_envs: int, steps: int) -> Collector:
    """A TorchRL collector yielding [num_envs, steps] batches; envs reset themselves when done."""
    return Collector(env, policy, frames_per_batch=num_envs * steps, total_frames=-1,
                     split_trajs=False, auto_register_policy_transforms=False)


def store_round(data: TensorDictBase, buffers: TaskBuffers, *, to_context: bool = True) -> None:
    """Split a [robots, steps] batch by task (robot i runs task i) into B_i (and C_i)."""
    for robot in range(data.shape[0]):
        buffers.extend(robot, data[robot], to_context=to_context)


class SyncRounds:
    """Algorithm 1's round (``pipeline.learn.round``) in this process, one phase batch after
    the other. With ``switch_prior`` the RAG's reference leg is FL during the prior phase and
    each robot's own (``ref_legs``) during the posterior phase.
    """

    def __init__(self, env, agent, policy=None, *, num_robots: int, steps: int, latent_dim: int,
                 use_context: bool,
                 context_batch_size: int, switch_prior: bool = False, ref_legs: list[str] | None = None,
                 context_phases: str = "both"):
        self.agent, self.n = agent, num_robots
        self.round = Algorithm1Round(latent_dim=latent_dim, steps_per_phase=steps,
                                     context_batch_size=context_batch_size, use_context=use_context,
                                     context_phases=context_phases)
        self.switch_prior, self.ref_legs = switch_prior, ref_legs
        self.curriculum, self.rag = find_transform(env, FaultInjection), find_rag(env)
        self.z_source = ZSource(num_robots, latent_dim)
        policy = TensorDictSequential(self.z_source, agent.actor if policy is None else policy)
        self.collector = make_collector(env, policy, num_robots, steps)
        self._batches = iter(self.collector)

    def set_level(self, level: int) -> None:
        self.curriculum.set_level(level)

    def collect(self, buffers: TaskBuffers) -> tuple[int, TensorDictBase, list[int]]:
        """(frames, the posterior phase for the round's statistics, its robots' indices)."""
        for task in range(self.n):  # Algorithm 1, line 4
            buffers.start_round(task)
        use_context = self.round.use_context
        if use_context:
            self.z_source.z.copy_(self.round.prior_z(self.n))
            if self.switch_prior:
                set_reference_legs(self.rag, ["FL"] * self.n)
        prior = next(self._batches)
        store_round(prior, buffers)
        if use_context:
            if self.switch_prior:
                set_reference_legs(self.rag, self.ref_legs)
            context = self.round.context(context_vector(prior))
            self.z_source.z.copy_(self.round.posterior_z(self.agent.posterior, context))
        data = next(self._batches)
        store_round(data, buffers, to_context=self.round.context_keeps_posterior)
        return prior.numel() + data.numel(), data, list(range(self.n))

    def publish(self) -> None:
        """Nothing to send: this process's policy is the learner's."""

    def worker_idle(self) -> bool:
        """No worker here: the learner has every thread it was given."""
        return False

    def shutdown(self) -> None:
        self.collector.shutdown()


def round_stats(data: TensorDictBase, task_names: list[str]) -> dict[str, float]:
    """Per-task means of r1 (MELV per step) and of the reward over one collection batch
    (row i is ``task_names[i]``'s robot)."""
    terms = data[keys.NEXT, keys.REWARD_TERMS]
    reward = data[keys.NEXT, keys.REWARD]
    out = {}
    for i, name in enumerate(task_names):
        out[f"task/{name}/MELV"] = float(terms[i, :, 0].mean())
        out[f"task/{name}/reward_per_step"] = float(reward[i].mean())
    out["train/reward_per_step"] = float(reward.mean())
    out["train/falls"] = float(data[keys.NEXT, keys.TERMINATED].sum())
    return out


COLLECTORS = ("sync", "multiprocess", "ray")
"""``sync``: this process, phase after phase (the reference); ``multiprocess``: TorchRL's
MultiAsyncCollector, rounds in worker processes while the learner updates; ``ray``: the
same on Ray actors (TorchRL's RayCollector), on a local instance or a cluster."""


def make_rounds(kind: str, make_share_env, agent, policy=None, *, num_robots: int, num_workers: int = 1,
                steps_per_phase: int, context_batch_size: int, use_context: bool,
                switch_prior: bool = False, ref_legs: list[str] | None = None,
                learner_threads: int = 1, seed: int = 0, ray_address: str | None = None,
                latent_draw: str = "phase", context_phases: str = "both"):
    """The round source of collector ``kind`` (one of ``COLLECTORS``); ``make_share_env(share)``
    builds the env of a ``range`` of robots; ``policy`` is what acts after the z source (an
    algorithm's exploration policy; None: the agent's sampling actor). ``latent_draw`` and ``context_phases``:
    ``pipeline.learn.round`` (``step`` needs workers: the sync loop runs phase by phase)."""
    latent_dim = agent.config.latent_dim
    if kind == "sync":
        if latent_draw != "phase":
            raise ValueError(f"latent_draw {latent_draw} needs a worker collector; valid: multiprocess, ray")
        return SyncRounds(make_share_env(range(num_robots)), agent, policy, num_robots=num_robots,
                          steps=steps_per_phase, latent_dim=latent_dim, use_context=use_context,
                          context_batch_size=context_batch_size, switch_prior=switch_prior,
                          ref_legs=ref_legs, context_phases=context_phases)
    from pipeline.learn.workers import WorkerRounds  # multiprocessing and Ray load only when asked for

    return WorkerRounds(kind, make_share_env, agent.actor if policy is None else policy, agent.encoder,
                        num_robots=num_robots,
                        num_workers=num_workers, steps_per_phase=steps_per_phase,
                        context_batch_size=context_batch_size, latent_dim=latent_dim,
                        use_context=use_context, learner_threads=learner_threads, seed=seed,
                        ray_address=ray_address, latent_draw=latent_draw, context_phases=context_phases)
