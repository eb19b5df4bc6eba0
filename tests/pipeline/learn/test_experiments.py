"""The experiment registry: each experiment's splits, validation split and evaluation cases, and the
hidden-fault experiment's own cases reaching the evaluation."""

import math

import pytest

from pipeline.evaluation.evaluate import evaluate
from pipeline.learn.experiments import Experiment, experiments, get_experiment, register
from pipeline.learn.runspec import RunSpec
from pipeline.learn.tasks import TASK_SETS, heading, split_cases, task_splits, training_tasks
from pipeline.world.errors import ConfigError
from pipeline.world.faults import CASES, FAULT_KINDS, FORWARD_TRAIN, case_fault, task_kinds
from pipeline.world.robots import make_robot


def test_every_choice_is_registered_in_order_with_a_training_split():
    assert TASK_SETS[:2] == ("forward", "diagonal") and "hidden" in TASK_SETS
    assert TASK_SETS == tuple(experiments())
    for name in TASK_SETS:
        assert task_splits(name)["train"], name
    assert heading("diagonal") == pytest.approx(math.pi / 4) and heading("forward") == 0.0


def test_an_unknown_experiment_is_one_clear_error():
    with pytest.raises(ConfigError, match="unknown experiment 'sideways'; valid choices: forward, diagonal"):
        task_splits("sideways")


def test_the_paper_experiments_run_at_fig3s_cases():
    assert split_cases("forward") is None and split_cases("stuck3") is None
    assert get_experiment("forward").cases() == {"train": CASES, "test": CASES}


def test_hidden_trains_three_kinds_on_the_front_hips_and_knees():
    tasks = training_tasks("hidden", "train")
    assert len(tasks) == 12 and training_tasks("hidden", "all") == tasks
    assert {task_kinds(t)[0] for t in tasks} == {"weak", "free", "offset"}
    assert {t.split("@")[0] for t in tasks} == set(FORWARD_TRAIN)
    assert "stuck" not in {task_kinds(t)[0] for t in tasks}


def test_hidden_holds_out_values_no_other_split_uses():
    exp = get_experiment("hidden")
    cases, validation = exp.cases(), exp.validation()
    assert not set(cases["test"]) & set(CASES)  # its own cases, not Fig. 3's
    values = {}
    for split, table in [*cases.items(), ("validation", validation["cases"])]:
        for task in validation["tasks"]:
            for case in table:
                fault = case_fault(task, case, table)
                if fault.kinds[0] != "free":  # a free joint has no value to hold out
                    values.setdefault((task, fault.values[0]), set()).add(split)
                for joint, value, kind in zip(fault.joints, fault.values, fault.kinds):
                    FAULT_KINDS[kind].check(joint, value, None)  # a valid fault of its kind
    assert all(len(splits) == 1 for splits in values.values()), values
    # both signs of an offset at test: the compensating action changes sign with it
    test_offsets = {case_fault("FL_knee@offset", c, cases["test"]).values[0] for c in cases["test"]}
    assert min(test_offsets) < 0 < max(test_offsets)


def test_the_registry_refuses_a_case_name_used_twice():
    with pytest.raises(ValueError, match="names a case twice"):
        register(Experiment("twice", {"train": ("FL_knee",)}, split_cases={"train": {"a": {}}},
                            validation_tasks=("FL_knee",), validation_cases={"a": {}}))
    assert "twice" not in experiments()


def test_hidden_evaluation_runs_its_own_cases_not_fig3s():
    spec = RunSpec({"experiment": "hidden", "eval_seconds": 0.1, "speed": 0.5})  # a short episode
    robot = make_robot("a1")
    out = evaluate(None, robot, **spec.evaluation())  # the recipes' one place for what is evaluated
    expected = {c for table in spec.split_cases().values() for c in table}
    assert set(out["cases"]) == expected and not expected & set(CASES)
    by_split = {}
    for r in out["records"]:
        by_split.setdefault(r["split"], set()).add(r["case"])
    assert by_split["train"] == set(spec.split_cases()["train"])
    assert by_split["test"] == set(spec.split_cases()["test"])
    assert by_split["validation"] == set(spec.validation()["cases"])
    assert out["split_cases"] == {s: list(t) for s, t in spec.split_cases().items()}
