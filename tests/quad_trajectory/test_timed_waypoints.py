"""Min-snap through timed waypoints (the deconfliction's smoother): the waypoints at their times,
the start state kept, rest at the end, and a failed build as a ValueError naming its stage."""
import numpy as np
import pytest

from quad_trajectory.timed_waypoints import TimedMinSnap

WAYPOINTS = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.5], [2.0, 1.0, 1.5]])
DURATIONS = np.array([1.0, 0.5, 2.0])
# The direct min-snap solve reaches its knots to ~1e-12 m and 1e-12 m/s on segments of 0.5 to
# 2 s (tests/quad_trajectory/test_minsnap.py); 1e-9 leaves room for any BLAS.
TOLERANCE = 1e-9


def test_the_waypoints_are_reached_at_their_times_and_the_end_at_rest():
    trajectory = TimedMinSnap()(WAYPOINTS, DURATIONS)
    np.testing.assert_allclose(trajectory.segment_durations, DURATIONS)
    knots = np.concatenate([[0.0], np.cumsum(DURATIONS)])
    np.testing.assert_allclose(trajectory.evaluate(knots)[:, :3], WAYPOINTS, atol=TOLERANCE)
    np.testing.assert_allclose(trajectory.evaluate(knots[-1], 1)[:3], 0.0, atol=TOLERANCE)


def test_a_moving_start_keeps_its_velocity_acceleration_and_jerk():
    start = np.array([[0.5, 0.1, 0.0], [0.2, 0.0, -0.1], [0.0, 0.3, 0.0]])
    trajectory = TimedMinSnap()(WAYPOINTS, DURATIONS, start)
    np.testing.assert_allclose(trajectory.evaluate_derivatives(0.0, 3)[1:, :3], start,
                               atol=TOLERANCE)


def test_a_build_that_fails_is_a_value_error_naming_its_stage():
    with pytest.raises(ValueError, match='INVALID_PATH'):
        TimedMinSnap()(WAYPOINTS, DURATIONS[:2])
