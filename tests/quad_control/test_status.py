"""Running tracking-error statistics."""
import math

import pytest

from quad_control.status import TrackingStatistics


def test_rms_and_maximum_and_reset():
    statistics = TrackingStatistics()
    assert statistics.rms == 0.0 and statistics.maximum == 0.0 and statistics.count == 0
    for error in (0.3, 0.4, 0.0):
        statistics.add(error)
    assert statistics.count == 3
    assert statistics.rms == pytest.approx(math.sqrt(0.25 / 3))
    assert statistics.maximum == 0.4
    statistics.reset()
    assert statistics.rms == 0.0 and statistics.maximum == 0.0 and statistics.count == 0
