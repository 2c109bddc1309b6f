"""Every world shipped in config/worlds/ is a mission quad-fly can fly: it loads, its start and
goal are free, the planner finds a path and the trajectory server smooths it collision-free."""
import pathlib

import pytest

from quad_bringup.mission.mission import DEFAULT_WORLD, build_mission
from quad_config.paths import WORLDS as WORLDS_KIND
from quad_config.paths import config_dir
from quad_planner.planner import Planner
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_world.world import load_world

WORLDS = sorted((config_dir() / WORLDS_KIND).glob('*.json'))
SWARM_WORLDS = [path for path in WORLDS if load_world(path).vehicles]


def test_the_default_and_the_promised_worlds_ship():
    assert DEFAULT_WORLD in {path.stem for path in WORLDS}
    assert {'default', 'maze', 'forest', 'window'} <= {path.stem for path in WORLDS}


def assert_smooth_path_is_free(planner, start, goal):
    plan = planner.plan(start, goal)
    result = build_trajectory(plan.waypoints, TrajectoryConfig(time_budget_s=1e9),
                              occupancy_map=planner.map)
    samples = result.trajectory.sample(0.01)[1][:, :3]
    assert not planner.map.is_occupied(samples).any()
    return plan


@pytest.mark.parametrize('path', [path for path in WORLDS if path not in SWARM_WORLDS],
                         ids=lambda path: path.stem)
def test_world_is_flyable(path: pathlib.Path, tmp_path):
    mission = build_mission(path, out_dir=tmp_path / 'out')
    plan = assert_smooth_path_is_free(Planner(mission.world), mission.start, mission.goals[0])
    assert plan.num_waypoints >= 3, 'the straight line must be blocked: a world to plan in'


@pytest.mark.parametrize('path', SWARM_WORLDS, ids=lambda path: path.stem)
def test_every_vehicle_of_a_swarm_world_can_fly_its_goals(path: pathlib.Path):
    world = load_world(path)
    planner = Planner(world)
    for spec in world.vehicles:
        for start, goal in zip((spec.start,) + spec.goals, spec.goals):
            assert_smooth_path_is_free(planner, start, goal)


def test_default_world_keeps_the_seed_total_time(tmp_path):
    assert build_mission(out_dir=tmp_path).total_time_s == 14.0
