"""Collection in worker processes (TorchRL's MultiAsyncCollector) or on Ray (RayCollector).

Each worker owns a contiguous share of the robots (robot i runs task i) and collects whole
rounds of Algorithm 1 by itself: the policy it runs (``RoundLatent`` + the actor) follows
the round's rules (``pipeline.learn.round``) step by step, as the single-process loop
follows them phase by phase. The
learner routes each batch to the buffers of its robots' tasks and updates while the
workers collect the next round, so a worker's policy lags the learner by at most one round.
"""

from __future__ import annotations

import ctypes
import functools
import signal
import sys

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torchrl.collectors import Collector, MultiAsyncCollector
from torchrl.weight_update import SharedMemWeightSyncScheme

from pipeline.learn.buffers import TaskBuffers
from pipeline.learn.round import Algorithm1Round
from pipeline.world import keys
from pipeline.world.errors import RunFailure
from transforms import RoundContext


class CollectorError(RunFailure):
    """A collection worker died (its simulator crashed, or it was killed)."""


class RoundLatent(TensorDictModuleBase):
    """A worker's z for Algorithm 1's round (``pipeline.learn.round``), and the curriculum
    level for its env.

    It records the round's transitions (``keys.LAST_TRANSITION``) as they come, which is what
    C_i holds when the learner's loop draws the posterior; the round's rules draw z from the
    first ``context_steps`` of them with this worker's own generator. The encoder is a
    submodule and ``level`` a buffer, so both travel with the policy's weights.
    """

    in_keys = [keys.ROUND_STEP, keys.LAST_TRANSITION, keys.ROBOT]
    out_keys = [keys.Z, keys.CURRICULUM_LEVEL]

    def __init__(self, encoder: torch.nn.Module, *, latent_dim: int, steps_per_phase: int,
                 context_batch_size: int, use_context: bool = True, seed: int = 0,
                 latent_draw: str = "phase", context_phases: str = "both"):
        super().__init__()
        self.encoder = encoder
        self.register_buffer("level", torch.zeros((), dtype=torch.int64))
        self.round = Algorithm1Round(latent_dim=latent_dim, steps_per_phase=steps_per_phase,
                                     context_batch_size=context_batch_size, use_context=use_context,
                                     latent_draw=latent_draw, context_phases=context_phases)
        self.seed = seed
        self._clear()

    def _clear(self) -> None:
        self._records = self._z = self._generator = None

    def __getstate__(self):
        # The per-round records and the generator stay in the process that made them.
        state = super().__getstate__()
        state.update(_records=None, _z=None, _generator=None)
        return state

    @torch.no_grad()
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        step = int(tensordict[keys.ROUND_STEP].reshape(-1)[0])
        last = tensordict[keys.LAST_TRANSITION]
        n = last.shape[0]
        if self._records is None or self._records.shape[0] != n:
            first_robot = int(tensordict[keys.ROBOT].reshape(-1)[0])
            self._generator = torch.Generator().manual_seed(self.seed * 1000 + first_robot)
            self._records = torch.zeros(n, self.round.steps, last.shape[-1])
            self._z = torch.zeros(n, self.round.latent_dim)
        if step > 0:  # the round's transition step - 1
            self._records[:, step - 1] = last
        if self.round.starts_prior(step):
            self._z = self.round.prior_z(n, self._generator)
        elif self.round.starts_posterior(step):
            context = self.round.context(self._records[:, :self.round.context_steps(step)], self._generator)
            self._z = self.round.posterior_z(self.encoder, context, self._generator)
        tensordict.set(keys.Z, self._z.clone())
        return tensordict.set(keys.CURRICULUM_LEVEL, self.level.expand(n, 1).clone())


def exit_with_parent() -> None:
    """Linux: the kernel kills this worker when the learner dies, even by kill -9, so no
    orphan keeps a core busy. (Elsewhere the worker exits when its pipe closes.)"""
    if sys.platform.startswith("linux"):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def _worker_env(make_env, *, robot_offset: int, steps_per_round: int, die_with_parent: bool):
    """Runs in the worker: one torch thread (the learner keeps the rest), and the round's
    context transform on top of the recipe's env."""
    if die_with_parent:
        exit_with_parent()
    torch.set_num_threads(1)
    env = make_env()
    env.append_transform(RoundContext(steps_per_round=steps_per_round, robot_offset=robot_offset))
    return env


def chunks(n: int, parts: int) -> list[range]:
    """``n`` robots in ``parts`` equal contiguous shares."""
    if parts < 1 or n % parts:
        raise ValueError(f"{n} robots do not split into {parts} equal shares")
    size = n // parts
    return [range(i * size, (i + 1) * size) for i in range(parts)]


class PublishedCurriculum:
    """The learner's side of the curriculum when the envs live in workers: the level it
    publishes with the weights (the checkpoint saves it; the workers' env RNGs stay theirs)."""

    def __init__(self, level: int = 0, seed: int = 0):
        self.level = level
        self.rng = np.random.default_rng(seed)

    def set_level(self, level: int) -> None:
        self.level = int(level)


