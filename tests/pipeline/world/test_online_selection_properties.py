"""Property tests of the online selection module's rolling context: after any number of pushes it
holds exactly the newest ``window`` transitions, oldest first, and readings fall due on a fixed
schedule, whatever the window, the reading interval and the transitions."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.world.online_selection import OnlineSelection, OnlineSelectionConfig

SETTINGS = settings(max_examples=150, deadline=None)


@st.composite
def pushes(draw) -> tuple[int, int, np.ndarray]:
    """(window, every, transitions [pushes, dim]): up to a few windows' worth of transitions of
    any finite float32 values, repeats included (the window must keep order, not distinct values)."""
    window = draw(st.integers(1, 20))
    every = draw(st.integers(1, 12))
    count = draw(st.integers(0, 3 * window + 5))
    dim = draw(st.integers(1, 6))
    values = st.floats(-1e3, 1e3, width=32)
    rows = draw(st.lists(st.lists(values, min_size=dim, max_size=dim), min_size=count, max_size=count))
    return window, every, np.array(rows, dtype=np.float32).reshape(count, dim)


@SETTINGS
@given(case=pushes())
def test_the_context_is_exactly_the_newest_window_transitions_oldest_first(case):
    window, every, transitions = case
    module = OnlineSelection(OnlineSelectionConfig(window=window, every=every))
    for t, row in enumerate(transitions, start=1):
        module.push(row)
        # After every push, not only the last: the window slides one transition at a time.
        np.testing.assert_array_equal(module.context(), transitions[max(0, t - window):t])


@SETTINGS
@given(case=pushes())
def test_readings_fall_due_once_the_window_is_full_then_every_k_steps(case):
    """The first reading at push max(window, every) (the window full, ``every`` steps passed),
    then one every ``every`` pushes: the ``every`` and ``window`` settings' documented meaning."""
    window, every, transitions = case
    module = OnlineSelection(OnlineSelectionConfig(window=window, every=every))
    due = [t for t, row in enumerate(transitions, start=1) if module.push(row)]
    assert due == list(range(max(window, every), len(transitions) + 1, every))
