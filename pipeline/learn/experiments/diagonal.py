"""The paper's diagonal experiment (Figs. 8, 10): every joint stuck, walking at heading pi/4."""

import math

from pipeline.learn.experiments import Experiment, register
from pipeline.world.faults import DIAGONAL_TASKS

register(Experiment("diagonal", {"train": DIAGONAL_TASKS}, heading=math.pi / 4, order=1))
