"""The method registry: every method a recipe trains (or Ref-Only), in the order of tables and plots.

A new method is a recipe file in ``recipes/`` plus one ``METHODS`` entry; the comparison
harness (``pipeline.compare``), its figures and its inference table read this registry,
and a test fails when a recipe is missing from it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Method:
    recipe: str
    """The file ``recipes/<recipe>.py`` and the run names' recipe part."""
    label: str
    """The name in results, tables and plots."""
    residual: str
    """What the action means: a key of ``pipeline.envs.stack.RESIDUALS``."""
    loss: str | None
    """A key of ``pipeline.learn.losses.LOSSES``; None for a method that does not learn
    (Ref-Only) or learns with its recipe's own loss (DT: TorchRL's ``DTLoss``; the
    model-based methods: their dynamics model's, ``pipeline.learn.mbrl.learners``)."""
    color: str
    """Its colour in every comparison plot (a matplotlib colour)."""


METHODS: tuple[Method, ...] = (
    Method("ref_only", "Ref-Only", "joint", None, "C0"),
    Method("meta_sac", "Ref+MetaRL", "joint", "meta_sac", "C1"),
    Method("full_sac", "Ref+FullSAC", "joint", "meta_sac", "C2"),
    Method("part_sac", "Ref+PartSAC", "joint", "meta_sac", "C3"),
    Method("redq", "REDQ", "joint", "redq", "C4"),
    Method("noref_meta_sac", "NoRef+MetaRL", "standing", "meta_sac", "C5"),
    Method("foothold_meta_sac", "Foothold+MetaRL", "foothold", "meta_sac", "C6"),
    Method("decision_transformer", "DT", "joint", None, "C7"),
    Method("fadm", "FADM", "joint", None, "C8"),
    Method("grbal", "GrBAL", "joint", None, "C9"),
    Method("rebal", "ReBAL", "joint", None, "saddlebrown"),
    Method("redq_train_tasks", "REDQ-train", "joint", "redq", "lightcoral"),
    Method("redq_noref", "REDQ-NoRef", "standing", "redq", "darkred"),
    Method("meta_redq", "Ref+MetaREDQ", "joint", "meta_redq", "darkviolet"),
)
BY_RECIPE = {m.recipe: m for m in METHODS}
BY_LABEL = {m.label: m for m in METHODS}
RECIPES = tuple(BY_RECIPE)


LEGEND_COLUMNS = 6
"""Methods per legend row under a figure: with all eleven methods on one row the legend ran
off the figure's edges."""


def method_order(labels) -> list[str]:
    """Labels in registry order; labels not in the registry follow, by name."""
    order = [m.label for m in METHODS]
    return sorted(set(labels), key=lambda m: (order.index(m) if m in order else len(order), m))


def method_color(label: str, fallback_index: int = 0) -> str:
    method = BY_LABEL.get(label)
    return method.color if method else f"C{(len(METHODS) + fallback_index) % 10}"
