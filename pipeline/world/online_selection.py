"""The selection module run online: a rolling context, re-read every few steps, with hysteresis.

Algorithm 2 reads one context of ``adapt_steps`` transitions at the start of the episode and
fixes z and the reference leg for good, so a fault that strikes later is never seen. Here the
context is the last ``window`` transitions; every ``every`` control steps the encoder gives z
(its posterior mean, used by the actor at once) and the recognizer the injured leg's
probabilities. The reference leg follows a *decision*, and a decision changes only when the
same leg is read with probability at least ``confidence`` in ``hold`` evaluations in a row:
one confident but wrong reading changes nothing.

A reading counts only while the context shows a stuck joint (the *still-joint gate*): some
joint's measured angle has varied by less than ``still_std`` over the last ``still_window``
transitions. The recognizer has four outputs, the injured legs (as the paper's), and trained
only on faulty robots, so it cannot say "healthy": measured on the `make train` policy it
read a healthy A1 as FL at probability 0.99 in 93 of 96 readings, and without the gate every
one of 48 healthy episodes switched its leg (results/onset/README.md). A trotting joint's
angle varies by 0.03 rad (the abduction joints) to 0.12-0.16 rad (hips, knees) in any 0.5 s;
a stuck one's only by the sensor noise (0.01 rad, Table III). The gate names no leg; the
recognizer still does. It suits stuck joints only: a free-swinging or weak joint moves.

This module is torch-free (numpy only): ``pipeline.learn.online_adaptation`` runs it with the
torch modules, ``pipeline.deployment.loop`` with the ONNX graphs, so both make the same
decisions from the same readings.
"""

from __future__ import annotations

import dataclasses
from collections import deque

import numpy as np

from pipeline.world import keys
from pipeline.world.faults import reference_leg_avoiding
from pipeline.world.robots import LEGS

_JOINT_POS = keys.state_slice(keys.JOINT_POS)
"""The joint angles at the start of each transition (its s; ``pipeline.learn.buffers.context_vector``)."""

SELECTIONS = ("once", "online")
"""once: Algorithm 2 (the paper's, what its figures use); online: this module."""


@dataclasses.dataclass(frozen=True)
class OnlineSelectionConfig:
    """The online module's settings; defaults chosen on the training tasks (results/onset/README.md)."""

    window: int = 50
    """Transitions in the rolling context (1 s at 50 Hz): Algorithm 2's 50, so each reading
    sees a context as long as those the recognizer trained on (25 to 50 transitions)."""
    every: int = 10
    """Control steps between two readings (0.2 s): a decision needs ``hold`` readings, so this
    and ``hold`` set the shortest detection delay after a full window of the fault."""
    confidence: float = 0.9
    """The recognizer's probability of a leg that counts as reading it."""
    hold: int = 3
    """Readings in a row of the same leg, each at ``confidence``, before the decision changes."""
    still_std: float = 0.02
    """The still-joint gate: a reading counts only if some joint's angle (in the transitions'
    state) has a standard deviation below this (rad) over the last ``still_window`` ones.
    Between the noise of a stuck joint (0.01) and the least moving healthy joint (0.03). 0:
    no gate (every reading counts)."""
    still_window: int = 25
    """Transitions the gate looks at (0.5 s; a longer value reads the whole ``window``): shorter so
    that the gate opens half a second after a joint locks, while the recognizer still reads a
    full context."""

    def __post_init__(self):
        for name in ("window", "every", "hold", "still_window"):
            if getattr(self, name) < 1:
                raise ValueError(f"online selection {name} {getattr(self, name)} is out of range; "
                                 "valid: at least 1")
        if not 0.0 < self.confidence <= 1.0:
            raise ValueError(f"online selection confidence {self.confidence} is out of range; valid: more "
                             "than 0, at most 1")
        if not 0.0 <= self.still_std < 1.0:
            raise ValueError(f"online selection still_std {self.still_std} is out of range; valid: "
                             "at least 0 (0: no gate), below 1 rad")


class OnlineSelection:
    """One robot's rolling context and its decisions.

    ``push(transition)`` after every control step returns whether a reading is due (the window
    is full and ``every`` steps have passed since the last); then the caller encodes
    ``context()`` and gives the recognizer's probabilities to ``read(step, probs)``, which
    returns the reference leg to use. ``readings`` and ``decisions`` keep the history.
    """

    def __init__(self, config: OnlineSelectionConfig = OnlineSelectionConfig(), *, reference_leg: str = "FL"):
        self.config = config
        self.reference_leg = self.initial_leg = reference_leg
        self._window: deque[np.ndarray] = deque(maxlen=config.window)
        self._since = 0
        self._streak_leg: str | None = None
        self._streak = 0
        self.decided: str | None = None  # the injured leg decided on; None: none yet
        self.readings: list[dict] = []
        self.decisions: list[dict] = []

    def push(self, transition: np.ndarray) -> bool:
        self._window.append(np.asarray(transition, dtype=np.float32))
        self._since += 1
        if len(self._window) < self.config.window or self._since < self.config.every:
            return False
        self._since = 0
        return True

    def still_joint(self) -> int | None:
        """The index of the stillest joint if its angle's spread over the last ``still_window``
        transitions is below ``still_std`` (the context shows a stuck joint), else None."""
        if not self._window:
            return None
        recent = np.stack(list(self._window)[-self.config.still_window:])[:, _JOINT_POS]
        spread = recent.std(axis=0)
        joint = int(np.argmin(spread))
        return joint if spread[joint] < self.config.still_std else None

    def context(self) -> np.ndarray:
        """The window, oldest first [window, transition_dim]."""
        return np.stack(self._window)

    def read(self, step: int, probs) -> str:
        """One reading at control step ``step``; returns the reference leg from now on."""
        probs = np.asarray(probs, dtype=np.float64).reshape(-1)
        leg = LEGS[int(np.argmax(probs))]
        gate = self.config.still_std <= 0.0 or self.still_joint() is not None  # still_std 0: no gate
        confident = gate and float(probs.max()) >= self.config.confidence
        if confident and leg == self._streak_leg:
            self._streak += 1
        else:
            self._streak_leg, self._streak = (leg, 1) if confident else (None, 0)
        if self._streak >= self.config.hold and leg != self.decided:
            self.decided = leg
            before, self.reference_leg = self.reference_leg, reference_leg_avoiding([leg])
            self.decisions.append({"step": step, "leg": leg, "reference_leg": self.reference_leg,
                                   "switched": self.reference_leg != before})
        self.readings.append({"step": step, "leg": leg, "probability": float(probs.max()),
                              "gate": bool(gate), "decided": self.decided})
        return self.reference_leg

    def summary(self) -> dict:
        return {"selection": "online", **dataclasses.asdict(self.config), "decided_leg": self.decided,
                "reference_leg": self.reference_leg, "decisions": list(self.decisions),
                "switches": sum(d["switched"] for d in self.decisions), "readings": list(self.readings)}
