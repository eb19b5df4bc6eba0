"""A comparison's costs: each recipe's recorded wall times read as a loop, summed per method."""

from __future__ import annotations

from pipeline.evaluation import costs


def _run(name, method, wall_s):
    return {"name": name, "method": method, "results": {"wall_s": wall_s}}


def test_a_runs_loop_is_its_train_time_else_the_sum_of_its_recorded_parts():
    assert costs.run_costs({"train": 100.0, "update": 80.0, "collect": 10.0, "fit": 9.0})["loop"] == 100.0
    mb = costs.run_costs({"collect": 300.0, "fit": 60.0, "evaluate": 200.0})
    assert mb == {"loop": 360.0, "evaluate": 200.0, "diagnose": None}
    assert costs.run_costs({"collect": 20.0, "update": 500.0})["loop"] == 520.0  # before `train`
    assert costs.run_costs({"evaluate": 40.0})["loop"] is None  # Ref-Only trains nothing
    assert costs.run_costs(None) == {"loop": None, "evaluate": None, "diagnose": None}


def test_sums_per_method_and_over_the_comparison_in_the_given_order():
    runs = [_run("b0", "B", {"train": 600.0, "diagnose": 60.0}), _run("a0", "A", {"evaluate": 30.0}),
            _run("b1", "B", {"train": 1200.0}), _run("c0", "C", {"collect": 120.0, "fit": 60.0,
                                                                  "evaluate": 90.0})]
    got = costs.comparison_costs(runs, ["A", "B", "C", "unrun"])
    assert list(got["methods"]) == ["A", "B", "C"]
    assert got["methods"]["B"] == {"runs": 2, "loop": 1800.0, "evaluate": None, "diagnose": 60.0}
    assert got["total"] == {"loop": 1980.0, "evaluate": 120.0, "diagnose": 60.0}
    text = costs.costs_markdown(got)
    assert "| B | 2 | 30.0 | - | 1.0 |" in text
    assert "| **all** | 4 | 33.0 | 2.0 | 1.0 |" in text
    assert "| `c0` | C | 3.0 | 1.5 | - |" in text
