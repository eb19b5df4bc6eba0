"""The three model-based learners: what each fits and how each adapts to the robot's last
M transitions (its only knowledge of the fault, in training and at test time).

A window is M + K consecutive transitions of one robot ([batch, M + K] of ``S``, ``A``,
``S_NEXT``): the first M are the "recent past", the last K what the adapted model must
predict. All three share ``DynamicsModel`` and differ only here:

* FADM: an ensemble of 5 conditioned on damage features computed from the past M (each
  joint's command-tracking error and speed: a stuck joint does not follow its command and
  does not move), trained on one-step and open-loop K-step ("future trajectory") errors.
* GrBAL: one MLP meta-trained with MAML: one gradient step on the past M (learning rate
  ``inner_lr``) must lower the error on the next K. At run time the same step, per robot.
* ReBAL: a GRU reads the past M and conditions the MLP (a learned update rule).
"""

from __future__ import annotations

import torch
from torch import nn

from modules.dynamics import DynamicsModel, TransitionEncoder
from pipeline.learn.mbrl.planning import ACTION_DIM, OBS_DIM, STATE_DIM

S, A, S_NEXT = "s", "a", "s_next"
"""A transition's plan state, normalised action and next plan state."""
_Q, _DQ = slice(9, 21), slice(21, 33)  # joint positions and velocities in the 37-dim state
_QREF = slice(OBS_DIM, STATE_DIM)


def damage_features(s: torch.Tensor, a: torch.Tensor, s_next: torch.Tensor, bound: float) -> torch.Tensor:
    """FADM's damage information from transitions [..., M, d]: per joint, the mean absolute
    error between the command it got (q_ref + bound * a) and where it went, and its mean
    speed. [..., 24]. Observable on the robot; the true fault is never read."""
    command = s[..., _QREF] + bound * a
    error = (command - s_next[..., _Q]).abs().mean(-2)
    speed = s_next[..., _DQ].abs().mean(-2)
    return torch.cat([error, speed], -1)


class Learner(nn.Module):
    """What the training loop and the MPC controller need from a method."""

    cond_dim = 0

    def __init__(self, model: DynamicsModel):
        super().__init__()
        self.model = model

    def trainable_parameters(self) -> list[nn.Parameter]:
        """The model's weights (not an ensemble's unused template) and any other module's."""
        others = [p for name, p in self.named_parameters() if not name.startswith("model.")]
        return self.model.trainable_parameters() + others

    def fit_normalizer(self, s, a, s_next) -> None:
        cond = self.cond_from_rows(s, a, s_next)
        inputs = torch.cat([s, a] + ([cond] if cond is not None else []), -1)
        self.model.set_normalizer(inputs, s_next - s)

    def cond_from_rows(self, s, a, s_next):
        """Conditioning rows for the normaliser's statistics (None: the method has none)."""
        return None

    def loss(self, window: dict, past: int) -> torch.Tensor:
        raise NotImplementedError

    def adapt(self, history: dict) -> torch.Tensor | None:
        """Per robot, from its last transitions ([robots, m, d], m <= M): the conditioning
        the planner's transition reads (GrBAL stores adapted weights instead, returns None)."""
        return None

    def transition(self, state, action, cond):
        return self.model(state, action)

    def predict(self, state, action, history: dict) -> torch.Tensor:
        """One adapted one-step prediction per robot ([robots, d]): for tests and benches."""
        cond = self.adapt(history)
        return self.transition(state, action, cond)


class FADM(Learner):
    cond_dim = 2 * 12

    def __init__(self, model: DynamicsModel, *, bound: float, rollout_weight: float = 1.0):
        super().__init__(model)
        self.bound, self.rollout_weight = bound, rollout_weight

    def cond_from_rows(self, s, a, s_next):
        # Rows are not windows: use each row as a one-transition history.
        return damage_features(s[:, None], a[:, None], s_next[:, None], self.bound)

    def loss(self, window, past):
        s, a, s_next = window[S], window[A], window[S_NEXT]
        cond = damage_features(s[:, :past], a[:, :past], s_next[:, :past], self.bound)
        fs, fa, fn = s[:, past:], a[:, past:], s_next[:, past:]
        k = fs.shape[1]
        cond_k = cond[:, None].expand(-1, k, -1)
        # Each member sees its own bootstrap resample of the batch.
        members = self.model.members
        idx = torch.randint(0, fs.shape[0], (members, fs.shape[0]))
        one_step = (self.model.loss(fs[idx], fa[idx], fn[idx], cond_k[idx], stacked=True) if members > 1
                    else self.model.loss(fs, fa, fn, cond_k))
        if not self.rollout_weight:
            return one_step
        state, errors = fs[:, 0], []
        for t in range(k):  # open loop over the future K steps: the trajectory term
            state = self.model(state, fa[:, t], cond)
            errors.append(((state - fn[:, t]) / self.model.delta_std).pow(2).mean())
        return one_step + self.rollout_weight * torch.stack(errors).mean() / k

    def adapt(self, history):
        return damage_features(history[S], history[A], history[S_NEXT], self.bound)

    def transition(self, state, action, cond):
        return self.model(state, action, cond)


