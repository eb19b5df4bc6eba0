"""Fig. 11's experiments ``stuck1`` .. ``stuck6``: K stuck joints per task, 8 drawn combinations to
train on and 8 held out (``pipeline.world.faults.combo_splits``)."""

from pipeline.learn.experiments import Experiment, register
from pipeline.world.faults import MAX_STUCK, combo_splits

for k in range(1, MAX_STUCK + 1):
    register(Experiment(f"stuck{k}", combo_splits(k), order=1 + k))
