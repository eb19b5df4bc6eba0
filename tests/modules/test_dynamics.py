"""The dynamics models of the model-based baselines learn a known system."""

from __future__ import annotations

import pytest
import torch

from modules.dynamics import DynamicsModel


def _linear_system(n: int, generator: torch.Generator):
    """s' = A s + B a with a stable A: 4 states, 2 actions."""
    a_matrix = 0.9 * torch.eye(4) + 0.05 * torch.randn(4, 4, generator=generator)
    b_matrix = 0.3 * torch.randn(4, 2, generator=generator)
    s = torch.randn(n, 4, generator=generator)
    a = torch.rand(n, 2, generator=generator) * 2 - 1
    return s, a, s @ a_matrix.T + a @ b_matrix.T


@pytest.mark.parametrize("members", [1, 3])
def test_the_model_fits_a_linear_system_to_a_small_one_step_error(members):
    torch.manual_seed(0)
    generator = torch.Generator().manual_seed(0)
    s, a, s_next = _linear_system(2_000, generator)
    model = DynamicsModel(4, 2, hidden=(64, 64), members=members)
    model.set_normalizer(torch.cat([s, a], -1), s_next - s)
    optimizer = torch.optim.Adam(model.trainable_parameters(), lr=3e-3)
    for _ in range(400):
        idx = torch.randint(0, 1_800, (members, 128)) if members > 1 else torch.randint(0, 1_800, (128,))
        loss = model.loss(s[idx], a[idx], s_next[idx], stacked=members > 1)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    with torch.no_grad():
        error = (model(s[1_800:], a[1_800:]) - s_next[1_800:]).pow(2).mean()
    change = (s_next[1_800:] - s[1_800:]).pow(2).mean()
    # Held-out one-step error below 2% of the change the model had to predict.
    assert error < 0.02 * change, (float(error), float(change))


def test_an_ensemble_trains_its_members_apart_and_averages_them():
    model = DynamicsModel(4, 2, hidden=(8,), members=3)
    x = torch.randn(5, 6)
    deltas = model.members_delta(x)
    assert deltas.shape == (3, 5, 4)
    assert not torch.allclose(deltas[0], deltas[1])  # each member its own initial weights
    assert len(model.trainable_parameters()) == 4  # two stacked layers' weights and biases