class WorkerRounds:
    """Whole rounds from worker processes (``multiprocess``) or Ray actors (``ray``).

    ``make_env(share)`` builds the env of one share of the robots (a ``range`` of robot
    indices), a picklable callable. ``collect`` returns the next finished round of one
    worker, already routed to its robots' buffers.
    """

    def __init__(self, kind: str, make_env, actor, encoder, *, num_robots: int, num_workers: int,
                 steps_per_phase: int, context_batch_size: int, latent_dim: int, use_context: bool,
                 learner_threads: int, seed: int = 0, ray_address: str | None = None,
                 latent_draw: str = "phase", context_phases: str = "both"):
        self.kind = kind
        self.shares = chunks(num_robots, num_workers)
        self.latent = RoundLatent(encoder, latent_dim=latent_dim, steps_per_phase=steps_per_phase,
                                  context_batch_size=context_batch_size, use_context=use_context, seed=seed,
                                  latent_draw=latent_draw, context_phases=context_phases)
        steps_per_round = self.latent.round.steps
        self.policy = TensorDictSequential(self.latent, actor)
        env_fns = [functools.partial(_worker_env, functools.partial(make_env, share),
                                     robot_offset=share.start, steps_per_round=steps_per_round,
                                     die_with_parent=kind == "multiprocess")
                   for share in self.shares]
        # A worker's batch is one round of its share (TorchRL's async collectors take one
        # batch size for all workers, hence the equal shares the config check asks for).
        frames = len(self.shares[0]) * steps_per_round
        self.curriculum = PublishedCurriculum(seed=seed)
        if kind == "multiprocess":
            # Not atomic: workers read the learner's weights (and the level) in shared memory
            # in place, so they lag it by less than a round. The atomic scheme makes each
            # update wait for every worker's acknowledgement, 120 s for a dead one.
            self.collector = MultiAsyncCollector(
                env_fns, self.policy, frames_per_batch=frames, total_frames=-1, split_trajs=False,
                num_threads=learner_threads, num_sub_threads=1,
                weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=False)})
        else:
            self.collector = _ray_collector(env_fns, self.policy, frames, ray_address)
        self._batches = iter(self.collector)

    def set_level(self, level: int) -> None:
        self.curriculum.set_level(level)

    def collect(self, buffers: TaskBuffers) -> tuple[int, TensorDictBase, list[int]]:
        """(frames, the posterior phase for the round's statistics, its robots' indices)."""
        try:
            data = next(self._batches)
        except Exception as err:  # a dead worker surfaces here as the collector's RuntimeError
            self._check_workers()
            raise CollectorError(f"a {self.kind} collection worker failed: {_one_line(err)}") from None
        robots = [int(r) for r in data[keys.ROBOT][:, 0]]
        half = data.shape[1] // 2
        for row, robot in enumerate(robots):
            buffers.start_round(robot)
            if self.latent.round.context_keeps_posterior:
                buffers.extend(robot, data[row])
            else:  # the same writes in two parts: C_i takes the prior phase only
                buffers.extend(robot, data[row, :half])
                buffers.extend(robot, data[row, half:], to_context=False)
        return data.numel(), data[:, half:], robots

    def publish(self) -> None:
        """Send the learner's weights and curriculum level; workers pick them up at once.

        With processes, weights and level live in shared memory that the workers read in
        place (TorchRL's non-atomic scheme), so writing the level is the whole publish; its
        ``update_policy_weights_`` would wait, without a timeout, for every worker's
        acknowledgement, forever for one that dies meanwhile. Ray actors get a copy."""
        self._check_workers()  # one clear line for a dead worker
        self.latent.level.fill_(self.curriculum.level)
        if self.kind == "multiprocess":
            return
        try:
            self.collector.update_policy_weights_()
        except Exception as err:
            raise CollectorError(f"sending weights to the {self.kind} workers failed: "
                                 f"{_one_line(err)}") from None

    def worker_idle(self) -> bool:
        """Whether the workers have finished collecting the next round and wait for the learner
        (its batch is in the queue): their cores are then free. Ray actors are not watched."""
        queue = getattr(self.collector, "queue_out", None)
        return queue is not None and not queue.empty()

    def _check_workers(self) -> None:
        for i, proc in enumerate(getattr(self.collector, "procs", [])):
            if not proc.is_alive():
                raise CollectorError(f"{self.kind} collection worker {i} died (exit code {proc.exitcode})")

    def shutdown(self) -> None:
        try:
            self.collector.shutdown(timeout=10)
        except Exception:  # a worker that died already can make the collector's own shutdown fail
            pass
        # Whatever the collector left running goes now: Python joins its child processes at
        # exit, and a worker blocked on a queue a dead sibling held would hang that join.
        for proc in getattr(self.collector, "procs", []):
            try:
                if proc.is_alive():
                    proc.kill()
                    proc.join(timeout=5)
            except ValueError:  # closed by the collector's shutdown: already gone
                pass


def _one_line(err: BaseException) -> str:
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    return (lines[0] if lines else type(err).__name__)[:300]


def _ray_collector(env_fns, policy, frames, address: str | None):
    """TorchRL's RayCollector over one Ray actor per share; ``address`` joins a running
    cluster (``ray start --head``), ``None`` starts a local Ray instance."""
    from torchrl.collectors.distributed import RayCollector

    init = {"address": address} if address else {"num_cpus": len(env_fns) + 1, "include_dashboard": False,
                                                  "log_to_driver": False}
    # total_frames: RayCollector stops at once on -1 (endless for the other collectors).
    return RayCollector(env_fns, policy, frames_per_batch=frames, total_frames=2**62,
                        collector_class=Collector, num_collectors=len(env_fns), sync=False,
                        ray_init_config=init,
                        collector_kwargs={"split_trajs": False, "auto_register_policy_transforms": False})
