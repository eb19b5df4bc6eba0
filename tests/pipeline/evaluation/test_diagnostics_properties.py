"""Property tests of the ``other_task`` z ablation's donors: whatever the tasks (at least two
distinct ones, single or multi-joint, each at any number of cases), no robot is given its own z,
nor the z of a robot with its own task; another injured leg comes first when there is one."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.evaluation.diagnostics import other_task_donors
from pipeline.world.faults import CASES, pair_tasks, task_leg
from pipeline.world.robots import JOINT_NAMES, LEGS

SETTINGS = settings(max_examples=200, deadline=None)
TASKS = JOINT_NAMES + pair_tasks()
"""The task names the experiments run: one stuck joint (forward, diagonal) or two (Fig. 12)."""


@st.composite
def jobs(draw, same_leg: bool = False) -> list[str]:
    """Each robot's task, as ``z_ablations`` lays them out (tasks x cases, task-major), from at
    least two distinct tasks; ``same_leg``: every task injures one leg first (the diagonal
    experiment's FL-joint tasks)."""
    pool = TASKS
    if same_leg:
        leg = draw(st.sampled_from(LEGS))
        pool = [t for t in TASKS if task_leg(t) == leg]  # HR: its 3 joints and their 3 pairs
    tasks = draw(st.lists(st.sampled_from(pool), min_size=2, max_size=8, unique=True))
    cases = draw(st.integers(1, len(CASES)))
    return [task for task in tasks for _ in range(cases)]


def check_donors(tasks: list[str], donors: list[int]) -> None:
    legs = [task_leg(t) for t in tasks]
    assert len(donors) == len(tasks) and all(0 <= d < len(tasks) for d in donors)
    for i, d in enumerate(donors):
        assert d != i, (i, tasks)
        assert tasks[d] != tasks[i], (i, d, tasks)
        if any(leg != legs[i] for leg in legs):  # the recognizer's label differs where it can
            assert legs[d] != legs[i], (i, d, tasks)


@SETTINGS
@given(tasks=jobs())
def test_no_robot_gets_its_own_tasks_z_for_any_two_or_more_tasks(tasks):
    check_donors(tasks, other_task_donors([task_leg(t) for t in tasks], tasks))


@SETTINGS
@given(tasks=jobs(same_leg=True))
def test_robots_sharing_one_injured_leg_get_the_z_of_another_task_of_it(tasks):
    check_donors(tasks, other_task_donors([task_leg(t) for t in tasks], tasks))


@SETTINGS
@given(legs=st.lists(st.sampled_from(LEGS), min_size=2, max_size=24).filter(
    lambda legs: len(set(legs)) >= 2))
def test_without_task_names_two_or_more_legs_still_give_every_robot_another_legs_z(legs):
    donors = other_task_donors(legs)
    assert all(d != i and legs[d] != legs[i] for i, d in enumerate(donors))
