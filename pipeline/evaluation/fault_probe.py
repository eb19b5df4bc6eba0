"""The information bound's probe: how well a fault's label can be read from some input, by
scikit-learn classifiers scored on episodes they did not see (issue 58's item 4).

Episodes, not samples, are the unit: two states of one episode share its fault's exact value and
its gait's drift, so a probe scored on samples of episodes it trained on reads the episode, not the
fault. The folds are therefore grouped by episode.
"""

from __future__ import annotations

import numpy as np

PROBES = ("logistic", "boosted")
"""A standardized logistic regression (linear) and a histogram gradient-boosted tree ensemble
(nonlinear); an input's accuracy is the better of the two."""


def grouped_probe(X: np.ndarray, y: np.ndarray, groups: np.ndarray, folds: int = 5) -> dict[str, float]:
    """Each probe's accuracy under ``folds``-fold cross-validation grouped by ``groups`` (no group in
    both a training and its scoring fold), and the better one as ``best``."""
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GroupKFold, cross_val_score
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    count = len(np.unique(groups))
    if count < folds:
        raise ValueError(f"{count} groups cannot fill {folds} folds; valid: at least {folds} groups")
    models = {"logistic": make_pipeline(StandardScaler(), LogisticRegression(max_iter=3000)),
              "boosted": HistGradientBoostingClassifier(max_iter=100, random_state=0)}
    cv = GroupKFold(folds)
    scores = {name: round(float(cross_val_score(models[name], X, y, groups=groups, cv=cv).mean()), 3)
              for name in PROBES}
    return {**scores, "best": max(scores.values())}


def correlations(window: np.ndarray) -> np.ndarray:
    """The upper triangle of the correlation matrix of ``window``'s columns ([steps, columns]);
    0 for a pair with a constant column (a stuck joint's angle)."""
    centred = window - window.mean(0)
    scale = np.sqrt((centred ** 2).sum(0))
    scale[scale < 1e-9] = np.inf
    corr = (centred.T @ centred) / np.outer(scale, scale)
    return corr[np.triu_indices(window.shape[1], 1)]


def context_summary(states: np.ndarray) -> np.ndarray:
    """A context of ``len(states) - 1`` transitions (consecutive states [steps + 1, dim]) as the mean
    and standard deviation of s and of s' - s: what a set-based encoder could average."""
    s, s_next = states[:-1], states[1:]
    return np.concatenate([s.mean(0), s.std(0), (s_next - s).mean(0), (s_next - s).std(0)])
