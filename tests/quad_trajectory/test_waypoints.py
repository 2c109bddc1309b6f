"""Waypoint checks and merging."""
import math

import numpy as np
import pytest

from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.waypoints import prepare_waypoints, start_disagreement

MERGE = 0.005


def test_valid_waypoints_pass_unchanged():
    waypoints = [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.5]]
    np.testing.assert_array_equal(prepare_waypoints(waypoints, MERGE), waypoints)


@pytest.mark.parametrize('waypoints, message', [
    ([[0.0, 0.0, 1.0]], 'at least two'),
    ([], 'shape'),
    ([[0.0, 0.0], [1.0, 1.0]], 'shape'),
    ([0.0, 1.0, 2.0], 'shape'),
    ([[0.0, 0.0, 1.0], [1.0, 'a', 1.0]], 'numbers'),
    ([[0.0, 0.0, 1.0], [1.0, 0.0]], 'numbers'),
    ([[0.0, 0.0, 1.0], [1.0, math.nan, 1.0]], 'waypoint 1 is not finite'),
    ([[0.0, 0.0, 1.0], [math.inf, 0.0, 1.0]], 'waypoint 1 is not finite'),
    ([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, 1.0]], 'waypoints 1 and 2 are the same'),
    ([[0.0, 0.0, 1.0], [0.001, 0.0, 1.0]], 'fewer than two distinct'),
])
def test_bad_waypoints_are_invalid_paths(waypoints, message):
    with pytest.raises(TrajectoryError, match=message) as error:
        prepare_waypoints(waypoints, MERGE)
    assert error.value.code == TrajectoryErrorCode.INVALID_PATH


def test_a_near_duplicate_is_merged_into_the_previous_waypoint():
    waypoints = [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.002, 0.0, 1.0], [2.0, 0.0, 1.0]]
    np.testing.assert_array_equal(prepare_waypoints(waypoints, MERGE),
                                  [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [2.0, 0.0, 1.0]])


def test_the_goal_is_kept_exactly_when_merged():
    waypoints = [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.999, 0.0, 1.0], [2.0, 0.0, 1.0]]
    np.testing.assert_array_equal(prepare_waypoints(waypoints, MERGE),
                                  [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [2.0, 0.0, 1.0]])


def test_yaw_is_unwrapped_and_positions_alone_decide_duplicates():
    waypoints = [[0.0, 0.0, 1.0, 3.0], [1.0, 0.0, 1.0, -3.0], [2.0, 0.0, 1.0, 3.0]]
    prepared = prepare_waypoints(waypoints, MERGE)
    np.testing.assert_allclose(prepared[:, 3], [3.0, 2 * math.pi - 3.0, 3.0])
    with pytest.raises(TrajectoryError, match='same point'):
        prepare_waypoints([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 1.0, 1.0]], MERGE)


def test_a_path_start_far_from_the_reference_in_force_is_named_as_a_disagreement():
    # The planner's start is the same float64 reference (~1e-13 m apart): no sentence. One
    # 2 cm away is another trajectory in force in the planner's schedule, and is named, so that
    # a collision of the first segment (which then starts elsewhere) is not taken for the
    # planner's.
    reference = np.array([3.799, 1.525, 1.867])
    assert start_disagreement(reference + 1e-13, reference, 0.005) == ''
    sentence = start_disagreement(reference + [0.02, 0.0, 0.0], reference, 0.005)
    assert '0.020 m from the reference in force' in sentence
    assert '(3.819, 1.525, 1.867)' in sentence and '(3.799, 1.525, 1.867)' in sentence
