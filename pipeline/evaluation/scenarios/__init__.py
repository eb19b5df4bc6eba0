"""The scenario-figure registry (``python -m pipeline.figures NAME``): per figure, the
trained runs it needs (``RUNS``: key -> ``FigureRun``) and its ``draw(run_dirs, out_dir)``.

A new figure is a file here with ``RUNS`` and ``draw`` plus one ``SCENARIOS`` entry; a figure
that reads only its runs' ``results.json`` sets ``NEEDS_CHECKPOINT = False``.
"""

from __future__ import annotations

from pipeline.evaluation.scenarios import (
    fig5_stepping,
    fig8_diagonal,
    fig9_rough,
    fig10_latent,
    fig11_k_joints,
    fig12_pairs,
)

SCENARIOS = {
    "fig5": fig5_stepping,
    "fig8": fig8_diagonal,
    "fig9": fig9_rough,
    "fig10": fig10_latent,
    "fig11": fig11_k_joints,
    "fig12": fig12_pairs,
}