class GrBAL(Learner):
    def __init__(self, model: DynamicsModel, *, inner_lr: float = 0.01):
        super().__init__(model)
        self.inner_lr = inner_lr
        self.adapted: dict | None = None

    def _params(self) -> dict:
        return dict(self.model.core.named_parameters())

    def _inner_step(self, params: dict, s, a, s_next) -> dict:
        """theta' = theta - inner_lr * grad L(theta; s, a, s') on one robot's transitions
        (``torch.func.grad``: composes with vmap and with the autograd outside it)."""
        grads = torch.func.grad(lambda p: self.model.loss(s, a, s_next, params=p))(params)
        return {k: params[k] - self.inner_lr * grads[k] for k in params}

    def loss(self, window, past):
        s, a, s_next = window[S], window[A], window[S_NEXT]
        params = self._params()

        def adapted_loss(s_w, a_w, n_w):
            # MAML, second order: the outer loss is differentiated through the inner step.
            fast = self._inner_step(params, s_w[:past], a_w[:past], n_w[:past])
            return self.model.loss(s_w[past:], a_w[past:], n_w[past:], params=fast)

        return torch.func.vmap(adapted_loss)(s, a, s_next).mean()

    def adapt(self, history):
        # One inner step per robot on its own recent transitions, batched with torch.func:
        # grad of the inner loss for each robot's params, all robots in one vmapped call.
        params = {k: p.detach() for k, p in self._params().items()}
        if history[S].shape[1] == 0:
            self.adapted = {k: p.expand(history[S].shape[0], *p.shape) for k, p in params.items()}
        else:
            step = lambda s, a, n: self._inner_step(params, s, a, n)  # noqa: E731
            self.adapted = torch.func.vmap(step)(history[S], history[A], history[S_NEXT])
        return None

    def transition(self, state, action, cond):
        if self.adapted is None:
            return self.model(state, action)
        # Robot r's candidates ([robots, candidates, d]) use robot r's adapted weights.
        return torch.func.vmap(lambda p, s, a: self.model(s, a, params=p))(self.adapted, state, action)


class ReBAL(Learner):
    def __init__(self, model: DynamicsModel, encoder: TransitionEncoder):
        super().__init__(model)
        self.encoder = encoder
        self.cond_dim = encoder.hidden

    def cond_from_rows(self, s, a, s_next):
        return torch.zeros(s.shape[0], self.cond_dim)

    def fit_normalizer(self, s, a, s_next) -> None:
        super().fit_normalizer(s, a, s_next)
        # The GRU's hidden state enters as it is (mean 0, std 1), not standardised.
        self.model.in_mean[-self.cond_dim:] = 0.0
        self.model.in_std[-self.cond_dim:] = 1.0

    def _encode(self, s, a, s_next) -> torch.Tensor:
        m = self.model
        if s.shape[1] == 0:
            return torch.zeros(s.shape[0], self.cond_dim)
        rows = torch.cat([(s - m.in_mean[:STATE_DIM]) / m.in_std[:STATE_DIM], a,
                          (s_next - s - m.delta_mean) / m.delta_std], -1)
        return self.encoder(rows)

    def loss(self, window, past):
        s, a, s_next = window[S], window[A], window[S_NEXT]
        h = self._encode(s[:, :past], a[:, :past], s_next[:, :past])
        k = s.shape[1] - past
        return self.model.loss(s[:, past:], a[:, past:], s_next[:, past:], h[:, None].expand(-1, k, -1))

    def adapt(self, history):
        return self._encode(history[S], history[A], history[S_NEXT])

    def transition(self, state, action, cond):
        return self.model(state, action, cond)


LEARNERS = ("fadm", "grbal", "rebal")


def make_learner(kind: str, *, hidden: tuple[int, ...], members: int, bound: float, inner_lr: float,
                 gru_hidden: int, rollout_weight: float) -> Learner:
    """The method's learner over a fresh ``DynamicsModel``."""
    if kind == "fadm":
        return FADM(DynamicsModel(STATE_DIM, ACTION_DIM, FADM.cond_dim, hidden, members), bound=bound,
                    rollout_weight=rollout_weight)
    if kind == "grbal":
        return GrBAL(DynamicsModel(STATE_DIM, ACTION_DIM, 0, hidden, 1), inner_lr=inner_lr)
    if kind == "rebal":
        return ReBAL(DynamicsModel(STATE_DIM, ACTION_DIM, gru_hidden, hidden, 1),
                     TransitionEncoder(STATE_DIM, ACTION_DIM, gru_hidden))
    raise ValueError(f"unknown learner {kind!r}; valid: {', '.join(LEARNERS)}")
