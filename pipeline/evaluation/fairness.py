"""One setting per comparison: runs may differ only where their methods differ.

A field two runs share may differ between them only when it is part of their methods: a field
a variant recipe declares (``part_sac.py``'s ``use_context``), or, for two recipes with their
own bills of materials (meta_sac.py and grbal.py), a field of either one's own config. The
fields every recipe shares (``RunConfig``/``TrainConfig``: evaluation, threads, robot, ...)
and the rest of a family's fields (collector, optimizer, budget) must match, and so must the
commit the runs were made at. The critic form (``METHOD_FIELDS``) makes a method too, under
its own label: two runs with different labels may differ in it, two of one label may not.
``--allow-mixed FIELD`` overrules one field, and the summary says so.
"""

from __future__ import annotations

import dataclasses
import inspect

from pipeline.evaluation.methods import by_recipe
from pipeline.learn.run_setup import RunConfig, TrainConfig
from pipeline.world.errors import BadInput

PER_RUN = frozenset({"seed", "run_name", "runs_dir", "resume", "logger", "recipe", "method", "urdf"})
"""Fields that name or place a run, not its setting."""
COMMIT = "commit"
"""The pseudo-field of the commit a run was made at (``results.json``)."""
SHARED = frozenset(f.name for f in dataclasses.fields(TrainConfig))
METHOD_FIELDS = frozenset({"critic", "num_critics", "critic_subset"})
"""Fields of a recipe that make a method of their own (the critic study's arms: ``--critic twin
--method "Ref+MetaRL [twin]"``): allowed to differ between two method labels, never within one,
so runs of different critics are never pooled under one name."""


def _own_fields(cls: type) -> set[str]:
    return set(cls.__dict__.get("__annotations__", {}))


def _family(config_class: type | None) -> tuple[type | None, set[str]]:
    """(the recipe's root config: the first below RunConfig/TrainConfig, the fields its
    variants declare on top of that root)."""
    if config_class is None:
        return None, set()
    chain = [c for c in config_class.__mro__ if dataclasses.is_dataclass(c)
             and c not in (RunConfig, TrainConfig) and issubclass(c, RunConfig)]
    if not chain:
        return None, set()
    root, variant = chain[-1], set()
    for cls in chain[:-1]:
        variant |= _own_fields(cls)
    return root, variant


def _where(cls: type | None) -> tuple[str, str] | None:
    """A class by its file and name: a recipe imported twice (as ``__main__`` and as
    ``recipes.x``, or by path in a test) gives two class objects of one config."""
    return None if cls is None else (inspect.getfile(cls), cls.__qualname__)


def _label(run: dict) -> str:
    return run.get("method") or run["config"].get("method", "")


def _setting(run: dict) -> dict:
    values = {k: v for k, v in run["config"].items() if k not in PER_RUN}
    values[COMMIT] = run["results"].get(COMMIT)
    return values


def mixed_fields(runs: list[dict]) -> dict[str, dict[str, object]]:
    """Each field whose value differs between runs where their methods do not explain it:
    field -> {run name: value}."""
    recipes = by_recipe()
    families = [_family(getattr(recipes.get(r["config"].get("recipe")), "config_class", None)) for r in runs]
    settings = [_setting(r) for r in runs]
    mixed: dict[str, dict[str, object]] = {}
    for i in range(len(runs)):
        for j in range(i + 1, len(runs)):
            (root_i, var_i), (root_j, var_j) = families[i], families[j]
            # What the two methods explain: their variants' fields, and with two bills of
            # materials each one's own fields (the shared ones aside).
            explained = var_i | var_j
            # One label, one critic (even where a variant declares it); two labels, two methods.
            explained = (explained | METHOD_FIELDS if _label(runs[i]) != _label(runs[j])
                         else explained - METHOD_FIELDS)
            if _where(root_i) != _where(root_j):
                roots = [root for root in (root_i, root_j) if root is not None]
                explained |= {n for root in roots for n in _own_fields(root)} - SHARED
            for name in set(settings[i]) & set(settings[j]):
                if settings[i][name] == settings[j][name] or name in explained:
                    continue
                slot = mixed.setdefault(name, {})
                slot[runs[i]["name"]], slot[runs[j]["name"]] = settings[i][name], settings[j][name]
    return mixed


def check_one_setting(runs: list[dict], allow: tuple[str, ...] = ()) -> dict[str, dict[str, object]]:
    """``BadInput`` (one line naming the runs and fields) unless the runs share one setting
    outside ``allow``; returns the allowed mixed fields, for the summary."""
    mixed = mixed_fields(runs)
    refused = {k: v for k, v in sorted(mixed.items()) if k not in allow}
    if refused:
        parts = [f"{name} ({', '.join(f'{run}: {value!r}' for run, value in values.items())})"
                 for name, values in refused.items()]
        raise BadInput(f"the runs differ in fields that are not part of their methods: {'; '.join(parts)}; "
                       f"valid: runs made with one setting, or --allow-mixed {' '.join(refused)}")
    return {k: v for k, v in mixed.items() if k in allow}


def describe_mixed(name: str, values: dict[str, object]) -> str:
    """The summary's line for a field allowed to differ: its runs grouped by value, the most
    common value last and, past three runs, counted rather than listed (a comparison of forty
    runs with one exception should read as one exception)."""
    groups: dict[str, list[str]] = {}
    for run, value in sorted(values.items()):
        groups.setdefault(repr(value), []).append(run)
    ordered = sorted(groups.items(), key=lambda kv: (len(kv[1]), kv[0]))
    parts = [f"{value} in {', '.join(runs)}" for value, runs in ordered[:-1]]
    value, runs = ordered[-1]
    parts.append(f"{value} in the other {len(runs)} runs" if len(ordered) > 1 and len(runs) > 3
                 else f"{value} in {', '.join(runs)}")
    return f"**Mixed setting, allowed by --allow-mixed {name}:** " + "; ".join(parts)
