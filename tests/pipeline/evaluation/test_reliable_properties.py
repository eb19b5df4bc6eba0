"""Property tests of the comparison's bootstrap intervals (``interval_estimates``, ``improvement``)
on random [runs >= 2, cells] score matrices in [0, 1].

"An interval contains its point estimate" is not guaranteed for a percentile bootstrap, so it is
not what these assert. The 2.5 and 97.5 percentiles of the replicates straddle the point only when
neither side of it holds more than 97.5 % of them, and for the median of cell means even the exact
bootstrap distribution can have more: 4,000 cells, each with runs (0, 0, 0, 0, 0, 0.1, 0.3, 1),
give a median of 0.175 and, at 400 replicates, an interval of [0.1625, 0.1625] (each cell's mean
falls below 0.175 in 52.5 % of resamples, so the median of the cells falls below it almost
always). For the IQM and the mean no counterexample was found, nor is a guarantee known; and with
finite replicates any percentile interval can miss its point by chance.
What holds for every matrix and every draw is tested instead:

* an interval collapses onto its point when no resample can differ (each cell's runs agree, for
  the aggregates; each cell's runs of one method all above, all below or all tied with the
  other's, for P(X > Y)): containment, where it is certain;
* the point and both ends lie within the aggregate of the cell-wise lowest and highest runs,
  since a stratified resample draws each cell's values from its own runs only, and the three
  aggregates grow with every value;
* low <= high.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rliable import metrics

from pipeline.evaluation.reliable import AGGREGATES, improvement, interval_estimates

SETTINGS = settings(max_examples=60, deadline=None)
REPS = 300  # fewer replicates than the comparison's 2,000: the properties hold for any number
POINT = {"IQM": metrics.aggregate_iqm, "median": metrics.aggregate_median, "mean": metrics.aggregate_mean}
EPS = 1e-12
"""The point (rliable's) and the replicates (vectorized) sum in different orders."""

# Scores as MELV / MERP are: anywhere in [0, 1], with the ties of real runs (0 for a fall, a few
# values that recur) mixed in.
SCORES = st.one_of(st.floats(0.0, 1.0), st.sampled_from([0.0, 0.25, 0.5, 1.0]))


@st.composite
def matrices(draw, runs: int | None = None, cells: int | None = None) -> np.ndarray:
    runs = draw(st.integers(2, 6)) if runs is None else runs
    cells = draw(st.integers(1, 12)) if cells is None else cells
    rows = draw(st.lists(st.lists(SCORES, min_size=cells, max_size=cells), min_size=runs, max_size=runs))
    return np.array(rows, dtype=np.float64)


@SETTINGS
@given(scores=matrices(), seed=st.integers(0, 2**16))
def test_every_aggregate_and_its_interval_lie_between_the_cellwise_lowest_and_highest_runs(scores, seed):
    runs = scores.shape[0]
    lowest = np.repeat(scores.min(0, keepdims=True), runs, axis=0)  # every run at its cell's lowest
    highest = np.repeat(scores.max(0, keepdims=True), runs, axis=0)
    out = interval_estimates({"X": scores}, reps=REPS, seed=seed)["X"]
    assert (out["runs"], out["cells"]) == scores.shape
    for name in AGGREGATES:
        point, low, high = out[name]
        assert point == pytest.approx(POINT[name](scores), abs=EPS)
        assert low <= high
        for value in (point, low, high):
            assert POINT[name](lowest) - EPS <= value <= POINT[name](highest) + EPS, (name, scores.tolist())


@SETTINGS
@given(cell_values=st.lists(SCORES, min_size=1, max_size=12), runs=st.integers(2, 6),
       seed=st.integers(0, 2**16))
def test_an_interval_collapses_onto_its_point_when_each_cells_runs_agree(cell_values, runs, seed):
    """The cells differ, so a resample that mixed cells (or an aggregate read from the wrong
    column) would move the interval off the point."""
    scores = np.tile(np.array(cell_values), (runs, 1))
    out = interval_estimates({"X": scores}, reps=REPS, seed=seed)["X"]
    for name in AGGREGATES:
        point, low, high = out[name]
        assert point == pytest.approx(POINT[name](scores), abs=EPS)
        assert low == pytest.approx(point, abs=EPS) and high == pytest.approx(point, abs=EPS), name


@st.composite
def separated_pairs(draw) -> tuple[np.ndarray, np.ndarray, float]:
    """(X, Y, P(X > Y)) where in each cell X's runs are all above Y's, all below, or both
    methods' runs one shared value (a tie, which counts half)."""
    cells = draw(st.integers(1, 10))
    runs_x, runs_y = draw(st.integers(2, 6)), draw(st.integers(2, 6))
    x, y, wins = np.empty((runs_x, cells)), np.empty((runs_y, cells)), []
    for c in range(cells):
        split = draw(st.floats(0.0, 1.0))
        below = st.floats(0.0, split, exclude_max=True) if split > 0 else st.nothing()
        above = st.floats(split, 1.0, exclude_min=True) if split < 1 else st.nothing()
        order = draw(st.sampled_from(["x above", "y above", "tie"]))
        if order == "tie" or split in (0.0, 1.0):  # at an end of [0, 1] only a tie has room
            x[:, c], y[:, c], win = split, split, 0.5
        else:
            hi, lo = (x, y) if order == "x above" else (y, x)
            hi[:, c] = [draw(above) for _ in range(len(hi))]
            lo[:, c] = [draw(below) for _ in range(len(lo))]
            win = 1.0 if order == "x above" else 0.0
        wins.append(win)
    return x, y, float(np.mean(wins))


@SETTINGS
@given(pair=separated_pairs(), seed=st.integers(0, 2**16))
def test_the_improvement_interval_collapses_onto_the_share_of_cells_won_when_cells_separate(pair, seed):
    x, y, share = pair
    (row,) = improvement({"X": x, "Y": y}, pairs=[("X", "Y", "a claim")], reps=REPS, seed=seed)
    point, low, high = row["P"]
    assert point == pytest.approx(share, abs=EPS)
    assert low == pytest.approx(share, abs=EPS) and high == pytest.approx(share, abs=EPS)
    assert row["runs"] == [len(x), len(y)]
    # The verdict follows the interval: settled exactly when X or Y wins more cells.
    assert row["verdict"] == ("X above" if share > 0.5 else "Y above" if share < 0.5 else "inconclusive")
