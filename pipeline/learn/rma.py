"""Ref+RMA's phase 2 (Kumar et al., RSS 2021): an adaptation module learns the teacher's latent.

The teacher is a trained Ref+Oracle (``recipes/oracle.py``): z = extrinsics(true fault vector).
The student keeps the teacher's actor, critics and V frozen and trains two modules:

* the adaptation module, meta-SAC's ``ContextEncoder`` (the posterior mean of the product of
  Gaussians over N transitions), by mean squared error to the teacher's z. It is the module
  Algorithm 2, export and the deploy loop already read, so the student runs like meta-SAC;
* a leg head, meta-SAC's ``Recognizer``, on the student's estimate, detached (the regression
  alone shapes the estimate, as in RMA), by cross-entropy on the true injured leg.

Decisions (docs/baselines.md, Ref+RMA):

* **The student's own rollouts.** Algorithm 2 gathers its context before z acts (the first
  ``adapt_steps`` steps from standing, z = 0, the mean action, reference leg FL), so the contexts
  the student reads at test time are the frozen actor's at z = 0 whatever the student's weights:
  one collection of such contexts is the student's on-policy data, and RMA's repeated
  collections would draw from the same distribution.
* **A leg head rather than none.** The oracle knows the leg at evaluation and the RAG avoids it;
  a student without a head would hold FL on an FL fault, so its gap to the teacher would mix the
  latent's error with a switch the teacher makes and it does not.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from pipeline.learn.agent import Agent

FROZEN = ("actor", "qvalue", "value")
MIN_INPUT_SCALE = 1e-2
"""The adaptation module's smallest feature scale: its statistics come from the first steps from
standing, where some features barely move (std 5e-4 in a smoke run), and 1/std amplified float
rounding past export's torch/ONNX parity (2e-5 > 1e-5). Meta-SAC's buffer data varies more."""
"""The teacher's parts the student keeps as they are (the policy and what trained it)."""


@dataclass
class StudentData:
    """Algorithm-2 contexts with what the teacher knows of each: its fault's vector and leg."""

    contexts: torch.Tensor
    """[N, steps, transition_dim]"""
    fault_vectors: torch.Tensor
    """[N, fault_dim]"""
    legs: torch.Tensor
    """[N], the index of the injured leg in ``pipeline.world.robots.LEGS``"""

    def __len__(self) -> int:
        return len(self.contexts)


def student_from_teacher(teacher: Agent, student: Agent) -> Agent:
    """``student`` (an agent with a context encoder and no extrinsics) given the teacher's frozen
    parts; its encoder and recognizer keep their own initial weights."""
    if teacher.extrinsics is None:
        raise ValueError("the teacher has no extrinsics network: it is not a Ref+Oracle agent")
    if student.extrinsics is not None:
        raise ValueError("the student reads a context, not the fault: build it with latent_source context")
    for name in FROZEN:
        getattr(student, name).load_state_dict(getattr(teacher, name).state_dict())
        getattr(student, name).requires_grad_(False)
    return student


@torch.no_grad()
def teacher_latents(teacher: Agent, fault_vectors: torch.Tensor) -> torch.Tensor:
    return teacher.extrinsics(fault_vectors).float()


def _scores(student: Agent, data: StudentData, targets: torch.Tensor) -> dict:
    with torch.no_grad():
        loc, _ = student.encoder(data.contexts)
        mse = float(((loc - targets) ** 2).mean())
        spread = float(((targets - targets.mean(0)) ** 2).mean())
        legs = student.recognizer(loc).argmax(-1)
    return {"mse": mse, "r2": 1.0 - mse / spread if spread > 0 else float("nan"),
            "leg_accuracy": float((legs == data.legs).float().mean())}


def train_student(student: Agent, teacher: Agent, train: StudentData, validation: StudentData, *,
                  epochs: int, lr: float, batch_size: int, generator: torch.Generator | None = None,
                  progress=None) -> dict:
    """Regress the student's encoder on the teacher's z and its leg head on the true leg; returns
    per-epoch curves (train MSE; validation MSE, R^2 and leg accuracy) and the final scores.

    With ``normalized_delta`` inputs the encoder's statistics are fixed from the training
    contexts first, as meta-SAC fixes them from its warm-up data."""
    targets = teacher_latents(teacher, train.fault_vectors)
    val_targets = teacher_latents(teacher, validation.fault_vectors)
    encoder, recognizer = student.encoder, student.recognizer
    if encoder.state_dim is not None:
        encoder.fit_normalization(train.contexts.reshape(-1, train.contexts.shape[-1]),
                                  min_scale=MIN_INPUT_SCALE)
    optimizer = torch.optim.Adam([*encoder.parameters(), *recognizer.parameters()], lr=lr)
    curves = {"train_mse": [], "validation_mse": [], "validation_r2": [], "validation_leg_accuracy": []}
    for _ in range(epochs):
        order = torch.randperm(len(train), generator=generator)
        total = 0.0
        for start in range(0, len(train), batch_size):
            rows = order[start:start + batch_size]
            loc, _ = encoder(train.contexts[rows])
            regression = ((loc - targets[rows]) ** 2).mean()
            leg = nn.functional.cross_entropy(recognizer(loc.detach()), train.legs[rows])
            optimizer.zero_grad()
            (regression + leg).backward()
            optimizer.step()
            total += float(regression.detach()) * len(rows)
        scores = _scores(student, validation, val_targets)
        curves["train_mse"].append(total / len(train))
        for k in ("mse", "r2", "leg_accuracy"):
            curves[f"validation_{k}"].append(scores[k])
        if progress is not None:
            progress.update(1)
            progress.set_postfix({"val_mse": f"{scores['mse']:.4f}",
                                  "val_legs": f"{scores['leg_accuracy']:.2f}"})
    final = {"train": _scores(student, train, targets),
             "validation": _scores(student, validation, val_targets)}
    return {"curves": curves, "final": final,
            "contexts": {"train": len(train), "validation": len(validation)}}
