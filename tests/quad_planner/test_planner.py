"""quad_planner.planner: the map is built once, requests carry everything PlannerStatus holds,
and the default world is a sensible planning problem."""
import pathlib

import numpy as np
import pytest

from quad_planner.config import PlannerConfig
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.planner import Planner
from quad_world.occupancy import OccupancyMapError
from quad_world.world import World, load_world
from tests.fixtures import BLOCK_FIELD


@pytest.fixture(scope='module')
def default_planner():
    return Planner(load_world(BLOCK_FIELD))


def test_default_world_plan(default_planner):
    world = default_planner.world
    result = default_planner.plan(world.start, world.goal)
    assert default_planner.map.resolution == 0.1 and default_planner.map.margin == 0.2
    np.testing.assert_array_equal(result.waypoints[[0, -1]], [world.start, world.goal])
    assert not default_planner.map.is_segment_free(world.start, world.goal)
    assert 2 < result.num_waypoints < result.num_path_cells
    assert result.waypoints_length_m <= result.path_length_m
    assert result.waypoints_length_m > np.linalg.norm(world.goal - world.start)
    assert default_planner.map.is_polyline_free(result.waypoints)
    assert result.map_time_s == default_planner.map_time_s > 0
    assert result.planning_time_s == result.search_time_s + result.pruning_time_s
    assert (result.algorithm, result.pruning) == ('jps', 'line-of-sight')


def test_per_request_options_and_equal_costs(default_planner):
    world = default_planner.world
    astar = default_planner.plan(world.start, world.goal)
    dijkstra = default_planner.plan(world.start, world.goal, algorithm='dijkstra',
                                    pruning='none')
    assert dijkstra.path_length_m == pytest.approx(astar.path_length_m)
    assert dijkstra.expanded_nodes > astar.expanded_nodes
    np.testing.assert_array_equal(dijkstra.waypoints, dijkstra.path)
    with pytest.raises(ValueError, match='pruning'):
        default_planner.plan(world.start, world.goal, pruning='spline')


def test_request_errors_carry_codes(default_planner):
    with pytest.raises(PlanningError) as error:
        default_planner.plan([0.4, 0.4, 1.0], [1.0, 1.2, 1.0])
    assert error.value.code == PlanningErrorCode.GOAL_OCCUPIED
    with pytest.raises(PlanningError) as error:
        default_planner.plan([0.4, 0.4], [1.0, 1.2, 1.0])
    assert error.value.code == PlanningErrorCode.INVALID_GOAL


def test_settings_come_from_arguments_then_world_then_defaults():
    world = World(bounds=[0, 1, 0, 1, 0, 1], resolution=0.05, margin=0.0)
    assert Planner(world).map.resolution == 0.05
    assert Planner(world, resolution=0.25, margin=0.1).map.shape == (4, 4, 4)
    plain = Planner(World(bounds=[0, 1, 0, 1, 0, 1]))
    assert (plain.map.resolution, plain.map.margin) == (0.1, 0.2)
    with pytest.raises(OccupancyMapError):
        Planner(world, resolution=1e-4)
    with pytest.raises(ValueError, match='algorithm'):
        Planner(world, algorithm='bfs')


def test_from_config():
    planner = Planner.from_config(PlannerConfig(world_file=str(BLOCK_FIELD), resolution=0.25,
                                                pruning='every-third'))
    assert planner.map.resolution == 0.25 and planner.map.margin == 0.2
    assert planner.pruning == 'every-third'


@pytest.mark.parametrize('fields, words', [
    ({'resolution': -0.1}, 'resolution'), ({'margin': float('nan')}, 'margin'),
    ({'algorithm': 'bfs'}, 'algorithm'), ({'pruning': 'x'}, 'pruning'),
    ({'frame_id': ''}, 'frame_id')])
def test_config_validation(fields, words):
    from quad_config.fields import ConfigError
    with pytest.raises(ConfigError, match=words):
        PlannerConfig(**fields)


def test_parameter_file_documents_every_field_with_valid_values():
    import dataclasses

    from quad_config.files import load_config, read_ros_parameters
    repository = BLOCK_FIELD.parents[2]
    path = repository / 'config' / 'planner.yaml'
    keys = set(read_ros_parameters(path, 'quad_planner'))
    assert keys == {f.name for f in dataclasses.fields(PlannerConfig)}
    config = load_config(PlannerConfig, path, 'quad_planner')
    shipped = repository / 'config' / 'worlds' / 'default.json'
    assert pathlib.Path(load_world(config.world_file).source).resolve() == shipped.resolve()
