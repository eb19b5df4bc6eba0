"""The folder tree is the architecture: each layer imports only the layers below it (walked with ``ast``).

Also: the world layer never imports torch, library code never imports an entry point
(``pipeline/*.py``) or a recipe, and the deploy command's imports stay torch-free.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ENTRY_POINTS = {p.stem for p in (ROOT / "pipeline").glob("*.py") if p.stem != "__init__"}
TORCH = ("torch", "tensordict", "torchrl", "onnx")

# layer -> layers it may import (itself included)
ALLOWED = {
    "world": {"world"},
    "cli": {"cli", "world"},
    "modules": {"modules", "world"},
    "transforms": {"transforms", "world"},
    "envs": {"envs", "transforms", "world"},
    "learn": {"learn", "envs", "transforms", "modules", "world"},
    "evaluation": {"evaluation", "learn", "envs", "transforms", "modules", "world"},
    "deployment": {"deployment", "evaluation", "learn", "modules", "world"},
    "benchmarks": {"benchmarks", "deployment", "evaluation", "learn", "envs", "transforms", "modules",
                   "world"},
    "entry": {"cli", "benchmarks", "deployment", "evaluation", "learn", "envs", "transforms", "modules",
              "world", "package"},
    "recipes": {"recipes", "cli", "evaluation", "learn", "envs", "transforms", "modules", "world"},
    "package": {"package"},
}


def layer_of_module(name: str) -> str | None:
    parts = name.split(".")
    if parts[0] in ("modules", "transforms", "recipes"):
        return parts[0]
    if parts[0] != "pipeline":
        return None
    if len(parts) == 1:
        return "package"
    if parts[1] in ENTRY_POINTS:
        return "entry"
    return parts[1]


def layer_of_file(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    return layer_of_module(".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts))


PLUGIN_LOADERS = {("pipeline/evaluation/methods.py", "recipes")}
"""Dynamic imports a layer may make across the rules: the method registry imports the recipes
package, whose modules register themselves (a plugin loader; nothing names a recipe)."""


def _dynamic_target(node: ast.Call) -> str | None:
    """The module an ``import_module(...)`` / ``__import__(...)`` call names: a literal, or an
    f-string's literal head up to its first field (``f"recipes.{name}"`` -> ``recipes``)."""
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    if name not in ("import_module", "__import__") or not node.args:
        return None
    arg = node.args[0]
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return arg.value
    if isinstance(arg, ast.JoinedStr) and arg.values and isinstance(arg.values[0], ast.Constant):
        head = str(arg.values[0].value).rstrip(".")
        return head or None
    return None


def imports(path: Path, *, dynamic: bool = True) -> list[tuple[int, str]]:
    """Every module a file imports (``import``, ``from ... import``, lazy ones included) and, with
    ``dynamic``, every module an ``importlib.import_module`` call names by a literal."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if dynamic and isinstance(node, ast.Call):
            target = _dynamic_target(node)
            rel = str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)
            if target is not None and (rel, target.split(".")[0]) not in PLUGIN_LOADERS:
                out.append((node.lineno, target))
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.lineno, node.module))
            out += [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
    return out


FILES = sorted(p for d in ("pipeline", "modules", "transforms", "recipes") for p in (ROOT / d).rglob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_follow_the_layers(path):
    layer = layer_of_file(path)
    bad = []
    for line, name in imports(path):
        target = layer_of_module(name)
        if target is None:
            if layer == "world" and name.split(".")[0] in TORCH:
                bad.append(f"line {line}: {name} (the world layer is torch-free)")
            continue
        if target == "entry":
            bad.append(f"line {line}: {name} is an entry point; library code and other entry points "
                       "import the layers instead")
        elif target not in ALLOWED[layer]:
            bad.append(f"line {line}: {name} ({layer} may import {sorted(ALLOWED[layer])})")
    assert not bad, "\n".join(bad)


def test_a_dynamic_import_is_seen_by_the_layer_rules(tmp_path):
    """``importlib.import_module("recipes.x")`` is an arrow the rules check like any import; only the
    method registry's plugin loader may make it."""
    probe = tmp_path / "probe.py"
    probe.write_text("import importlib\n\n\ndef f(name):\n"
                     "    return importlib.import_module(f'recipes.{name}'), __import__('pipeline.deploy')\n")
    assert {(5, "recipes"), (5, "pipeline.deploy")} <= set(imports(probe))
    assert "recipes" not in ALLOWED["world"]  # so a world file with that line fails the test above
    loader = imports(ROOT / "pipeline" / "evaluation" / "methods.py")
    assert not [n for _, n in loader if n.split(".")[0] == "recipes"]  # the one exemption


def test_top_level_of_pipeline_holds_only_entry_points():
    assert ENTRY_POINTS == {"rollout", "evaluate", "compare", "export", "deploy", "bench", "figures",
                            "side_by_side", "onset", "sim2sim"}
    for name in ENTRY_POINTS:
        tree = ast.parse((ROOT / "pipeline" / f"{name}.py").read_text())
        functions = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
        assert "main" in functions, name


def test_deploy_command_imports_no_torch_transitively():
    seen, todo, hits = set(), ["pipeline.deploy"], []
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        base = ROOT.joinpath(*name.split("."))
        path = base.with_suffix(".py") if base.with_suffix(".py").is_file() else base / "__init__.py"
        if not path.is_file():
            continue
        for line, imported in imports(path):
            if imported.split(".")[0] in TORCH:
                hits.append(f"{name} line {line}: {imported}")
            elif layer_of_module(imported) is not None:
                todo.append(imported)
    assert not hits, "\n".join(hits)
    assert "pipeline.deployment.loop" in seen and "pipeline.world.sim" in seen


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    return ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)


def test_no_import_cycle_among_the_modules_lazy_imports_included():
    """A cycle through an import inside a function still ties two files together (the engine
    registry and an engine importing each other was one): every strongly connected component of
    the module graph, lazy imports included, is a single module."""
    modules = {_module_name(p): p for p in FILES}
    graph = {m: {n for _, n in imports(p) if n in modules and n != m} for m, p in modules.items()}
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):  # Tarjan's algorithm
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, cycles
