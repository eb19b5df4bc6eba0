"""FaultInjection: at each reset, choose the stuck joints and their angles."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs import Transform

from pipeline.world import keys
from pipeline.world.faults import (
    FAULT_KINDS,
    MAX_STUCK,
    NUM_LEVELS,
    STUCK,
    Fault,
    FaultError,
    check_joint,
    fault_vector_dim,
    task_fault,
    task_joints,
    trainable_kinds,
)
from transforms.reset import reset_mask


class FaultInjection(Transform):
    """Breaks joints at reset: a fixed ``fault``, or a task sampled from ``tasks``.

    A task is a joint name, joint names joined by ``+`` (``FL_hip+HR_knee``) or a tuple of
    1..6 joint names; its joints fail as fault ``kind`` (stuck: the paper's), each value drawn
    from the kind's range at curriculum ``level`` (``FaultKind.training_range``; for stuck,
    Table IV's angles; settable while training runs). The
    choice travels to the simulator in the reset tensordict (``keys.FAULT_KIND`` /
    ``keys.FAULT_VALUE``, read by the env); a fixed fault may be of any registered kind
    (``parse_faults(["FL_knee=free"])``). Every output carries ``task_id``, and the
    current faults are in ``self.faults`` (one per robot). A ``keys.CURRICULUM_LEVEL``
    entry in a step's input sets the level (how a worker process follows the learner). Per-step outputs stay
    lean on purpose: each extra key costs TorchRL time on every step. With ``privileged`` every
    output also carries the true fault's ``keys.FAULT_VECTOR`` (``Fault.vector``), for the oracle.
    """

    def __init__(self, *, tasks: Sequence[str | Sequence[str]] = (),
                 fault: Fault | Sequence[Fault] | None = None, level: int = 0, per_env: bool = False,
                 seed: int | None = None, kind: str = STUCK, privileged: bool = False):
        super().__init__(in_keys=[], out_keys=[keys.TASK_ID, *([keys.FAULT_VECTOR] if privileged else [])])
        self.privileged = privileged
        if fault is None and not tasks:
            raise FaultError("FaultInjection needs a task set or a fixed fault")
        if fault is not None and not isinstance(fault, Fault):
            fault = tuple(fault)
        self.tasks = [task_joints(t) if isinstance(t, str) else tuple(t) for t in tasks]
        for task in self.tasks:
            if not 1 <= len(task) <= MAX_STUCK:
                raise FaultError(f"task {task} must lock 1..{MAX_STUCK} joints")
            for joint in task:
                check_joint(joint)
            if len(set(task)) != len(task):
                raise FaultError(f"task {task} names a joint twice; valid: each joint at most once")
        if kind not in FAULT_KINDS:
            raise FaultError(f"unknown fault kind {kind!r}; valid choices: {', '.join(FAULT_KINDS)}")
        if self.tasks and kind not in trainable_kinds():
            raise FaultError(f"fault kind {kind!r} declares no training range; valid: "
                             f"{', '.join(trainable_kinds())}")
        self.kind = kind
        self.fixed = fault
        self.per_env = per_env
        self.set_level(level)
        self.rng = np.random.default_rng(seed)
        self.faults: list[Fault] = []
        self.task_index = np.zeros(0, dtype=np.int64)

    def set_level(self, level: int) -> None:
        if not 0 <= level < NUM_LEVELS:
            raise FaultError(f"curriculum level {level} is invalid; valid choices: 0..{NUM_LEVELS - 1}")
        self.level = int(level)

    def sample(self, robot: int = 0) -> tuple[Fault, int]:
        """Robot ``robot``'s next fault and its task index (-1 for a fixed fault).

        With ``per_env`` robot i always gets task ``i % len(tasks)`` (Algorithm 1
        collects every task each round); otherwise the task is drawn at random.
        """
        if isinstance(self.fixed, Fault):
            return self.fixed, -1
        if self.fixed is not None:
            return self.fixed[robot], -1
        if self.per_env:
            index = robot % len(self.tasks)
        else:
            index = int(self.rng.integers(len(self.tasks)))
        return task_fault(self.tasks[index], self.level, self.rng, self.kind), index

    def _reset_env_preprocess(self, tensordict: TensorDictBase | None) -> TensorDictBase:
        batch = self.parent.batch_size
        n = batch.numel()
        if len(self.faults) != n:
            self.faults = [Fault()] * n
            self.task_index = np.full(n, -1, dtype=np.int64)
        if tensordict is None:
            tensordict = TensorDict({}, batch_size=batch)
        for i in np.flatnonzero(reset_mask(tensordict, n)):
            self.faults[i], self.task_index[i] = self.sample(i)
        kind, value = (np.stack(a) for a in zip(*(f.to_arrays() for f in self.faults)))
        tensordict.set(keys.FAULT_KIND, torch.from_numpy(kind).reshape(*batch, -1))
        # float64: stuck angles reach the sim exactly
        tensordict.set(keys.FAULT_VALUE, torch.from_numpy(value).reshape(*batch, -1))
        return tensordict

    def _task_tensor(self) -> torch.Tensor:
        return torch.from_numpy(self.task_index.copy()).reshape(*self.parent.batch_size, 1)

    def _write(self, out: TensorDictBase) -> TensorDictBase:
        out.set(keys.TASK_ID, self._task_tensor())
        if self.privileged:
            vectors = np.stack([f.vector() for f in self.faults])
            out.set(keys.FAULT_VECTOR, torch.from_numpy(vectors).reshape(*self.parent.batch_size, -1))
        return out

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._write(tensordict_reset)

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        # In a collection worker the learner's curriculum level arrives with the policy's
        # weights and reaches this transform in the action tensordict (keys.CURRICULUM_LEVEL).
        level = tensordict.get(keys.CURRICULUM_LEVEL, None)
        if level is not None:
            self.set_level(int(level.reshape(-1)[0]))
        return self._write(next_tensordict)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        observation_spec[keys.TASK_ID] = Unbounded(shape=(*observation_spec.shape, 1), dtype=torch.int64,
                                              device=observation_spec.device)
        if self.privileged:
            observation_spec[keys.FAULT_VECTOR] = Unbounded(
                shape=(*observation_spec.shape, fault_vector_dim()), dtype=torch.float32,
                device=observation_spec.device)
        return observation_spec
