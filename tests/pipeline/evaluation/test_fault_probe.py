"""The information bound's probe reads an encoded label, not noise, and not the episode."""

import numpy as np
import pytest

from pipeline.evaluation.fault_probe import context_summary, correlations, grouped_probe

CLASSES, EPISODES, PER_EPISODE = 4, 40, 5


def _labels_and_groups():
    episode_label = np.arange(EPISODES) % CLASSES
    groups = np.repeat(np.arange(EPISODES), PER_EPISODE)
    return episode_label[groups], groups


def test_reads_an_encoded_label_near_one():
    y, groups = _labels_and_groups()
    rng = np.random.default_rng(0)
    X = rng.standard_normal((len(y), 6))
    X[:, 0] += 4.0 * y  # the label, well above the noise
    assert grouped_probe(X, y, groups)["best"] > 0.95


def test_noise_reads_near_chance():
    y, groups = _labels_and_groups()
    X = np.random.default_rng(1).standard_normal((len(y), 6))
    scores = grouped_probe(X, y, groups)
    assert max(scores["logistic"], scores["boosted"]) == scores["best"]
    assert scores["best"] < 1.0 / CLASSES + 0.15


def test_an_episode_signature_does_not_leak_through_the_folds():
    """Each episode's samples share a random signature: a probe scored on samples of episodes it
    trained on reads the label from it (shuffled folds, near 1); grouped by episode it cannot."""
    from sklearn.model_selection import KFold, cross_val_score
    from sklearn.neighbors import KNeighborsClassifier

    episodes = 160
    groups = np.repeat(np.arange(episodes), 3)
    y = (np.arange(episodes) % CLASSES)[groups]
    rng = np.random.default_rng(2)
    X = (rng.standard_normal((episodes, 6)) * 3.0)[groups] + 0.01 * rng.standard_normal((len(y), 6))
    shuffled = KFold(5, shuffle=True, random_state=0)
    assert cross_val_score(KNeighborsClassifier(1), X, y, cv=shuffled).mean() > 0.9  # the trap is real
    assert grouped_probe(X, y, groups)["best"] < 1.0 / CLASSES + 0.12


def test_too_few_episodes_for_the_folds_is_refused():
    with pytest.raises(ValueError, match="cannot fill 5 folds"):
        grouped_probe(np.zeros((8, 2)), np.arange(8) % 2, np.arange(8) % 4)


def test_correlations_and_summary_shapes_and_values():
    t = np.linspace(0, 4 * np.pi, 200)
    window = np.stack([np.sin(t), np.sin(t + np.pi), np.full_like(t, 0.3)], 1)
    corr = correlations(window)
    assert corr.shape == (3,)
    assert corr[0] == pytest.approx(-1.0, abs=1e-6)  # antiphase
    assert corr[1] == 0.0 and corr[2] == 0.0  # the constant column
    summary = context_summary(window)
    assert summary.shape == (12,)
    assert summary[2] == pytest.approx(0.3) and summary[5] == pytest.approx(0.0)
