"""Checks of a recipe's config before anything runs or is written: choices, ranges, combinations.

Every numeric field of every recipe's config declares its valid range beside its default
(``ranged``; a test fails when a recipe adds one without), so ``--total-frames -5`` or
``--residual-bound 0`` stop at once with one line naming the field and its valid range.
"""

from __future__ import annotations

import dataclasses
import math
from typing import get_args, get_origin, get_type_hints

from pipeline.learn.tasks import TASK_SETS, training_tasks
from pipeline.world.errors import ConfigError
from pipeline.world.robots import make_robot

LOGGERS = ("wandb", "csv", "none")
RECOGNIZER_CONTEXTS = ("buffer", "adaptation", "both")
"""What eq. (17) reads: the critic's context batch, contexts collected as Algorithm 2 does, or both."""
COLLECTED_RECOGNIZER_CONTEXTS = ("adaptation", "both")
"""The choices for which a run collects Algorithm-2 contexts (``AdaptationContexts``)."""


# (low, low_inclusive, high, high_inclusive); None: unbounded on that side.
POSITIVE = (0, False, None, False)
NON_NEGATIVE = (0, True, None, False)
UNIT = (0, False, 1, True)
FRACTION = (0, True, 1, False)
SHARE = (0, True, 1, True)
"""A share of the whole, both ends allowed."""
RANGE = "range"
"""The metadata key of a config field's valid range (``ranged``)."""


def at_least(low: float) -> tuple:
    return (low, True, None, False)


def ranged(default, rule: tuple):
    """A numeric config field's default with its valid range beside it, e.g.
    ``total_frames: int = ranged(160_000, POSITIVE)``; tuple fields (hidden sizes, seeds)
    apply it to each element. A subclass that redeclares the field keeps the range."""
    return dataclasses.field(default=default, metadata={RANGE: rule})


def field_range(config_class: type, name: str) -> tuple | None:
    """The range declared with the field, by the nearest class that declares one."""
    for cls in config_class.__mro__:
        field = getattr(cls, "__dataclass_fields__", {}).get(name)
        if field is not None and RANGE in field.metadata:
            return field.metadata[RANGE]
    return None


def numeric_fields(config_class: type) -> list[str]:
    """The fields of a config dataclass that hold numbers (or tuples of numbers); bools excluded."""
    hints = get_type_hints(config_class)
    out = []
    for f in dataclasses.fields(config_class):
        t = hints[f.name]
        inner = get_args(t)[0] if get_origin(t) is tuple else t
        if inner in (int, float):
            out.append(f.name)
    return out


def _describe(rule: tuple) -> str:
    lo, lo_in, hi, hi_in = rule
    parts = []
    if lo is not None:
        parts.append(f"{'at least' if lo_in else 'more than'} {lo}")
    if hi is not None:
        parts.append(f"{'at most' if hi_in else 'less than'} {hi}")
    return ", ".join(parts)


def check_range(name: str, value, rule: tuple) -> None:
    lo, lo_in, hi, hi_in = rule
    values = value if isinstance(value, tuple | list) else (value,)
    for v in values:
        bad = not math.isfinite(v) or (lo is not None and (v < lo or (v == lo and not lo_in))) or (
            hi is not None and (v > hi or (v == hi and not hi_in)))
        if bad:
            raise ConfigError(f"{name} {value!r} is out of range; valid: {_describe(rule)}")
    if isinstance(value, tuple | list) and not value:
        raise ConfigError(f"{name} is empty; valid: one or more values, each {_describe(rule)}")


def check_numbers(cfg) -> None:
    """``ConfigError`` for the first numeric field outside its range (or declared without one)."""
    for name in numeric_fields(type(cfg)):
        rule = field_range(type(cfg), name)
        if rule is None:
            raise ConfigError(f"config field {name} has no range; declare it as "
                              f"{name} = ranged(DEFAULT, RULE) (pipeline.learn.validation)")
        check_range(name.replace("_", "-"), getattr(cfg, name), rule)


def check_choices(cfg, choices: dict[str, tuple[str, ...]]) -> None:
    """``ConfigError`` naming the first field of ``cfg`` whose value is not among its choices
    (and a ``fault_kind`` that no registered kind can train on)."""
    from pipeline.world.faults import trainable_kinds

    for field, valid in {**choices, "fault_kind": trainable_kinds()}.items():
        if hasattr(cfg, field) and getattr(cfg, field) not in valid:
            raise ConfigError(f"unknown {field} {getattr(cfg, field)!r}; valid choices: {', '.join(valid)}")


