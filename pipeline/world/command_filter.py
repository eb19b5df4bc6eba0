"""The deploy loop's command path (section IV-F): a causal low-pass on the policy's
output at the control rate (here), then linear interpolation up to the motor rate
(``pipeline.world.sim.interpolate``). Torch-free.

Decision: the filter acts on the residual only, not on the RAG's reference. The
paper filters "the policy network's output" (Fig. 2); filtering the reference as
well would delay the trot itself by the filter's group delay.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal


@dataclass(frozen=True)
class FilterConfig:
    order: int = 2
    """Butterworth order."""
    cutoff_hz: float = 20.0
    """-3 dB frequency. The policy was trained without a filter and leans on fast
    corrections: on FL_knee=1.8 (seed 0, 10 s) MELV was 0.67 unfiltered, 0.67 at 20 Hz,
    0.23 at 15 Hz and 0.08 at 10 Hz (order 2). 20 Hz still damps the 25 Hz step-to-step
    jitter; a lower cut-off needs a policy trained with the filter in the loop."""
    enabled: bool = True

    def validate(self, rate_hz: float) -> None:
        if self.order < 1 or self.order > 8:
            raise ValueError(f"filter order {self.order} is out of range; valid: 1 to 8")
        if not 0.0 < self.cutoff_hz < rate_hz / 2:
            raise ValueError(f"filter cut-off {self.cutoff_hz} Hz is out of range; valid: more than 0 "
                             f"and below the Nyquist frequency {rate_hz / 2:g} Hz")


class ButterworthFilter:
    """Causal Butterworth low-pass over a stream of vectors, one call per control step.

    Designed by ``scipy.signal.butter`` as second-order sections and run by
    ``scipy.signal.sosfilt`` with its state carried between calls.
    """

    def __init__(self, channels: int, config: FilterConfig = FilterConfig(), *, rate_hz: float = 50.0):
        config.validate(rate_hz)
        self.channels, self.config, self.rate_hz = channels, config, rate_hz
        self.sos = signal.butter(config.order, config.cutoff_hz, btype="low", fs=rate_hz, output="sos")
        self._zi_unit = signal.sosfilt_zi(self.sos)  # the state of a filter at rest on 1.0
        self.reset()

    def reset(self, value: np.ndarray | float = 0.0) -> None:
        """Start at rest on ``value`` (no start-up transient)."""
        value = np.broadcast_to(np.asarray(value, dtype=np.float64), (self.channels,))
        self.state = self._zi_unit[:, :, None] * value[None, None, :]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        y, self.state = signal.sosfilt(self.sos, np.asarray(x, dtype=np.float64)[None, :], axis=0,
                                       zi=self.state)
        return y[0]

    def response(self, freqs_hz: np.ndarray) -> np.ndarray:
        """The design's complex frequency response at ``freqs_hz``."""
        _, h = signal.sosfreqz(self.sos, worN=np.asarray(freqs_hz, dtype=np.float64), fs=self.rate_hz)
        return h
