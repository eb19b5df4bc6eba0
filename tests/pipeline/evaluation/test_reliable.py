"""The comparison's statistics: the vectorized bootstrap against rliable's own, the verdicts,
and the score matrices read from a comparison's records."""

from __future__ import annotations

import numpy as np
import pytest
from rliable import metrics as rliable_metrics

from pipeline.evaluation import reliable


def _scores(rng, runs=3, cells=8, shift=0.0, ties=False):
    s = np.clip(rng.normal(0.6 + shift, 0.1, size=(runs, cells)), 0, 1)
    return np.round(s, 1) if ties else s


def test_vectorized_aggregates_equal_rliables_on_every_replicate():
    rng = np.random.default_rng(0)
    samples = reliable.stratified_resample(_scores(rng, runs=5), 20, rng)
    got = reliable.aggregates(samples)
    for replicate, row in zip(samples, got):
        expected = [rliable_metrics.aggregate_iqm(replicate), rliable_metrics.aggregate_median(replicate),
                    rliable_metrics.aggregate_mean(replicate)]
        assert np.allclose(row, expected)


@pytest.mark.parametrize("ties", [False, True])
def test_vectorized_improvement_probability_equals_rliables(ties):
    rng = np.random.default_rng(1)
    for _ in range(10):
        x, y = _scores(rng, runs=3, ties=ties), _scores(rng, runs=4, shift=0.05, ties=ties)
        assert np.isclose(reliable.improvement_probability(x, y),
                          rliable_metrics.probability_of_improvement(x, y))
    same = _scores(rng)
    assert reliable.improvement_probability(same, same) == pytest.approx(0.5)


def test_stratified_resample_keeps_each_cells_own_runs():
    scores = np.arange(12, dtype=float).reshape(3, 4)  # cell c holds c, 4 + c, 8 + c
    samples = reliable.stratified_resample(scores, 50, np.random.default_rng(0))
    assert samples.shape == (50, 3, 4)
    for cell in range(4):
        assert set(np.unique(samples[..., cell])) <= {cell, 4 + cell, 8 + cell}


def test_intervals_agree_with_rliables_bootstrap():
    from rliable import library

    rng = np.random.default_rng(2)
    scores = {"A": _scores(rng, runs=5)}
    ours = reliable.interval_estimates(scores, reps=2000, seed=0)["A"]["IQM"]
    _, theirs = library.get_interval_estimates(
        scores, lambda s: np.array([rliable_metrics.aggregate_iqm(s)]), reps=500,
        random_state=np.random.RandomState(0))
    assert ours[1] == pytest.approx(theirs["A"][0, 0], abs=0.02)
    assert ours[2] == pytest.approx(theirs["A"][1, 0], abs=0.02)
    assert ours[1] < ours[0] < ours[2]


def test_adding_a_method_leaves_the_others_intervals_as_they_were():
    rng = np.random.default_rng(3)
    scores = {"A": _scores(rng, runs=5), "B": _scores(rng, runs=3, shift=0.1)}
    more = {"C": _scores(rng, runs=3), **scores}  # C first: a shared stream would shift A and B
    for kind in (reliable.interval_estimates, reliable.performance_profiles):
        before, after = kind(scores, reps=200), kind(more, reps=200)
        assert before["A"] == after["A"] and before["B"] == after["B"]
    pairs = [("A", "B", "a"), ("C", "A", "c")]
    assert reliable.improvement(scores, pairs, reps=200) == reliable.improvement(more, pairs, reps=200)[:1]


def test_verdicts_follow_the_interval():
    rng = np.random.default_rng(3)
    far = {"Ref+MetaRL": _scores(rng, shift=0.3), "REDQ": _scores(rng)}
    near = {"Ref+MetaRL": _scores(rng), "REDQ": _scores(rng)}
    (clear,) = reliable.improvement(far, reps=500)
    (unclear,) = reliable.improvement(near, reps=500)
    assert clear["verdict"] == "X above" and clear["P"][1] > 0.5
    assert unclear["verdict"] == "inconclusive" and unclear["P"][1] <= 0.5 <= unclear["P"][2]
    assert reliable.settled(0.1, 0.4) == "Y above"
    assert reliable.improvement(far, reps=500) == reliable.improvement(far, reps=500)  # seeded
    (one_seed,) = reliable.improvement({m: s[:1] for m, s in far.items()}, reps=500)
    assert one_seed["P"][1] > 0.5 and one_seed["runs"] == [1, 1]
    assert one_seed["verdict"] == "inconclusive"  # its interval is one seed's, not one over seeds