def validate_config(cfg) -> None:
    """``ConfigError`` with one line for the first bad field of a recipe's config."""
    # Imported here: evaluation and rollouts read configs without loading the loss modules.
    from modules.context_encoder import ENCODER_INPUTS
    from pipeline.envs.stack import RESIDUALS
    from pipeline.learn.algorithms import algorithm_class, algorithms
    from pipeline.learn.collection import COLLECTORS
    from pipeline.learn.critic_forms import CRITIC_FORMS
    from pipeline.learn.meta_sac import LOSS_REDUCTIONS
    from pipeline.learn.precision import PRECISIONS
    from pipeline.learn.round import CONTEXT_PHASES, LATENT_DRAWS
    from pipeline.learn.threads import THREAD_SCHEDULES
    from pipeline.learn.update import ADAM_KINDS
    from pipeline.world.sim import TERRAINS

    check_numbers(cfg)
    check_choices(cfg, {"task_sampling": ("per_robot", "random"),
                        "residual": tuple(RESIDUALS), "loss": tuple(algorithms()), "experiment": TASK_SETS,
                        "logger": LOGGERS, "prior_reference": ("safe", "FL"),
                        "encoder_inputs": ENCODER_INPUTS, "loss_reductions": LOSS_REDUCTIONS,
                        "collector": COLLECTORS, "adam": ADAM_KINDS, "terrain": TERRAINS,
                        "latent_draw": LATENT_DRAWS, "context_phases": CONTEXT_PHASES,
                        "precision": PRECISIONS, "critic": tuple(CRITIC_FORMS),
                        "thread_schedule": THREAD_SCHEDULES,
                        "adaptation_contexts_where": ("learner", "background")})
    if hasattr(cfg, "train_tasks"):
        training_tasks(cfg.experiment, cfg.train_tasks)
    if hasattr(cfg, "loss"):
        algorithm_class(cfg.loss).check_config(cfg)  # what the algorithm itself cannot train
    form = CRITIC_FORMS.get(getattr(cfg, "critic", None))
    if form is not None and form.ensemble and cfg.critic_subset > cfg.num_critics:
        raise ConfigError(f"critic-subset {cfg.critic_subset} is more than num-critics {cfg.num_critics}; "
                          "valid: critic-subset <= num-critics")
    prior_fl = getattr(cfg, "prior_reference", "safe") == "FL"
    if prior_fl and (cfg.residual == "standing" or not cfg.use_context):
        raise ConfigError("prior_reference FL needs the RAG and the context phases; valid: --prior-reference "
                          "safe with --residual standing or --no-use-context")
    recognizer_contexts = getattr(cfg, "recognizer_contexts", "buffer")
    if recognizer_contexts not in RECOGNIZER_CONTEXTS:
        raise ConfigError(f"unknown recognizer_contexts {recognizer_contexts!r}; valid choices: "
                          f"{', '.join(RECOGNIZER_CONTEXTS)}")
    # Without a context there is no recognizer: the field is ignored, as kl_weight is.
    collected = recognizer_contexts in COLLECTED_RECOGNIZER_CONTEXTS and cfg.use_context
    if collected and cfg.task_sampling != "per_robot":
        raise ConfigError(f"recognizer_contexts {recognizer_contexts} needs a robot per task; valid: "
                          "--task-sampling per_robot, or --recognizer-contexts buffer")
    workers = getattr(cfg, "collector", "sync") != "sync"
    if getattr(cfg, "onset_fraction", 0.0) > 0:
        onset = tuple(cfg.onset_range)
        if len(onset) != 2 or not onset[0] < onset[1] < cfg.episode_seconds:
            raise ConfigError(f"onset-range {' '.join(map(str, onset))} is not LOW HIGH with LOW < HIGH < "
                              f"episode-seconds ({cfg.episode_seconds}); valid: e.g. --onset-range 2 8")
    if not workers and getattr(cfg, "latent_draw", "phase") == "step":
        raise ConfigError("latent_draw step draws z inside the collection workers; valid: --collector "
                          "multiprocess or ray with --latent-draw step, or --latent-draw phase")
    if workers and prior_fl:
        raise ConfigError("prior_reference FL switches the RAG's leg from this process; valid: "
                          "--collector sync with --prior-reference FL, or --prior-reference safe")
    if workers:
        robots = _robots(cfg)
        if cfg.num_workers > robots:
            raise ConfigError(f"num-workers {cfg.num_workers} is more than the run's {robots} robots; "
                              f"valid: 1..{robots}")
        if robots % cfg.num_workers:
            raise ConfigError(f"collector {cfg.collector} needs equal shares of the {robots} robots; "
                              "valid num-workers: "
                              + ", ".join(str(k) for k in range(1, robots + 1) if robots % k == 0))
    make_robot(cfg.robot, cfg.urdf)


def _robots(cfg) -> int:
    """How many robots a run collects with: one per task (per_robot) or ``num_robots``."""
    if cfg.task_sampling != "per_robot":
        return cfg.num_robots
    return len(training_tasks(cfg.experiment, cfg.train_tasks))
