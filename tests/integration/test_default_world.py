"""The default world's planning chain, core only (the planner, the trajectory build with the
node's configuration and the world's 14 s): the figures are the pinned ones."""
import numpy as np
import pytest

from quad_common.names import TRAJECTORY_NODE
from quad_config.files import load_config
from quad_config.paths import config_file
from quad_planner.planner import Planner
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_world.world import load_world
from tests.fixtures import default_world as pinned


@pytest.fixture(scope='module')
def chain():
    world = load_world('default')
    planner = Planner(world)
    plan = planner.plan(world.start, world.goal)
    config = load_config(TrajectoryConfig, config_file('trajectory.yaml'), TRAJECTORY_NODE,
                         total_time_s=14.0, time_budget_s=1e9)
    return plan, build_trajectory(plan.waypoints, config, planner.map)


def test_the_path_is_the_pinned_one(chain):
    plan, _ = chain
    assert plan.path_length_m == pytest.approx(pinned.PATH_LENGTH_M, rel=pinned.RELATIVE)
    assert plan.waypoints_length_m == pytest.approx(pinned.WAYPOINTS_LENGTH_M,
                                                    rel=pinned.RELATIVE)
    counts = (plan.num_path_cells, plan.num_waypoints)
    assert counts == (pinned.NUM_PATH_CELLS, pinned.NUM_WAYPOINTS)


def test_the_trajectory_is_the_pinned_one(chain):
    _, result = chain
    np.testing.assert_allclose(result.segment_durations, pinned.SEGMENT_DURATIONS_S,
                               rtol=pinned.RELATIVE)
    costs = dict(zip('xyz', result.costs[:3]), mean=result.cost_mean)
    for axis, cost in pinned.SNAP_COST.items():
        assert costs[axis] == pytest.approx(cost, rel=pinned.RELATIVE), axis
