"""The algorithm interface every model-free method learns through, and its registry (``--loss NAME``).

An ``Algorithm`` is built from a recipe's config and the run's ``Agent`` (the networks), and
owns the rest of the learner, in the spirit of rsl_rl's runner/algorithm split:

* ``exploration_policy()``: the TensorDict module the collectors run after the z source (it
  reads ``observation_actor`` and ``z`` and writes ``action``): SAC's sampling actor, or TD3's
  deterministic actor plus Gaussian noise;
* ``update(batch, context, legs, actor=...)``: one gradient step on a batch of every training
  task (``actor=False``: the critic warm-up), returning its loss terms;
* ``state_dict()`` / ``load_state_dict()``: what a checkpoint keeps of it (loss and optimizer);
* its evaluation policy is the agent's deterministic actor, ``b tanh(loc)`` of the shared
  ``ActorCore`` (``pipeline.evaluation.policies``), which is also what export writes.

The recipe's loop (``recipes/meta_sac.py``) does the rest: resume, logging, checkpoints,
progress, evaluation and the run report. A new algorithm is one file in this package that
defines a subclass and decorates it with ``@register``; the package is walked once, so no list
needs a line (``pipeline/learn/algorithms/td3.py`` is the worked example, docs/architecture.md).
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import ClassVar

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from pipeline.learn.update import make_optimizer, make_update_step
from pipeline.world.errors import ConfigError


class Algorithm:
    """Loss, optimizer, update step and exploration policy over one ``Agent``."""

    name: ClassVar[str] = ""
    """The ``--loss`` value that picks it."""
    trains_context: ClassVar[bool] = True
    """Whether it trains the context encoder and recognizer; False: runs need ``--no-use-context``."""
    knows_the_fault: ClassVar[bool] = False
    """Whether it reads the true fault (an oracle): its env then writes ``keys.FAULT_VECTOR``, and in
    training the RAG follows each task's safe leg, as meta-SAC's does."""
    STATE_KEYS: ClassVar[tuple[str, ...]] = ("loss", "optimizer")
    """A checkpoint's entries for it (the payload keys of every meta-SAC-format checkpoint)."""

    def __init__(self, cfg, agent):
        self.cfg, self.agent = cfg, agent
        self.loss = self.build_loss(cfg, agent)
        self.target_updater = self.loss.target_updater(cfg.tau)
        self.optimizer = make_optimizer(self.loss, agent.actor, lr=cfg.lr, actor_lr=cfg.actor_lr,
                                        adam=cfg.adam)
        self.step = make_update_step(self.loss, self.optimizer, self.target_updater, compile=cfg.compile,
                                     precision=cfg.precision)

    @classmethod
    def check_config(cls, cfg) -> None:
        """``ConfigError`` (one line) for a config this algorithm cannot train."""
        if not cls.trains_context and cfg.use_context:
            raise ConfigError(f"loss {cls.name} has no context encoder; valid: --no-use-context with "
                              f"--loss {cls.name}")

    def build_loss(self, cfg, agent) -> torch.nn.Module:
        """The loss module: ``forward(batch [T, B], context, legs, **extra)`` -> a TensorDict of
        ``loss_*`` terms (``pipeline.learn.meta_sac.LOSS_KEYS``), ``target_updater(tau)``."""
        raise NotImplementedError

    def exploration_policy(self) -> TensorDictModuleBase:
        """What the collectors run after the z source: the agent's sampling actor by default."""
        return self.agent.actor

    def update(self, batch: TensorDictBase, context: torch.Tensor, legs: torch.Tensor, *,
               actor: bool = True, **extra) -> TensorDictBase:
        """One gradient step; ``extra`` goes to the loss (meta-SAC's recognizer contexts)."""
        return self.step(batch, context, legs, actor=actor, **extra)

    def state_dict(self) -> dict:
        return {"loss": self.loss.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.loss.load_state_dict(state["loss"])
        self.optimizer.load_state_dict(state["optimizer"])


class IgnoresCriticObservation(torch.nn.Module):
    """An actor core that also lists the critics' clean ``observation`` as an input it ignores:
    TorchRL's REDQ and TD3 losses keep only the actor's in_keys before they evaluate Q, so
    without it the critics' input would be dropped (the same core and parameters)."""

    def __init__(self, core: torch.nn.Module):
        super().__init__()
        self.core = core  # the name is in checkpoints' keys

    def forward(self, observation_actor, z, observation):
        return self.core(observation_actor, z)


_REGISTERED: dict[str, type[Algorithm]] = {}
_discovered = False


def register(cls: type[Algorithm]) -> type[Algorithm]:
    """Class decorator: add an algorithm under its ``name``."""
    if not cls.name:
        raise ValueError(f"{cls.__qualname__} has no name")
    if _REGISTERED.get(cls.name, cls) is not cls:
        raise ValueError(f"algorithm name {cls.name!r} is taken by {_REGISTERED[cls.name].__qualname__}")
    _REGISTERED[cls.name] = cls
    return cls


def algorithms() -> dict[str, type[Algorithm]]:
    """Name -> class of every algorithm: each module of this package imported once."""
    global _discovered
    if not _discovered:
        _discovered = True
        for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
            importlib.import_module(f"{__name__}.{info.name}")
    return dict(_REGISTERED)


def algorithm_class(name: str) -> type[Algorithm]:
    known = algorithms()
    if name not in known:
        raise ConfigError(f"unknown loss {name!r}; valid choices: {', '.join(known)}")
    return known[name]


def make_algorithm(cfg, agent) -> Algorithm:
    """The algorithm ``cfg.loss`` names, over ``agent``."""
    return algorithm_class(cfg.loss)(cfg, agent)