def _record(method, split, task, case, runs, values):
    return {"method": method, "split": split, "task": task, "case": case, "runs": runs,
            "MELV_values": values, "MERP_values": values}


def test_score_matrices_are_runs_by_cells_of_one_split():
    result = {"methods": ["A", "B"], "splits": {"test": ["HL_knee", "HR_knee"]},
              "cases": {"one": {}, "two": {}}, "records": []}
    for i, (task, case) in enumerate([(t, c) for t in ("HL_knee", "HR_knee") for c in ("one", "two")]):
        result["records"].append(_record("A", "test", task, case, ["a1", "a0"], [1.0 + i, float(i)]))
        result["records"].append(_record("B", "test", task, case, ["b0"], [0.5]))
        result["records"].append(_record("A", "train", task, case, ["a0"], [9.0]))  # another split
    result["records"].append(_record("B", "test", "HL_knee", "one", ["b1"], [0.7]))  # b1 lacks cells
    scores = reliable.score_matrices(result, "test")
    assert scores["A"].tolist() == [[0.0, 1.0, 2.0, 3.0], [1.0, 2.0, 3.0, 4.0]]  # runs sorted: a0, a1
    assert scores["B"].tolist() == [[0.5] * 4]


def test_the_projects_pairs_are_reported_beside_the_papers_and_marked():
    rng = np.random.default_rng(4)
    scores = {"Ref+MetaRL": _scores(rng), "REDQ": _scores(rng),
              "Ref+MetaREDQ": _scores(rng, shift=0.3), "REDQ-train": _scores(rng)}
    pairs = {(p["x"], p["y"]): p for p in reliable.improvement(scores, reps=200)}
    assert ("Ref+MetaRL", "REDQ") in pairs  # the paper's
    assert pairs[("Ref+MetaREDQ", "Ref+MetaRL")]["verdict"] == "X above"
    assert pairs[("Ref+MetaREDQ", "REDQ")]["claim"].startswith("beyond the paper")
    assert pairs[("REDQ", "REDQ-train")]["claim"].startswith("control")
    assert ("REDQ", "REDQ-NoRef") not in pairs  # a pair whose method did not run is left out


def _at(level: float, runs: int = 3, cells: int = 8, seed: int = 0) -> np.ndarray:
    return np.clip(level + 0.01 * np.random.default_rng(seed).standard_normal((runs, cells)), 0, 1)


def test_the_oracles_gain_is_settled_above_zero_only_where_its_interval_is():
    scores = {"oracle": _at(0.8), "memoryless": _at(0.7, seed=1), "same": _at(0.7, seed=2)}
    clear = reliable.gain(scores, "oracle", "memoryless")
    assert clear["gain"][0] == pytest.approx(0.1, abs=0.02) and clear["settled_above_zero"]
    assert clear["gain"][1] <= clear["gain"][0] <= clear["gain"][2]
    level = reliable.gain(scores, "same", "memoryless")
    assert level["gain"][1] < 0 < level["gain"][2] and not level["settled_above_zero"]
    one_run = reliable.gain({"oracle": _at(0.8, runs=1), "memoryless": scores["memoryless"]},
                            "oracle", "memoryless")
    assert not one_run["settled_above_zero"]  # one run's interval is a point: no verdict on it


def test_gain_recovered_is_the_methods_share_of_the_oracles_gain():
    scores = {"oracle": _at(0.8), "memoryless": _at(0.6, seed=1), "half": _at(0.7, seed=2),
              "none": _at(0.6, seed=3), "worse": _at(0.5, seed=4)}
    share = {m: reliable.gain_recovered(scores, m, "memoryless", "oracle")["recovered"]
             for m in ("half", "none", "worse", "oracle")}
    assert share["half"][0] == pytest.approx(0.5, abs=0.1) and share["half"][1] < 0.5 < share["half"][2]
    assert share["none"][0] == pytest.approx(0.0, abs=0.1)
    assert share["worse"][2] < 0  # below the memoryless policy: a negative share, settled
    assert share["oracle"][0] == pytest.approx(1.0)
    flat = reliable.gain_recovered({**scores, "oracle": _at(0.6, seed=5)}, "half", "memoryless",
                                   "oracle")
    assert flat["replicates_without_oracle_gain"] > 0.2  # an oracle that gains nothing: said, not hidden
