"""Faults: what is wrong with which joint. One file per fault kind plus one line in ``registry.py``.

Kinds: ``stuck`` (locked at an angle, the paper's fault), ``free`` (no motor torque),
``weak`` (torque limit cut to a fraction). Also the task sets, the curriculum of
Table IV, Fig. 3's cases and the reference-leg rule.
"""

from pipeline.world.faults.base import NUM_LEVELS, Actuation, FaultError, FaultKind
from pipeline.world.faults.fault import (
    MAX_STUCK,
    STUCK,
    Fault,
    check_joint,
    check_stuck_only,
    fault_vector_dim,
    make_fault,
    parse_faults,
    parse_stuck,
)
from pipeline.world.faults.registry import FAULT_KINDS, kind_code, trainable_kinds
from pipeline.world.faults.stuck import CURRICULUM, curriculum_range
from pipeline.world.faults.tasks import (
    CASES,
    COMBO_SEED,
    DIAGONAL_TASKS,
    FORWARD_TASKS,
    FORWARD_TEST,
    FORWARD_TRAIN,
    KIND_SEPARATOR,
    VALIDATION_CASES,
    case_fault,
    combo_splits,
    joint_kind,
    level_for_progress,
    pair_tasks,
    reference_leg_avoiding,
    sample_angle,
    task_fault,
    task_joints,
    task_kinds,
    task_leg,
    task_legs,
    task_name,
    uninjured_reference_leg,
)

__all__ = ["CASES", "VALIDATION_CASES",
           "COMBO_SEED", "CURRICULUM", "DIAGONAL_TASKS", "FAULT_KINDS", "FORWARD_TASKS",
           "FORWARD_TEST",
           "FORWARD_TRAIN", "MAX_STUCK", "NUM_LEVELS", "STUCK", "Actuation", "Fault", "FaultError",
           "FaultKind", "case_fault", "check_joint", "fault_vector_dim",
           "combo_splits", "check_stuck_only", "curriculum_range",
           "joint_kind", "kind_code", "level_for_progress", "make_fault", "parse_faults", "parse_stuck",
           "pair_tasks", "reference_leg_avoiding", "sample_angle", "task_joints", "task_leg", "task_legs",
           "task_fault", "task_kinds", "task_name", "KIND_SEPARATOR", "trainable_kinds",
           "uninjured_reference_leg"]
