"""Ref+RMA's training data: Algorithm-2 contexts of the frozen policy, with each one's true fault.

Like ``diagnostics.held_out_contexts``, each context is a fresh episode from standing, reference
leg FL, z = 0 and the mean action, for ``adapt_steps`` steps, at values drawn from the fault kind's
widest training level; it also keeps each robot's fault vector (the teacher's input) and leg.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch

from pipeline.evaluation.policy_rollout import checkpoint_episodes
from pipeline.learn.rma import StudentData
from pipeline.world.errors import RunFailure
from pipeline.world.faults import NUM_LEVELS, task_fault, task_leg
from pipeline.world.robots import LEGS

STUDENT_SEED = 60_000
"""First seed of the student's contexts (validation: +5,000): apart from the adaptation contexts'
(50,000 on), the diagnostics' (20,000 on), Fig. 10's and every training and evaluation seed."""
ROBOTS_PER_ENV = 32
"""Robots stepped together in one batched env."""


def student_contexts(student, spec, robot, tasks, per_task: int, seed: int = STUDENT_SEED,
                     progress=None) -> StudentData:
    """``per_task`` contexts of every task, in batches of ``ROBOTS_PER_ENV`` robots. Robots that
    fall before the context is full are kept (Algorithm 2 reads such contexts too); a task whose
    robots all fall raises ``RunFailure``."""
    base = spec.eval_env_config()
    config = dataclasses.replace(base, episode_seconds=spec.adapt_steps * base.sim.control_dt)
    rng = np.random.default_rng(seed)
    contexts, vectors, legs = [], [], []
    for t, task in enumerate(tasks):
        faults = [task_fault(task, NUM_LEVELS - 1, rng, spec.fault_kind) for _ in range(per_task)]
        for start in range(0, per_task, ROBOTS_PER_ENV):
            batch = faults[start:start + ROBOTS_PER_ENV]
            _, controller = checkpoint_episodes(student, spec, robot, batch, config,
                                                seed=seed + 100 * t + start, use_context=True,
                                                true_legs=[task_leg(task)] * len(batch))
            if len(controller.context) < spec.adapt_steps:
                raise RunFailure(f"every robot with {task} fell before {spec.adapt_steps} context steps")
            contexts.append(torch.stack(controller.context[: spec.adapt_steps], -2))
            vectors.append(torch.from_numpy(np.stack([f.vector() for f in batch])).float())
            legs += [LEGS.index(task_leg(task))] * len(batch)
            if progress is not None:
                progress.update(len(batch))
    return StudentData(torch.cat(contexts).float(), torch.cat(vectors), torch.tensor(legs))
