"""The figure registry of a comparison: each figure is one file with ``draw(comparison, out_dir)``
returning the PNG's file name, plus one ``FIGURES`` entry. ``pipeline.compare`` draws them all.

``comparison`` has ``runs`` (each run folder's config, results and path, as
``pipeline.evaluation.compare.load_run`` reads them) and ``result`` (the aggregate
written to ``comparison.json``: records, splits, cases, methods, summary).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pipeline.evaluation.figures import fig3_bars, fig4_learning, fig6_boxes, reliable_profiles


@dataclass(frozen=True)
class Comparison:
    runs: list[dict]
    result: dict


FIGURES: dict[str, Callable[[Comparison, str], str]] = {
    "fig3": fig3_bars.draw,
    "fig4": fig4_learning.draw,
    "fig6": fig6_boxes.draw,
    "reliable": reliable_profiles.draw,
}
