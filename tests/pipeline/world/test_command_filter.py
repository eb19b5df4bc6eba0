"""The deploy loop's filter and interpolation: frequency response against the design."""

import numpy as np
import pytest

from pipeline.world.command_filter import ButterworthFilter, FilterConfig
from pipeline.world.sim import interpolate

RATE = 50.0


@pytest.mark.parametrize("order, cutoff", [(1, 5.0), (2, 10.0), (4, 20.0)])
def test_streaming_filter_matches_its_design(order, cutoff):
    filt = ButterworthFilter(1, FilterConfig(order=order, cutoff_hz=cutoff), rate_hz=RATE)
    t = np.arange(2000) / RATE
    for freq in (1.0, cutoff / 2, cutoff, min(1.5 * cutoff, 24.0)):
        filt.reset()
        x = np.sin(2 * np.pi * freq * t)
        y = np.array([filt(np.array([v]))[0] for v in x])
        tail = slice(1000, None)  # steady state: fit y = a sin + b cos on the second half
        basis = np.stack([np.sin(2 * np.pi * freq * t[tail]), np.cos(2 * np.pi * freq * t[tail])], 1)
        (a, b), *_ = np.linalg.lstsq(basis, y[tail], rcond=None)
        expected = np.abs(filt.response([freq])[0])
        assert np.hypot(a, b) == pytest.approx(expected, rel=1e-3, abs=1e-6)
    assert np.abs(filt.response([cutoff])[0]) == pytest.approx(2 ** -0.5, rel=1e-6)  # -3 dB


def test_filter_starts_at_rest_on_a_value_and_passes_dc():
    filt = ButterworthFilter(3, FilterConfig(order=2, cutoff_hz=10.0), rate_hz=RATE)
    value = np.array([0.1, -0.2, 0.05])
    filt.reset(value)
    for _ in range(5):
        assert np.allclose(filt(value), value)  # no start-up transient


def test_filter_rejects_cutoff_at_or_above_nyquist():
    with pytest.raises(ValueError, match="Nyquist"):
        ButterworthFilter(12, FilterConfig(cutoff_hz=25.0), rate_hz=RATE)
    with pytest.raises(ValueError, match="order"):
        ButterworthFilter(12, FilterConfig(order=0), rate_hz=RATE)


def test_interpolation_ramps_linearly_to_the_target():
    rows = interpolate(np.zeros(2), np.array([1.0, -2.0]), 4)
    assert rows.shape == (4, 2)
    assert np.allclose(rows[:, 0], [0.25, 0.5, 0.75, 1.0]) and np.allclose(rows[-1], [1.0, -2.0])
