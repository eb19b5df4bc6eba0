"""What a comparison cost: each run's wall time as its ``results.json`` records it (``wall_s``),
per method and for the whole comparison, written by ``pipeline.compare`` to ``costs.md``.

A run's training loop is ``wall_s["train"]`` where the recipe records it (the model-free
recipes and the DT), else the sum of the loop's recorded parts, ``LOOP_PARTS``: collection
plus model fitting for the model-based recipes, which alternate the two, and collection plus
updates for model-free runs written before ``train`` was recorded. Evaluation and
diagnostics are added where a recipe records them. Model-free runs written before meta-SAC
timed its final evaluation record none, so such a run is longer than its loop by a few minutes
that this table cannot show. Since the closing diagnostics run beside the evaluation, a run's
``diagnose`` is its mid-run diagnostics plus the wait for the closing ones after it.
"""

from __future__ import annotations

PARTS = ("loop", "evaluate", "diagnose")
LOOP_PARTS = ("collect", "update", "fit")


def run_costs(wall_s: dict | None) -> dict[str, float | None]:
    """One run's loop, evaluation and diagnostics in seconds (None where not recorded)."""
    wall_s = wall_s or {}
    if "train" in wall_s:
        loop = float(wall_s["train"])
    else:  # None where nothing was trained (Ref-Only)
        loop = _sum(wall_s.get(part) for part in LOOP_PARTS)
    return {"loop": loop, "evaluate": wall_s.get("evaluate"), "diagnose": wall_s.get("diagnose")}


def comparison_costs(runs: list[dict], order: list[str]) -> dict:
    """Per run and per method (in ``order``) its costs, and the sums over the comparison."""
    per_run = {run["name"]: {"method": run["method"], **run_costs(run["results"].get("wall_s"))}
               for run in runs}
    per_method = {}
    for method in order:
        mine = [c for c in per_run.values() if c["method"] == method]
        if mine:
            per_method[method] = {"runs": len(mine), **{p: _sum(c[p] for c in mine) for p in PARTS}}
    total = {p: _sum(c[p] for c in per_run.values()) for p in PARTS}
    return {"runs": per_run, "methods": per_method, "total": total}


def _sum(values) -> float | None:
    present = [float(v) for v in values if v is not None]
    return sum(present) if present else None


def costs_markdown(costs: dict) -> str:
    """Per method the sums over its runs, the comparison's total, then every run."""
    def cells(c):
        return " | ".join("-" if c[p] is None else f"{c[p] / 60:,.1f}" for p in PARTS)

    parts = "training loop (min) | evaluation (min) | diagnostics (min) |"
    lines = [f"| method | runs | {parts}", "|---|---|---|---|---|"]
    for method, c in costs["methods"].items():
        lines.append(f"| {method} | {c['runs']} | {cells(c)} |")
    lines += [f"| **all** | {len(costs['runs'])} | {cells(costs['total'])} |", "",
              "'-': not recorded by the recipe (the model-free recipes do not time their final "
              "evaluation).", "", f"| run | method | {parts}", "|---|---|---|---|---|"]
    for name, c in sorted(costs["runs"].items()):
        lines.append(f"| `{name}` | {c['method']} | {cells(c)} |")
    return "\n".join(lines) + "\n"
