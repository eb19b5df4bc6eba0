"""The hidden-fault experiment (issue 58): faults one state shows little of, on the front legs.

Tasks are the forward experiment's four training joints (FL/FR hip and knee), each weak, free or
with an encoder offset (``FL_knee@offset``): twelve tasks, all of them trained on, each kind's
value drawn from its training range (``pipeline/world/faults/<kind>.py``). Why no held-out joints:
a fault on a joint no run trained on has no meaning in the oracle's fault vector, so on it no
method's knowledge of the fault is grounded, and the forward experiment already asks how far a
policy carries to unseen joints. Here the held-out part is the fault's *value*: the validation and
the test cases are values no other split uses, inside the training ranges, and both signs of an
offset (the compensating action changes sign with it: knowing the fault changes the best action).

A free joint has no value, so its validation and test episodes repeat its training fault; they
measure the in-distribution gait.
"""

from pipeline.learn.experiments import Experiment, register
from pipeline.world.faults import FORWARD_TRAIN, KIND_SEPARATOR

KINDS = ("weak", "free", "offset")
TASKS = tuple(f"{joint}{KIND_SEPARATOR}{kind}" for kind in KINDS for joint in FORWARD_TRAIN)


def _case(weak: float, offset: float) -> dict:
    every = ("ab", "hip", "knee")
    return {"weak": dict.fromkeys(every, weak), "free": dict.fromkeys(every, 0.0),
            "offset": dict.fromkeys(every, offset)}


TRAIN_CASES = {"train_a": _case(weak=0.5, offset=0.1), "train_b": _case(weak=0.3, offset=-0.1)}
"""The training split's evaluation: values the curriculum reaches by its middle level (2)."""
TEST_CASES = {"test_a": _case(weak=0.25, offset=0.2), "test_b": _case(weak=0.45, offset=-0.2)}
"""The test's values: a weak motor at 25 % and 45 % of its torque, an offset of +-0.2 rad."""
VALIDATION_CASES = {"val_a": _case(weak=0.35, offset=0.15), "val_b": _case(weak=0.55, offset=-0.15)}
"""The validation split's values, between and beside the test's, inside the training ranges
(weak 0.1-0.6 and offset -0.25 to 0.25 at the curriculum's last level)."""

register(Experiment("hidden", {"train": TASKS, "test": TASKS},
                    split_cases={"train": TRAIN_CASES, "test": TEST_CASES},
                    validation_tasks=TASKS, validation_cases=VALIDATION_CASES, order=10))
