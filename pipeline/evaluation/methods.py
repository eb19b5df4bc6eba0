"""The method registry: every method a recipe trains (or Ref-Only), in the order of tables and plots.

A method has one home, its recipe: ``recipes/<name>.py`` declares it with one line,
``METHOD = register(Method.of(Config, color=..., order=...))``, reading its name, label,
residual, loss and checkpoint format from the recipe's own ``Config``. The comparison
harness (``pipeline.compare``), its figures and its inference table read ``methods()``,
which imports every file in
``recipes/`` once, by name, as a plugin loader does: library code holds no import of a
recipe (``tests/test_layers.py``), and no second list needs keeping in step.
"""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Method:
    recipe: str
    """The file ``recipes/<recipe>.py`` and the run names' recipe part."""
    label: str
    """The name in results, tables and plots."""
    residual: str
    """What the action means: a key of ``pipeline.envs.stack.RESIDUALS``."""
    loss: str | None
    """An algorithm of ``pipeline.learn.algorithms`` (its ``--loss`` name); None for a method
    that does not learn (Ref-Only) or learns with its recipe's own loss (DT: TorchRL's ``DTLoss``; the
    model-based methods: their dynamics model's, ``pipeline.learn.mbrl.learners``)."""
    color: str
    """Its colour in every comparison plot (a matplotlib colour)."""
    order: float
    """Its place in tables, legends and the CLI's choices (lower first)."""
    config_class: type | None = field(default=None, compare=False, repr=False)
    """The recipe's ``Config`` (what a fair comparison reads: which fields are its method's)."""
    checkpoint_format: str | None = None
    """The format of its checkpoints (``pipeline.evaluation.policies.families`` loads each);
    None: it saves none (Ref-Only)."""

    @classmethod
    def of(cls, config_class: type, *, color: str, order: float) -> Method:
        """The method a recipe's config declares (its ``recipe``, ``method``, ``residual`` and
        ``loss`` defaults), so nothing is written twice."""
        config = config_class()
        return cls(config.recipe, config.method, getattr(config, "residual", "joint"),
                   getattr(config, "loss", None), color, order, config_class,
                   getattr(config_class, "checkpoint_format", None))


_REGISTERED: dict[str, Method] = {}
_discovered = False


def register(method: Method) -> Method:
    """Add a method (a recipe does it at import). Registering it again is a no-op: ``python
    recipes/x.py`` runs the file as ``__main__`` and discovery may import it as ``recipes.x``."""
    for other in _REGISTERED.values():
        if other != method and method.label == other.label and method.recipe != other.recipe:
            raise ValueError(f"method label {method.label!r} is taken by recipe {other.recipe!r}")
    current = _REGISTERED.get(method.recipe)
    if current is not None and current != method:
        raise ValueError(f"recipe {method.recipe!r} registers two methods: {current} and {method}")
    _REGISTERED[method.recipe] = method
    return method


def _discover() -> None:
    global _discovered
    if _discovered:
        return
    _discovered = True
    # The recipes package as installed (a wheel ships it; an editable install or a checkout's
    # cwd finds the checkout's), every module of it once, by name.
    recipes = importlib.import_module("recipes")
    for info in sorted(pkgutil.iter_modules(recipes.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            importlib.import_module(f"recipes.{info.name}")


def methods() -> tuple[Method, ...]:
    """Every registered method (recipes/ imported at the first call), in table order."""
    _discover()
    return tuple(sorted(_REGISTERED.values(), key=lambda m: (m.order, m.recipe)))


def by_recipe() -> dict[str, Method]:
    return {m.recipe: m for m in methods()}


def by_label() -> dict[str, Method]:
    return {m.label: m for m in methods()}


def recipe_names() -> tuple[str, ...]:
    return tuple(m.recipe for m in methods())


LEGEND_COLUMNS = 6
"""Methods per legend row under a figure: with all eleven methods on one row the legend ran
off the figure's edges."""


def method_order(labels) -> list[str]:
    """Labels in registry order; labels not in the registry follow, by name."""
    order = [m.label for m in methods()]
    return sorted(set(labels), key=lambda m: (order.index(m) if m in order else len(order), m))


def method_color(label: str, fallback_index: int = 0) -> str:
    method = by_label().get(label)
    return method.color if method else f"C{(len(methods()) + fallback_index) % 10}"
