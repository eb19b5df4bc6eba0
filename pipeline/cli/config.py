"""A recipe's command line, built from its config dataclass: one flag per field, presets first.

    python recipes/meta_sac.py --preset smoke --seed 1 --no-use-context --actor-hidden 64 64
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import sys
import textwrap
import types
from collections.abc import Callable
from typing import Union, get_args, get_origin, get_type_hints

from pipeline.cli.args import BAD_INPUT, ArgumentParser, fail, finite_float

PRESET = "preset"
EXPERIMENT = "experiment"


def field_docs(config_class: type) -> dict[str, str]:
    """Each field's docstring (the string literal under it), over the class and its bases."""
    docs: dict[str, str] = {}
    for cls in reversed(config_class.__mro__[:-1]):
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
        except (OSError, TypeError):
            continue
        body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
        for node, nxt in zip(body, body[1:]):
            if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                    and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                    and isinstance(nxt.value.value, str)):
                docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _optional_str(text: str) -> str | None:
    return None if text == "None" else text


def _add_field(parser: argparse.ArgumentParser, name: str, hint, default, help_text: str) -> None:
    flag = "--" + name.replace("_", "-")
    # argparse %-formats help strings: a docstring's "60 %" must reach it as "60 %%".
    help_text = (help_text + f" (default: {default!r})").replace("%", "%%")
    kwargs: dict = {"dest": name, "default": default, "help": help_text}
    origin, args = get_origin(hint), get_args(hint)
    if hint is bool:
        parser.add_argument(flag, action=argparse.BooleanOptionalAction, **kwargs)
        return
    if origin is tuple:
        inner = args[0]
        kwargs.update(nargs="+", type=finite_float(name) if inner is float else inner,
                      metavar=inner.__name__.upper())
    elif origin in (Union, types.UnionType) and type(None) in args:
        kwargs.update(type=_optional_str, metavar="TEXT|None")
    elif hint is float:
        kwargs.update(type=finite_float(name), metavar="FLOAT")
    elif hint is int:
        kwargs.update(type=int, metavar="INT")
    else:
        kwargs.update(type=hint, metavar=getattr(hint, "__name__", "VALUE").upper())
    parser.add_argument(flag, **kwargs)


def parse_config(config_class: type, presets: dict[str, dict], argv: list[str] | None = None,
                 prog: str | None = None, description: str | None = None, *,
                 experiment_presets: dict[str, dict[str, dict]] | None = None):
    """The config ``argv`` asks for: ``--preset NAME`` picks the defaults (first stage), then
    ``experiment_presets[EXPERIMENT][NAME]`` (if any) adjusts them for ``--experiment``, and every
    other flag overrides them. Bad flags get one line and exit 2 (``ArgumentParser.error``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    field_defaults = {f.name: f.default for f in dataclasses.fields(config_class)}
    first = ArgumentParser(prog=prog, add_help=False)
    first.add_argument("--preset", choices=list(presets), default=field_defaults[PRESET])
    first.add_argument("--experiment", default=field_defaults.get(EXPERIMENT))
    known, _ = first.parse_known_args(argv)
    adjusted = (experiment_presets or {}).get(known.experiment, {}).get(known.preset, {})
    defaults = {**field_defaults, **presets[known.preset], **adjusted, PRESET: known.preset}
    default_preset = field_defaults[PRESET]
    parser = ArgumentParser(prog=prog, description=description)
    hints, docs = get_type_hints(config_class), field_docs(config_class)
    for f in dataclasses.fields(config_class):
        if f.name == PRESET:
            parser.add_argument("--preset", choices=list(presets), default=known.preset,
                                help=docs.get(PRESET, "") + f" (default: {default_preset!r})")
            continue
        _add_field(parser, f.name, hints[f.name], defaults[f.name], docs.get(f.name, ""))
    values = vars(parser.parse_args(argv))
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
    return config_class(**values)


def run_recipe(main: Callable, config_class: type, presets: dict[str, dict], doc: str | None = None, *,
               experiment_presets: dict[str, dict[str, dict]] | None = None) -> None:
    """``python recipes/<name>.py ...``: parse, run ``main(cfg)``; bad input gets one line and exit 2."""
    description = (doc or "").split("\n\n")[0] or None
    cfg = parse_config(config_class, presets, None, description=description,
                       experiment_presets=experiment_presets)
    try:
        main(cfg)
    except BAD_INPUT as err:
        sys.exit(fail(err))
