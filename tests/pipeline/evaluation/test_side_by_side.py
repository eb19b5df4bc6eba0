"""The A1-against-Lite3 table: one row per method, each comparison's cells with their seed range."""

import json

import pytest

from pipeline import side_by_side


def _comparison(folder, methods):
    """A comparison.json as pipeline.compare writes it, reduced to what the table reads."""
    summary, runs = {}, {}
    for method, per_run in methods.items():
        names = [f"{method}-seed{i}" for i in range(len(per_run))]
        runs[method] = names
        summary[method] = {"test": {"MELV_mean_of_medians": sum(per_run) / len(per_run),
                                    "MERP_mean_of_medians": 0.9, "cells": 8,
                                    "MELV_per_run": dict(zip(names, per_run)),
                                    "MERP_per_run": dict.fromkeys(names, 0.9)}}
    folder.mkdir()
    (folder / "comparison.json").write_text(json.dumps({"summary": summary, "runs": runs}))
    return str(folder)


def test_each_method_gets_each_robots_cells_in_registry_order(tmp_path, capsys):
    a1 = _comparison(tmp_path / "a1", {"REDQ": [0.8, 0.86], "Ref-Only": [0.25]})
    lite3 = _comparison(tmp_path / "lite3", {"REDQ": [0.5, 0.6, 0.7]})
    out = tmp_path / "table.md"
    assert side_by_side.main([f"A1={a1}", f"Lite3={lite3}", "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0] == ("| method | runs (A1 / Lite3) | A1 test MELV | Lite3 test MELV | A1 test MERP | "
                        "Lite3 test MERP |")
    assert lines[2] == "| Ref-Only | 1/0 | 0.250 | - | 0.900 | - |"  # the registry puts Ref-Only first
    assert lines[3] == ("| REDQ | 2/3 | 0.830 [0.800, 0.860] | 0.600 [0.500, 0.700] | "
                        "0.900 [0.900, 0.900] | 0.900 [0.900, 0.900] |")
    assert capsys.readouterr().out == out.read_text()


def test_common_drops_the_methods_one_comparison_lacks(tmp_path, capsys):
    a1 = _comparison(tmp_path / "a1", {"REDQ": [0.8], "Ref-Only": [0.25], "DT": [0.6]})
    lite3 = _comparison(tmp_path / "lite3", {"REDQ": [0.5], "Ref-Only": [0.4]})
    assert side_by_side.main([f"A1={a1}", f"Lite3={lite3}", "--common"]) == 0
    rows = capsys.readouterr().out.splitlines()[2:]
    assert [row.split(" | ")[0] for row in rows] == ["| Ref-Only", "| REDQ"]
    assert all(" - " not in row for row in rows)


@pytest.mark.parametrize("args, expected", [
    (["results/comparison-quick"], "is not LABEL=DIR"),
    (["A1=/nonexistent"], "/nonexistent has no comparison.json"),
])
def test_bad_input_is_one_line_and_writes_nothing(args, expected, tmp_path, capsys):
    out = tmp_path / "table.md"
    assert side_by_side.main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0]
    assert not out.exists()


def test_the_committed_comparison_reads(tmp_path):
    """The real A1 folder: every method it summarises gets a row."""
    from pathlib import Path

    folder = Path(__file__).resolve().parents[3] / "results" / "comparison-quick"
    table = side_by_side.side_by_side_markdown({"A1": side_by_side.load_comparison(str(folder))})
    methods = json.loads((folder / "comparison.json").read_text())["summary"]
    assert len(table.splitlines()) == 2 + len(methods)
