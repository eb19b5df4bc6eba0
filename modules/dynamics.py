"""Learned dynamics for the model-based baselines (FADM, GrBAL, ReBAL): s' = s + f(s, a, c).

Plain ``nn.Module`` cores. Inputs and the predicted change of state are standardised with
statistics of the training data (``set_normalizer``), kept as buffers so a checkpoint
carries them. ``c`` is the method's conditioning: FADM's damage features, ReBAL's hidden
state (GrBAL has none: it adapts the weights instead).
"""

from __future__ import annotations

import torch
from tensordict import TensorDict
from tensordict.nn import EnsembleModule, TensorDictModule
from torch import nn
from torchrl.modules import MLP


class DynamicsModel(nn.Module):
    """``members`` MLPs (512x512 by default, as GrBAL's code) predicting the standardised
    change of state; ``forward`` returns the members' mean next state.

    One member is a plain MLP (``self.core``; GrBAL adapts its weights with
    ``torch.func.functional_call``). Several are tensordict's ``EnsembleModule`` over it
    (one vmapped call for every member), each trained on its own bootstrap batch.
    """

    def __init__(self, state_dim: int, action_dim: int, cond_dim: int = 0,
                 hidden: tuple[int, ...] = (512, 512), members: int = 1):
        super().__init__()
        self.state_dim, self.action_dim = state_dim, action_dim
        self.cond_dim, self.members = cond_dim, members
        in_dim = state_dim + action_dim + cond_dim
        core = MLP(in_features=in_dim, out_features=state_dim, num_cells=list(hidden),
                   activation_class=nn.ReLU)
        if members == 1:
            self.core = core
        else:
            self.ensemble = EnsembleModule(TensorDictModule(core, in_keys=["x"], out_keys=["y"]),
                                           num_copies=members, expand_input=False)
        for name, size in (("in_mean", in_dim), ("delta_mean", state_dim)):
            self.register_buffer(name, torch.zeros(size))
        for name, size in (("in_std", in_dim), ("delta_std", state_dim)):
            self.register_buffer(name, torch.ones(size))

    def trainable_parameters(self) -> list[nn.Parameter]:
        """The weights an optimizer updates (an ensemble's template module is never called)."""
        source = self.core if self.members == 1 else self.ensemble.params_td
        return list(source.parameters())

    def set_normalizer(self, inputs: torch.Tensor, deltas: torch.Tensor) -> None:
        """Statistics of (s, a, c) rows and of their s' - s."""
        self.in_mean.copy_(inputs.mean(0))
        self.in_std.copy_(inputs.std(0).clamp_min(1e-3))
        self.delta_mean.copy_(deltas.mean(0))
        self.delta_std.copy_(deltas.std(0).clamp_min(1e-4))

    def inputs(self, state, action, cond=None) -> torch.Tensor:
        parts = [state, action] + ([cond] if self.cond_dim else [])
        return (torch.cat(parts, -1) - self.in_mean) / self.in_std

    def members_delta(self, x: torch.Tensor, params=None, stacked: bool = False) -> torch.Tensor:
        """Standardised change of state from standardised inputs: [..] for one member (with
        ``params`` replacing the core's weights), [members, ..] for an ensemble (``stacked``:
        ``x`` has its own leading members dimension, one bootstrap batch per member)."""
        if self.members == 1:
            return self.core(x) if params is None else torch.func.functional_call(self.core, params, (x,))
        if not stacked:
            x = x.expand(self.members, *x.shape)
        td = TensorDict({"x": x}, batch_size=x.shape[:-1])
        return self.ensemble(td)["y"]

    def forward(self, state, action, cond=None, params=None):
        """The next state: s + the (members' mean) predicted change."""
        delta = self.members_delta(self.inputs(state, action, cond), params)
        if self.members > 1:
            delta = delta.mean(0)
        return state + delta * self.delta_std + self.delta_mean

    def loss(self, state, action, next_state, cond=None, params=None, stacked: bool = False) -> torch.Tensor:
        """Mean squared error of the standardised change of state (over members too)."""
        target = (next_state - state - self.delta_mean) / self.delta_std
        return (self.members_delta(self.inputs(state, action, cond), params, stacked) - target).pow(2).mean()


class TransitionEncoder(nn.Module):
    """ReBAL's recurrent part: a GRU reads the last M transitions (s, a, s' - s), standardised,
    and its final hidden state conditions the dynamics (it learns its own update rule)."""

    def __init__(self, state_dim: int, action_dim: int, hidden: int = 128):
        super().__init__()
        self.hidden = hidden
        self.gru = nn.GRU(2 * state_dim + action_dim, hidden, batch_first=True)

    def forward(self, transitions: torch.Tensor) -> torch.Tensor:
        """[batch, M, 2 s + a] -> [batch, hidden]."""
        _, h = self.gru(transitions)
        return h[-1]
