"""The planner's shared map on the wire: quad_msgs/OccupancyMap round-trips any map exactly, and
an inconsistent message names its bad field."""
import numpy as np
import pytest
from quad_msgs.msg import OccupancyMap as OccupancyMapMsg
from rclpy.serialization import deserialize_message, serialize_message

from quad_common.occupancy_maps import (OccupancyMapMessageError, occupancy_map_from_msg,
                                        occupancy_map_to_msg)
from quad_world.occupancy import OccupancyMap, load_occupancy_map
from tests.fixtures import BLOCK_FIELD


def random_map(seed, shape):
    rng = np.random.default_rng(seed)
    bounds = [0.0, shape[0] * 0.1, -1.0, -1.0 + shape[1] * 0.1, 0.5, 0.5 + shape[2] * 0.1]
    return OccupancyMap.from_grid(rng.random(shape) < 0.3, 0.1, 0.2, bounds)


@pytest.mark.parametrize('seed, shape', [(1, (1, 1, 1)), (2, (3, 5, 7)), (3, (17, 4, 9))])
def test_any_map_round_trips_through_serialization_exactly(seed, shape):
    grid = random_map(seed, shape)
    msg = occupancy_map_to_msg(grid, 1_500_000_000, version=3, source='test')
    assert len(msg.occupied) == (np.prod(shape) + 7) // 8
    back = deserialize_message(serialize_message(msg), OccupancyMapMsg)
    assert (back.version, back.source, back.header.stamp.sec) == (3, 'test', 1)
    received = occupancy_map_from_msg(back)
    assert np.array_equal(received.occupied, grid.occupied)
    assert (received.resolution, received.margin) == (grid.resolution, grid.margin)
    assert np.array_equal(received.bounds, grid.bounds)


def test_the_fixture_worlds_map_is_what_the_planner_built():
    grid = load_occupancy_map(BLOCK_FIELD)
    received = occupancy_map_from_msg(occupancy_map_to_msg(grid, 0))
    assert np.array_equal(received.occupied, grid.occupied)
    points = np.random.default_rng(7).uniform(grid.low, grid.high, (500, 3))
    assert np.array_equal(received.is_occupied(points), grid.is_occupied(points))


@pytest.mark.parametrize('field, value, words', [
    ('resolution', 0.0, 'resolution'),
    ('margin', -1.0, 'margin'),
    ('bounds', [0.0, -1.0, 0.0, 1.0, 0.0, 1.0], 'bounds'),
    ('shape', [4, 5, 7], 'shape'),
])
def test_inconsistent_messages_name_the_field(field, value, words):
    msg = occupancy_map_to_msg(random_map(2, (3, 5, 7)), 0)
    setattr(msg, field, value)
    with pytest.raises(OccupancyMapMessageError, match=words):
        occupancy_map_from_msg(msg)
    msg = occupancy_map_to_msg(random_map(2, (3, 5, 7)), 0)
    msg.occupied = msg.occupied[:-1]
    with pytest.raises(OccupancyMapMessageError, match='occupied has'):
        occupancy_map_from_msg(msg)
