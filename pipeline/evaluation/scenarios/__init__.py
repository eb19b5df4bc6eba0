"""The scenario-figure registry (``python -m pipeline.figures NAME``): per figure, the
trained runs it needs (recipe, seed at the preset) and its ``draw(run_dirs, out_dir)``.

A new figure is a file here with ``RUNS`` and ``draw`` plus one ``SCENARIOS`` entry.
"""

from __future__ import annotations

from pipeline.evaluation.scenarios import fig5_stepping

SCENARIOS = {
    "fig5": fig5_stepping,
}
