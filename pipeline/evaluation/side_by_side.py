"""One method per row, one comparison (robot) per column group: the test tasks' MELV and MERP of
several ``pipeline.compare`` folders side by side (issue 16's A1-against-Lite3 table)."""

from __future__ import annotations

import json
import os

from pipeline.evaluation.compare import metric_cell
from pipeline.evaluation.methods import method_order
from pipeline.world.errors import BadInput


def load_comparison(folder: str) -> dict:
    path = os.path.join(folder, "comparison.json")
    if not os.path.isfile(path):
        raise BadInput(f"{folder} has no comparison.json; give folders written by python -m pipeline.compare")
    with open(path) as f:
        return json.load(f)


def side_by_side_markdown(comparisons: dict[str, dict], split: str = "test", *, common: bool = False) -> str:
    """``comparisons``: label (e.g. the robot) -> a loaded ``comparison.json``. Each cell is
    ``metric_cell`` of ``summary.md``; '-' where that comparison lacks the method. ``common``
    keeps only the methods every comparison has (the table in docs/baselines.md: no A1-only rows)."""
    labels = list(comparisons)
    present = [set(c["summary"]) for c in comparisons.values()]
    methods = method_order(set.intersection(*present) if common else set.union(*present))
    head = " | ".join(f"{label} {split} {m}" for m in ("MELV", "MERP") for label in labels)
    lines = [f"| method | runs ({' / '.join(labels)}) | {head} |", "|---|---|" + "---|" * (2 * len(labels))]
    for method in methods:
        runs = "/".join(str(len(c["runs"].get(method, []))) for c in comparisons.values())
        cells = [metric_cell(c["summary"].get(method, {}).get(split), m) for m in ("MELV", "MERP")
                 for c in comparisons.values()]
        lines.append(f"| {method} | {runs} | {' | '.join(cells)} |")
    return "\n".join(lines) + "\n"
