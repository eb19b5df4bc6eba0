"""Property tests of the fault texts: every registered kind, alone or on up to MAX_STUCK distinct
joints, survives format (``Fault.specs`` / ``label``) then parse (``parse_faults`` and the CLI's
``--fault`` / ``--stuck``), as the metrics files and the onset replays rely on."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.cli.args import ArgumentParser, add_fault_args, fault_from_args
from pipeline.world.faults import FAULT_KINDS, MAX_STUCK, STUCK, Fault, parse_faults
from pipeline.world.robots import JOINT_NAMES, make_robot

A1 = make_robot("a1")
SETTINGS = settings(max_examples=150, deadline=None)


def stuck_angle(joint: str) -> st.SearchStrategy[float]:
    """Any angle inside the A1's limits for ``joint`` (the check ``parse_faults`` makes with a robot)."""
    i = JOINT_NAMES.index(joint)
    return st.floats(A1.joint_lower[i], A1.joint_upper[i], allow_nan=False)


VALUES = {
    "stuck": stuck_angle,
    "free": lambda joint: st.just(0.0),  # no value: the kind keeps 0.0
    "weak": lambda joint: st.floats(0.0, 1.0, exclude_min=True),  # a torque fraction in (0, 1]
    "offset": lambda joint: st.floats(-0.5, 0.5, allow_nan=False),  # an encoder offset (rad)
}
"""A valid value of each registered kind for a joint. A kind added to the registry without an
entry here fails ``test_every_registered_kind_has_a_value_strategy`` rather than going untested."""


@st.composite
def faults(draw, min_joints: int = 1, max_joints: int = MAX_STUCK, kinds=None) -> Fault:
    """A valid fault: distinct joints, each of a registered kind with a valid value."""
    joints = draw(st.lists(st.sampled_from(JOINT_NAMES), min_size=min_joints, max_size=max_joints,
                           unique=True))
    kinds = tuple(draw(st.sampled_from(kinds or sorted(FAULT_KINDS))) for _ in joints)
    values = tuple(draw(VALUES[k](j)) for j, k in zip(joints, kinds))
    return Fault(tuple(joints), values, kinds)


def assert_same_fault(parsed: Fault, fault: Fault) -> None:
    """The same joints and kinds in the same order; the same values to the 6 significant digits
    the texts keep (``{value:g}``: ``Fault.specs`` is exact only on values that short)."""
    assert parsed.joints == fault.joints
    assert parsed.kinds == fault.kinds
    for got, want in zip(parsed.values, fault.values):
        assert math.isclose(got, want, rel_tol=1e-5, abs_tol=0.0), (got, want, fault.specs())


def test_every_registered_kind_has_a_value_strategy():
    assert set(VALUES) == set(FAULT_KINDS)


@pytest.mark.parametrize("kind", list(FAULT_KINDS))  # each kind its own case: none left to chance
@SETTINGS
@given(data=st.data())
def test_one_joint_of_every_kind_parses_back_from_its_spec(kind, data):
    fault = data.draw(faults(1, 1, kinds=[kind]))
    (spec,) = fault.specs()
    assert_same_fault(parse_faults([spec], A1), fault)  # still valid on the robot once rounded
    assert fault.label() == spec


@SETTINGS
@given(fault=faults())
def test_up_to_max_stuck_distinct_joints_of_mixed_kinds_parse_back_from_their_specs(fault):
    specs = fault.specs()
    parsed = parse_faults(specs, A1)
    assert_same_fault(parsed, fault)
    # Formatting is a fixed point after one round: the texts of the parsed fault are the texts.
    assert parsed.specs() == specs
    assert fault.label() == ", ".join(specs)
    # The stuck entry of the metrics files: the stuck joints only, with their angles.
    assert list(parsed.as_dict()) == [j for j, k in zip(fault.joints, fault.kinds) if k == STUCK]
    # The reset-tensordict encoding carries the same fault (joints then in JOINT_NAMES order).
    by_joint = sorted(specs, key=lambda s: JOINT_NAMES.index(s.partition("=")[0]))
    assert Fault.from_arrays(*parsed.to_arrays()).specs() == by_joint


@SETTINGS
@given(fault=faults(kinds=[STUCK]))
def test_stuck_joints_read_the_same_in_the_short_and_the_long_form(fault):
    short = [f"{j}={v!r}" for j, v in zip(fault.joints, fault.values)]  # FL_knee=1.8, at full precision
    long = [f"{j}=stuck:{v!r}" for j, v in zip(fault.joints, fault.values)]  # FL_knee=stuck:1.8
    assert parse_faults(short, A1) == parse_faults(long, A1) == fault


@SETTINGS
@given(fault=faults())
def test_the_cli_flags_read_a_faults_specs_back_into_the_fault(fault):
    """``--fault`` with every spec, and ``--stuck`` for the stuck ones beside ``--fault`` for the
    rest, as a user would copy them from a metrics file's ``fault`` entry."""
    parser = ArgumentParser()
    add_fault_args(parser)
    specs = fault.specs()
    assert_same_fault(fault_from_args(parser.parse_args(["--fault", *specs]), A1), fault)
    stuck = [s for s, k in zip(specs, fault.kinds) if k == STUCK]
    rest = [s for s, k in zip(specs, fault.kinds) if k != STUCK]
    argv = (["--stuck", *stuck] if stuck else []) + (["--fault", *rest] if rest else [])
    parsed = fault_from_args(parser.parse_args(argv), A1)
    # fault_from_args reads --stuck before --fault: the stuck joints come first in the fault.
    expected = [i for i, k in enumerate(fault.kinds) if k == STUCK]
    expected += [i for i, k in enumerate(fault.kinds) if k != STUCK]
    assert_same_fault(parsed, Fault(*(tuple(field[i] for i in expected)
                                      for field in (fault.joints, fault.values, fault.kinds))))
