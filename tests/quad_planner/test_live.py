"""The planner in a changing world: updates reach the map, a start inside the margin escapes to
the nearest free voxel, and the trajectories in force are checked against the new map."""
import numpy as np
import pytest

from quad_model.schedule import TrajectorySchedule
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.live import LatencyBudget, LivePlanner, nearest_free_point
from quad_planner.planner import Planner
from quad_trajectory.minsnap import MinSnapProblem, solve_min_snap
from quad_world.occupancy import OccupancyMap
from quad_world.updates import WorldUpdate, WorldUpdateError
from quad_world.world import Block, World

ROOM = World.from_dict({'bounds': {'extents': [0, 6, 0, 3, 0, 3]},
                        'blocks': [{'extents': [2.9, 3.1, 0, 1.2, 0, 3], 'name': 'baffle'}]})
DOOR = Block(extents=[2.9, 3.1, 1.2, 3.0, 0, 3], name='door')


@pytest.fixture
def live():
    return LivePlanner(Planner(ROOM, 0.1, 0.2))


def test_updates_reach_the_map_and_a_closed_passage_is_unreachable(live):
    assert live.plan((1, 1.5, 1.5), (5, 1.5, 1.5)).result.num_waypoints >= 2
    changed = live.apply(WorldUpdate(1, add_blocks=[DOOR]))
    assert changed == (DOOR,) and live.version == 1
    assert np.array_equal(live.map.occupied,
                          OccupancyMap.from_world(live.live.world, 0.1, 0.2).occupied)
    with pytest.raises(PlanningError) as error:
        live.plan((1, 1.5, 1.5), (5, 1.5, 1.5))
    assert error.value.code == PlanningErrorCode.UNREACHABLE
    live.apply(WorldUpdate(2, remove_blocks=['door']))
    assert live.plan((1, 1.5, 1.5), (5, 1.5, 1.5)).result.num_waypoints >= 2
    with pytest.raises(WorldUpdateError):
        live.apply(WorldUpdate(3, remove_blocks=['door']))
    assert live.version == 2


def test_a_start_inside_the_margin_starts_from_the_nearest_free_voxel(live):
    start = np.array([2.75, 0.5, 1.5])  # 0.15 m from the baffle: inside the 0.2 m margin
    assert live.map.is_occupied(start)[0]
    free = nearest_free_point(live.map, start)
    assert not live.map.is_occupied(free)[0]
    assert np.linalg.norm(free - start) <= 0.2 + np.sqrt(3) * 0.1
    plan = live.plan(start, (1.0, 0.5, 1.5))
    assert plan.start_adjusted and plan.start_adjustment_m == pytest.approx(
        np.linalg.norm(free - start))
    result = plan.result
    assert np.array_equal(result.waypoints[0], start) and np.array_equal(result.path[0], start)
    np.testing.assert_array_equal(result.waypoints[1], free)
    assert live.map.is_polyline_free(result.waypoints[1:])
    assert result.path_length_m == pytest.approx(
        np.linalg.norm(np.diff(result.path, axis=0), axis=1).sum())


def test_a_start_inside_a_block_is_refused(live):
    with pytest.raises(PlanningError) as error:
        live.plan((3.0, 0.5, 1.5), (1.0, 0.5, 1.5))
    assert error.value.code == PlanningErrorCode.START_OCCUPIED and 'inside a block' in str(
        error.value)


def test_the_trajectories_in_force_are_checked_only_while_in_force(live):
    through = solve_min_snap(MinSnapProblem(np.array([[1, 1.5, 1.5], [3, 1.5, 1.5],
                                                      [5, 1.5, 1.5]])), [2.0, 2.0]).trajectory
    schedule = TrajectorySchedule()
    schedule.add(through, 10.0)
    assert live.first_collision(schedule, 10.0) is None
    live.apply(WorldUpdate(1, add_blocks=[DOOR]))
    hit = live.first_collision(schedule, 10.0)
    assert 10.0 < hit < 12.0, 'reaching the door inflated by the margin before its middle'
    assert live.first_collision(schedule, 13.0) is None, 'past the door'
    # A replan that takes over before the door keeps the old trajectory out of the check.
    away = solve_min_snap(MinSnapProblem(np.array([[2, 1.5, 1.5], [1, 1.5, 1.5]])),
                          [1.0]).trajectory
    schedule.add(away, hit - 0.5)
    assert live.first_collision(schedule, 10.0) is None


def test_the_latency_budget_widens_to_the_slowest_recent_plan():
    budget = LatencyBudget(least_s=0.05, margin=1.5, history=3)
    assert budget.seconds == 0.05
    for latency in (0.02, 0.06, 0.03):
        budget.observe(latency)
    assert budget.seconds == pytest.approx(0.09)
    for latency in (0.01, 0.01, 0.01):
        budget.observe(latency)
    assert budget.seconds == 0.05, 'the slow plan has left the history'
