"""Collision sampling, the waypoint-path precondition and midpoint insertion."""
import numpy as np
import pytest

from quad_planner.occupancy import OccupancyMap
from quad_planner.world import World
from quad_trajectory.collision import (check_waypoint_path, collision_sample_times,
                                       colliding_segments, insert_midpoints)
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.minsnap import MinSnapProblem, solve_min_snap


@pytest.fixture(scope='module')
def wall_map():
    # A wall at x in [2, 2.5] with a passage above z = 1.5.
    world = World.from_dict({'bounds': {'extents': [0, 4, 0, 2, 0, 3]},
                             'blocks': [{'extents': [2.0, 2.5, 0.0, 2.0, 0.0, 1.5]}]})
    return OccupancyMap.from_world(world, 0.1, 0.2)


def test_samples_are_no_further_apart_than_the_spacing():
    trajectory = solve_min_snap(MinSnapProblem([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0],
                                                [3.0, 0.1, 0.0]]), [1.0, 0.5]).trajectory
    times = collision_sample_times(trajectory, 0.01)
    points = trajectory.evaluate(times)
    assert np.linalg.norm(np.diff(points, axis=0), axis=1).max() <= 0.01
    assert times[0] == 0.0 and times[-1] == pytest.approx(trajectory.duration)
    assert np.all(np.diff(times) >= 0)


def test_a_trajectory_through_the_wall_collides_in_that_segment(wall_map):
    trajectory = solve_min_snap(MinSnapProblem([[0.5, 1.0, 1.0], [1.5, 1.0, 1.0],
                                                [3.5, 1.0, 1.0]]), [1.0, 2.0]).trajectory
    np.testing.assert_array_equal(colliding_segments(trajectory, wall_map, 0.25), [1])
    over = solve_min_snap(MinSnapProblem([[0.5, 1.0, 2.2], [3.5, 1.0, 2.2]]), [3.0]).trajectory
    assert colliding_segments(over, wall_map, 0.25).size == 0


def test_the_waypoint_path_must_be_free(wall_map):
    check_waypoint_path(np.array([[0.5, 1.0, 2.2], [3.5, 1.0, 2.2]]), wall_map)
    with pytest.raises(TrajectoryError, match='waypoint 1') as error:
        check_waypoint_path(np.array([[0.5, 1.0, 1.0], [2.2, 1.0, 1.0]]), wall_map)
    assert error.value.code == TrajectoryErrorCode.COLLISION
    with pytest.raises(TrajectoryError, match='straight segment from waypoint 0'):
        check_waypoint_path(np.array([[0.5, 1.0, 1.0], [3.5, 1.0, 1.0]]), wall_map)
    with pytest.raises(TrajectoryError, match='outside'):
        check_waypoint_path(np.array([[0.5, 1.0, 1.0], [5.0, 1.0, 1.0]]), wall_map)


def test_insert_midpoints_splits_the_listed_segments():
    waypoints = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 2.0, 0.0], [0.0, 2.0, 0.0]])
    times = np.array([1.0, 2.0, 3.0])
    points, new_times = insert_midpoints(waypoints, times, [0, 2])
    np.testing.assert_array_equal(points, [[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 2, 0],
                                           [1, 2, 0], [0, 2, 0]])
    np.testing.assert_array_equal(new_times, [0.5, 0.5, 2.0, 1.5, 1.5])
