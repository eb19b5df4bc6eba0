"""The claims table: each verdict follows its intervals (synthetic comparisons with a known
answer), and a claim whose methods are missing is left out."""

from __future__ import annotations

import numpy as np
import rliable  # noqa: F401  (a declared dependency: missing, it fails)

from pipeline.evaluation import claims
from pipeline.evaluation.reliable import reliable_stats

TASKS = ["HL_hip", "HL_knee", "HR_hip", "HR_knee"]
CASES = {"one": {}, "two": {}}


def _result(levels: dict[str, float], runs: int = 5, spread: float = 0.02, seed: int = 0,
            spreads: dict[str, float] | None = None, cell_noise: float = 0.01,
            runs_of: dict[str, int] | None = None) -> dict:
    """A comparison whose method m scores about ``levels[m]`` in every test cell; ``runs`` of
    each (a method of ``runs_of`` its own count), Ref-Only's all equal (it learns nothing)."""
    rng = np.random.default_rng(seed)
    records = []
    for method, level in levels.items():
        n = (runs_of or {}).get(method, runs)
        sd = (spreads or {}).get(method, spread)
        run_offsets = rng.normal(0, sd, n)
        for task in TASKS:
            for case in CASES:
                values = np.clip(level + run_offsets + rng.normal(0, cell_noise, n), 0, 1).tolist()
                if method == "Ref-Only":
                    values = values[:1] * n
                records.append({"method": method, "split": "test", "task": task, "case": case,
                                "runs": [f"{method}-{i}" for i in range(n)], "MELV_values": values,
                                "MERP_values": values})
    result = {"methods": list(levels), "splits": {"test": TASKS}, "cases": CASES, "records": records}
    result["reliable"] = reliable_stats(result, reps=500)
    return result


def _verdicts(result) -> dict[str, str]:
    return {c["claim"]: c["verdict"] for c in claims.judge_claims(result, "test")}


PAPER_LIKE = {"Ref-Only": 0.25, "Ref+MetaRL": 0.8, "Ref+FullSAC": 0.6, "Ref+PartSAC": 0.45,
              "NoRef+MetaRL": 0.02, "Foothold+MetaRL": 0.1, "REDQ": 0.4, "DT": 0.5, "GrBAL": 0.3,
              "FADM": 0.35, "ReBAL": 0.3}


def test_a_comparison_like_the_papers_makes_every_level_claim_hold():
    verdicts = _verdicts(_result(PAPER_LIKE))
    for text, verdict in verdicts.items():
        if "wider" not in text:
            assert verdict == claims.HOLDS, text


def test_reversed_orderings_fail():
    reversed_levels = {**PAPER_LIKE, "Ref+MetaRL": 0.45, "Ref+PartSAC": 0.8, "REDQ": 0.9,
                       "NoRef+MetaRL": 0.5, "DT": 0.95}
    verdicts = _verdicts(_result(reversed_levels))
    assert verdicts["MetaRL above FullSAC above PartSAC (the ablation order)"] == claims.FAILS
    assert verdicts["REDQ reaches about half of MetaRL's MELV"] == claims.FAILS
    assert verdicts["NoRef fails (no reference: the robot does not walk)"] == claims.FAILS
    assert verdicts["The model-based methods and DT are relatively poor"] == claims.FAILS


def test_equal_methods_are_inconclusive():
    levels = {**PAPER_LIKE, "Ref+FullSAC": 0.8, "Ref+PartSAC": 0.8}
    # Cells independent (no run offset shared across cells): the stratified bootstrap treats
    # cells as independent, so with a shared offset an equal pair can look ordered.
    verdicts = _verdicts(_result(levels, spread=0.0, cell_noise=0.05))
    assert verdicts["MetaRL above FullSAC above PartSAC (the ablation order)"] == claims.INCONCLUSIVE


def test_a_method_of_one_run_makes_every_claim_on_it_inconclusive():
    """One run's interval is a point: the paper-like levels would hold, but not on one seed."""
    one_run = {"Ref+PartSAC": 1, "REDQ": 1, "NoRef+MetaRL": 1, "Foothold+MetaRL": 1}
    judged = {c["claim"]: c for c in claims.judge_claims(_result(PAPER_LIKE, runs_of=one_run), "test")}
    for text in ("MetaRL above FullSAC above PartSAC (the ablation order)",
                 "NoRef fails (no reference: the robot does not walk)",
                 "Foothold is the worst (of the ablations that keep the RAG)",
                 "REDQ reaches about half of MetaRL's MELV", "REDQ is wider over seeds than MetaRL"):
        assert judged[text]["verdict"] == claims.INCONCLUSIVE, text
    assert "fewer than 2 runs" in judged["REDQ reaches about half of MetaRL's MELV"]["figure"]
    assert "Ref+PartSAC: fewer than 2 runs" in judged[
        "MetaRL above FullSAC above PartSAC (the ablation order)"]["figure"]
    assert judged["The model-based methods and DT are relatively poor"]["verdict"] == claims.HOLDS


def test_the_spread_claim_reads_the_runs_spread():
    wide = _result(PAPER_LIKE, runs=8, spreads={"REDQ": 0.15, "Ref+MetaRL": 0.005})
    narrow = _result(PAPER_LIKE, runs=8, spreads={"REDQ": 0.005, "Ref+MetaRL": 0.15})
    text = "REDQ is wider over seeds than MetaRL"
    assert _verdicts(wide)[text] == claims.HOLDS
    assert _verdicts(narrow)[text] == claims.FAILS


def test_a_claim_without_its_methods_is_left_out_and_the_table_lists_the_rest():
    result = _result({"Ref-Only": 0.25, "Ref+MetaRL": 0.8, "NoRef+MetaRL": 0.02})
    judged = claims.judge_claims(result, "test")
    assert [c["claim"] for c in judged] == ["NoRef fails (no reference: the robot does not walk)"]
    table = claims.claims_markdown(judged)
    assert "**holds**" in table and table.count("\n") == 3


def test_foothold_alone_or_with_only_ref_only_is_left_out():
    """Foothold's claim compares it with the other ablations that keep the RAG; a comparison
    of one Foothold run (``compare --train --recipes foothold_meta_sac``) has none."""
    for levels in ({"Foothold+MetaRL": 0.1}, {"Foothold+MetaRL": 0.1, "Ref-Only": 0.25},
                   {"Foothold+MetaRL": 0.1, "GrBAL": 0.3}):
        assert claims.judge_claims(_result(levels), "test") == []


def test_foothold_is_judged_against_the_ablations_not_the_baselines():
    """The paper's claim is about its ablations (Section IV-B): a baseline below Foothold
    (here GrBAL, which keeps the RAG too) neither weakens it nor is named as the weakest."""
    text = "Foothold is the worst (of the ablations that keep the RAG)"
    judged = {c["claim"]: c for c in claims.judge_claims(
        _result({**PAPER_LIKE, "GrBAL": 0.05, "ReBAL": 0.05}), "test")}
    assert judged[text]["verdict"] == claims.HOLDS
    assert "the weakest other ablation: Ref+PartSAC" in judged[text]["figure"]
