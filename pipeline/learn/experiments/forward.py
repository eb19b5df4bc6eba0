"""The paper's forward experiment (Figs. 3-7): stuck front-leg hips and knees train, the hind
legs' are held out, and the validation split is the training joints at angles no evaluation uses."""

from pipeline.learn.experiments import Experiment, register
from pipeline.world.faults import FORWARD_TEST, FORWARD_TRAIN, VALIDATION_CASES

register(Experiment("forward", {"train": FORWARD_TRAIN, "test": FORWARD_TEST},
                    validation_tasks=FORWARD_TRAIN, validation_cases=VALIDATION_CASES, order=0))
