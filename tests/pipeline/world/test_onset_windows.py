"""Random onset and the scores after it: the draw, its stream, and the windows after onset."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.world.env_config import EnvConfig, onset_rng
from pipeline.world.episode import after_onset


def test_a_drawn_onset_lies_in_its_range_and_repeats_per_seed():
    config = EnvConfig(episode_seconds=20.0, onset_range=(2.0, 8.0))
    draws = [config.episode_onset(onset_rng(seed)) for seed in range(200)]
    assert all(2.0 <= d < 8.0 for d in draws) and np.ptp(draws) > 5.0
    assert draws == [config.episode_onset(onset_rng(seed)) for seed in range(200)]
    fixed = EnvConfig(onset_seconds=3.0)
    assert fixed.episode_onset(onset_rng(0)) == 3.0 and EnvConfig().episode_onset(onset_rng(0)) is None


def _terms(values):
    terms = np.zeros((len(values), 6))
    terms[:, 0] = values
    terms[:, 1] = 2 * np.asarray(values)
    return terms


def test_after_onset_scores_the_window_and_the_rest_apart():
    values = [0.0] * 10 + [1.0] * 5 + [0.5] * 15  # onset at step 10, a window of 5 steps
    out = after_onset(_terms(values), onset_step=10, nominal_steps=30, window=5, fell=False)
    assert out["MELV_window"] == pytest.approx(1.0) and out["MERP_window"] == pytest.approx(2.0)
    assert out["MELV_rest"] == pytest.approx(0.5) and out["fell_in_window"] is False


def test_a_fall_inside_the_window_counts_the_missing_steps_as_zero():
    out = after_onset(_terms([1.0] * 12), onset_step=10, nominal_steps=30, window=5, fell=True)
    assert out["fell_in_window"] is True
    assert out["MELV_window"] == pytest.approx(2 / 5)  # 2 steps walked of the window's 5
    assert out["MELV_rest"] == 0.0
    late = after_onset(_terms([1.0] * 20), onset_step=10, nominal_steps=30, window=5, fell=True)
    assert late["fell_in_window"] is False  # fell after the window


def test_a_window_cut_by_the_episodes_end_counts_what_it_has():
    out = after_onset(_terms([1.0] * 30), onset_step=28, nominal_steps=30, window=5, fell=False)
    assert out["MELV_window"] == pytest.approx(1.0) and out["MELV_rest"] is None


def test_onset_fraction_leaves_the_other_episodes_faulty_from_the_start():
    config = EnvConfig(onset_range=(2.0, 8.0), onset_fraction=0.3)
    rng = onset_rng(0)
    draws = [config.episode_onset(rng) for _ in range(2000)]
    share = sum(d is not None for d in draws) / len(draws)
    assert 0.26 < share < 0.34 and all(2.0 <= d < 8.0 for d in draws if d is not None)
