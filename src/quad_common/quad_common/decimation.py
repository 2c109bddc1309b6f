"""Thinning a stream by its time stamps (no rclpy): the one rule of every decimated copy.

A Decimator lets through the first sample of each period of a fixed grid of sim time (0, T, 2T,
...). A grid rather than "T after the last one" keeps streams that share stamps (/odom and
/reference, stamped alike by lock-step) decimated to the same stamps, and a stream whose period
divides T (500 Hz /odom, T = 10 ms) keeps exactly one sample in T.
"""
from __future__ import annotations

from quad_common.stamps import NANOSECONDS_PER_SECOND
from quad_config.fields import documented

# [Hz of sim time] the rate at which viewers get the control-rate streams: the nodes' copies for
# viewers (view_rate_hz of quad_sim and quad_control) and the Foxglove bridge's streams
# (stream_rate_hz). 50 Hz draws a smooth plot and vehicle; a viewer needs no 500 Hz.
DEFAULT_VIEW_RATE_HZ = 50.0
# A viewer takes the newest sample of each stream this many times per 1 / view rate of wall time
# (the Foxglove bridge's sampler): then in real time a sample lands in every period of the grid,
# and it takes every one of the copies for viewers, which come at most once per 1 / view rate of
# wall time on average (quad_common.view_copies).
VIEW_SAMPLES_PER_PERIOD = 2


def view_rate_field():
    """The `view_rate_hz` parameter of every node that copies its control-rate streams for
    viewers (quad_common.view_copies), with the same text everywhere."""
    return documented(
        DEFAULT_VIEW_RATE_HZ, '[Hz of sim time] rate of the decimated copies of this node\'s '
        'control-rate streams for viewers (/_view/<topic>, published only while a viewer such '
        'as the Foxglove bridge subscribes); 0: no copies (a viewer then reads the full stream)')


class Decimator:
    """One sample per `1 / rate_hz` of time; rate_hz 0 lets nothing through, inf everything."""

    def __init__(self, rate_hz: float):
        if not rate_hz >= 0:
            raise ValueError(f'a decimation rate must be >= 0 Hz, got {rate_hz}')
        self.enabled = rate_hz > 0
        self.period_ns = max(1, round(NANOSECONDS_PER_SECOND / rate_hz)) if self.enabled else 1
        self._last_period = None

    def due(self, stamp_ns: int) -> bool:
        """Whether the sample at `stamp_ns` [ns] is the first of its period (then it is taken).

        Time going back (a bag played again, a new graph) starts the grid afresh.
        """
        if not self.enabled:
            return False
        period = stamp_ns // self.period_ns
        if self._last_period is not None and period == self._last_period:
            return False
        self._last_period = period
        return True
