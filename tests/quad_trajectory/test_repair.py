"""The repair's preconditions and step: a free waypoint path, midpoint insertion."""
import numpy as np
import pytest

from quad_trajectory.collision import check_waypoint_path, insert_midpoints
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_world.occupancy import OccupancyMap
from quad_world.world import World


@pytest.fixture(scope='module')
def wall_map():
    # A wall at x in [2, 2.5] with a passage above z = 1.5.
    world = World.from_dict({'bounds': {'extents': [0, 4, 0, 2, 0, 3]},
                             'blocks': [{'extents': [2.0, 2.5, 0.0, 2.0, 0.0, 1.5]}]})
    return OccupancyMap.from_world(world, 0.1, 0.2)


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
