"""Fig. 3: MELV and MERP per stuck joint and case, one bar per method (median over seeds, min-max bars)."""

from __future__ import annotations

import os

from pipeline.evaluation.evaluate import fig3_records
from pipeline.evaluation.methods import method_order
from pipeline.evaluation.plots import plot_fig3

FILE = "fig3_bars.png"


def draw(comparison, out_dir: str) -> str:
    result = comparison.result
    plot_fig3({"records": fig3_records(result), "cases": result["cases"], "splits": result["splits"]},
              os.path.join(out_dir, FILE), "Methods over training seeds: median, min-max bars",
              methods=method_order(result["methods"]))
    return FILE
