"""Deconflicted planning and replanning of the scenes: every vehicle reaches its goal, clear of
the map, and every pair keeps the separation for all time (checked again here on the exact
polynomials, on a grid five times finer than the planner's own check); a vehicle without a plan
holds, named with whom it conflicts; a replan changes nothing before its switch time."""
import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_deconfliction.config import DeconflictionConfig
from quad_deconfliction.motion import Motion
from quad_deconfliction.planning import HELD, PLANNED, UNCHANGED, SwarmPlanner, VehicleRequest
from quad_deconfliction.separation_check import SeparationCheck, check_separation
from quad_model.separation import SeparationModel
from quad_trajectory.timed_waypoints import TimedMinSnap
from quad_world.collision import first_collision
from quad_world.occupancy import OccupancyMap
from quad_world.world import Block
from tests.quad_deconfliction import scenes

FINE = SeparationCheck(initial_step_s=0.01)
LIMITS = DeconflictionConfig()
# The smoother's min-snap reaches its waypoints to ~1e-12 m (tests/quad_trajectory); a goal is
# the last waypoint.
GOAL_TOLERANCE_M = 1e-9
# Correctness, not speed, is tested here (benchmarks/deconfliction.py times it): a budget no
# loaded machine runs out of, so the outcome never depends on the CPU.
BUDGET_S = 120.0


@functools.lru_cache(maxsize=None)
def planner_of(scene_name: str, world=None) -> SwarmPlanner:
    scene = SCENES[scene_name]()
    occupancy_map = OccupancyMap.from_world(world or scene.world, scenes.MAP_RESOLUTION_M,
                                            scenes.MAP_MARGIN_M)
    return SwarmPlanner(occupancy_map, TimedMinSnap())


@functools.lru_cache(maxsize=None)
def plan_of(scene_name: str):
    """The scene's plan, made once for the tests that read it (the planner keeps no state a
    plan changes but the slow-down its replans take, which the same plan sets again)."""
    return planner_of(scene_name).plan(SCENES[scene_name]().requests, budget_s=BUDGET_S)


SCENES = {'swap-8': lambda: scenes.swap(8), 'swap-16': lambda: scenes.swap(16),
          'swap-8-pillar': lambda: scenes.swap(8, pillar=True),
          'swap-16-pillar': lambda: scenes.swap(16, pillar=True),
          'door-8': lambda: scenes.door(4), 'swap-12': lambda: scenes.swap(12, radius=2.0)}


def assert_separated(motions) -> None:
    report = check_separation(list(motions), SeparationModel(), check=FINE)
    assert report.separated, report


def assert_clear_of(occupancy_map, motion: Motion, since: float = 0.0) -> None:
    for start, trajectory in motion.pieces:
        if start >= since:
            assert first_collision(trajectory, occupancy_map, 0.25) is None


def assert_solved(plan, requests, occupancy_map) -> None:
    assert plan.held == ()
    for request in requests:
        vehicle = plan.vehicles[request.name]
        assert vehicle.status == PLANNED and vehicle.conflicts_with == ()
        np.testing.assert_allclose(vehicle.motion.start_point, request.start,
                                   atol=GOAL_TOLERANCE_M)
        np.testing.assert_allclose(vehicle.motion.end_point, request.goal, atol=GOAL_TOLERANCE_M)
        assert_clear_of(occupancy_map, vehicle.motion)
        # Slowed to the limits by the plan's samples, with 1 % to spare for what falls
        # between them; sampled again here at the same 5 ms.
        speed, acceleration = vehicle.motion.peak_speed_and_acceleration()
        assert speed <= LIMITS.max_speed_mps and acceleration <= LIMITS.max_acceleration_mps2
    assert plan.separation.separated
    assert_separated(plan.motions.values())


@pytest.mark.parametrize('scene_name', ['swap-8', 'swap-16', 'swap-8-pillar', 'swap-16-pillar',
                                        'door-8'])
def test_each_scene_is_planned_with_the_separation_kept_and_every_goal_reached(scene_name):
    scene = SCENES[scene_name]()
    planner = planner_of(scene_name)
    plan = plan_of(scene_name)
    assert_solved(plan, scene.requests, planner.map)
    assert plan.makespan == pytest.approx(max(v.arrival_time for v in plan.vehicles.values()))


def test_the_door_is_crossed_one_vehicle_at_a_time():
    """Inflated, the door leaves a 0.4 x 0.4 m hole: every vehicle goes through it, and never
    two inside the wall at once (the envelope the planner keeps is 0.34 m along x)."""
    plan = plan_of('door-8')
    times = np.linspace(0.0, plan.separation.until, 4001)
    positions = np.array([m.positions(times) for m in plan.motions.values()])
    in_wall = np.abs(positions[..., 0]) < 0.1
    assert in_wall.any(axis=1).all()
    inside = positions[in_wall]
    assert np.all(np.abs(inside[:, 1]) < 0.2) and np.all(np.abs(inside[:, 2] - 1.5) < 0.2)
    assert in_wall.sum(axis=0).max() <= 1


def replanned_correctly(old: dict, result, switch_time: float, replanned) -> None:
    """No motion changes before the switch; the replanned ones continue the old reference's
    state at the switch (position to jerk); all stay separated."""
    before = np.linspace(switch_time - 2.0, switch_time - 1e-6, 200)
    for name, motion in result.motions.items():
        np.testing.assert_array_equal(motion.positions(before), old[name].positions(before))
        if name in replanned:
            np.testing.assert_allclose(motion.derivatives_at(switch_time + 1e-9),
                                       old[name].derivatives_at(switch_time), atol=1e-5)
    assert_separated(result.motions.values())


def test_goals_exchanged_mid_flight_replan_both_vehicles_from_the_switch_time():
    scene = scenes.swap(8)
    planner = planner_of('swap-8')
    plan = plan_of('swap-8')
    goals = {r.name: r.goal for r in scene.requests}
    # cf1 takes cf2's goal, where cf2 would hover for ever: cf1 alone cannot be planned, so the
    # vehicles after it (cf2 among them, with cf1's goal) are replanned from the switch as well.
    switch_time = 2.0
    result = planner.replan(plan.motions, plan.order, 'cf1', goals['cf2'], switch_time,
                            goals={'cf2': goals['cf1']}, budget_s=BUDGET_S,
                            time_scale=plan.time_scale)
    assert result.held == ()
    assert result.vehicles['cf1'].status == result.vehicles['cf2'].status == PLANNED
    np.testing.assert_allclose(result.motions['cf1'].end_point, goals['cf2'], atol=1e-9)
    np.testing.assert_allclose(result.motions['cf2'].end_point, goals['cf1'], atol=1e-9)
    replanned = [n for n, v in result.vehicles.items() if v.status == PLANNED]
    replanned_correctly(plan.motions, result, switch_time, replanned)
    # Replans take the plan's slow-down; from a moving start they may pass the limits by the
    # start state's own demands, not by the lattice's overshoot (at most a few per cent here).
    for name in replanned:
        speed, acceleration = result.motions[name].peak_speed_and_acceleration()
        assert speed <= 1.1 * LIMITS.max_speed_mps
        assert acceleration <= 1.1 * LIMITS.max_acceleration_mps2
    for name, vehicle in result.vehicles.items():
        if vehicle.status == UNCHANGED:
            assert vehicle.motion is plan.motions[name]


def block_in_one_path(plan, occupancy_world, vehicle: str):
    """A 0.4 m block on `vehicle`'s path that no other motion touches (inflated), and the time
    it reaches it."""
    motion = plan.motions[vehicle]
    for time in np.linspace(3.0, motion.end_time - 1.0, 40):
        x, y, _ = motion.positions([time])[0]
        block = Block([x - 0.2, x + 0.2, y - 0.2, y + 0.2, 0.0, 3.0], name='appeared')
        world = occupancy_world(block)
        others_clear = all(first_collision(trajectory, world, 0.25) is None
                           for name, other in plan.motions.items() if name != vehicle
                           for _, trajectory in other.pieces)
        if others_clear:
            return world, time
    raise AssertionError('no block position found in the scene')


def test_a_block_appearing_in_one_path_of_a_crowded_swarm_replans_that_vehicle_clear_of_it():
    scene = SCENES['swap-12']()
    planner = planner_of('swap-12')
    plan = plan_of('swap-12')
    assert_solved(plan, scene.requests, planner.map)

    def world_with(block):
        return OccupancyMap.from_world(scenes.with_block(scene, block), scenes.MAP_RESOLUTION_M,
                                       scenes.MAP_MARGIN_M)
    new_map, reached = block_in_one_path(plan, world_with, 'cf4')
    assert first_collision(plan.motions['cf4'].pieces[0][1], new_map, 0.25) is not None
    switch_time = reached - 2.5  # seen 2.5 s ahead
    result = planner.replan(plan.motions, plan.order, 'cf4', scene.requests[3].goal,
                            switch_time, occupancy_map=new_map, budget_s=BUDGET_S,
                            time_scale=plan.time_scale)
    assert result.vehicles['cf4'].status == PLANNED
    assert_clear_of(new_map, result.motions['cf4'], since=switch_time)
    np.testing.assert_allclose(result.motions['cf4'].end_point, scene.requests[3].goal,
                               atol=1e-9)
    replanned_correctly(plan.motions, result, switch_time, ['cf4'])


def test_a_vehicle_without_a_plan_holds_and_names_whom_it_conflicts_with():
    """`blocker` is in force and will hover at b's goal for ever, passing b's start on its way:
    b cannot be planned; it holds at its start, in conflict with blocker, and says so."""
    planner = planner_of('swap-8')
    smoother = TimedMinSnap()
    blocker = Motion.single(smoother(np.array([[-2.0, 0.0, 1.5], [2.0, 0.0, 1.5]]),
                                     np.array([4.0]), None))
    request = VehicleRequest('b', np.array([0.0, 0.0, 1.5]), np.array([2.0, 0.0, 1.5]))
    plan = planner.plan([request], in_force={'blocker': blocker}, budget_s=BUDGET_S)
    assert plan.held == ('b',)
    assert plan.vehicles['b'].status == HELD
    assert plan.vehicles['b'].conflicts_with == ('blocker',)
    np.testing.assert_array_equal(plan.motions['b'].positions([0.0, 5.0]),
                                  [[0.0, 0.0, 1.5]] * 2)


def test_an_exhausted_budget_holds_every_vehicle_and_plans_nothing_in_conflict():
    scene = scenes.swap(8)
    plan = planner_of('swap-8').plan(scene.requests, budget_s=0.0)
    assert plan.budget_exhausted and set(plan.held) == {r.name for r in scene.requests}
    assert plan.separation.separated  # everyone waits at a separated start


def test_a_moving_vehicle_that_must_hold_brakes_from_its_reference():
    """cf1 is replanned to a goal inside another's hover: no plan, so from the switch it
    brakes to rest along its velocity, continuing its reference's state."""
    planner = planner_of('swap-8')
    plan = plan_of('swap-8')
    occupied_goal = plan.motions['cf3'].end_point
    result = planner.replan(plan.motions, plan.order, 'cf1', occupied_goal, 2.0,
                            budget_s=0.0, time_scale=plan.time_scale)
    vehicle = result.vehicles['cf1']
    assert vehicle.status == HELD
    np.testing.assert_allclose(vehicle.motion.derivatives_at(2.0 + 1e-9),
                               plan.motions['cf1'].derivatives_at(2.0), atol=1e-5)
    assert np.linalg.norm(vehicle.motion.derivatives_at(vehicle.motion.end_time)[1]) < 1e-6


@pytest.mark.parametrize('requests, message', [
    ([VehicleRequest('a', [0, 0, 1.5], [1, 0, 1.5]),
      VehicleRequest('a', [1, 1, 1.5], [0, 1, 1.5])], 'unique'),
    ([VehicleRequest('a', [0, 0, 9.0], [1, 0, 1.5])], 'a: start'),
    ([VehicleRequest('a', [0, 0, 1.5], [np.nan, 0, 1.5])], 'a: goal must be 3 finite'),
])
def test_bad_requests_are_refused_naming_the_vehicle(requests, message):
    with pytest.raises(ValueError, match=message):
        planner_of('swap-8').plan(requests)


@settings(max_examples=6, deadline=None, derandomize=True)
@given(st.lists(st.tuples(st.integers(0, 11), st.integers(0, 11), st.integers(0, 3)),
                min_size=12, max_size=12, unique=True))
def test_random_swarms_are_never_planned_in_conflict(cells):
    """Six vehicles between random cells of a 0.6 m grid (starts and goals distinct): whatever
    holds, no planned vehicle conflicts with any other, and each planned one reaches its goal."""
    points = [np.array([-3.3 + 0.6 * i, -3.3 + 0.6 * j, 0.6 + 0.6 * k]) for i, j, k in cells]
    requests = [VehicleRequest(f'v{n}', points[n], points[n + 6]) for n in range(6)]
    planner = planner_of('swap-8')
    plan = planner.plan(requests, budget_s=BUDGET_S)
    assert_separated([p.motion for p in plan.vehicles.values() if p.status == PLANNED])
    for request in requests:
        vehicle = plan.vehicles[request.name]
        if vehicle.status == PLANNED:
            assert vehicle.conflicts_with == ()
            np.testing.assert_allclose(vehicle.motion.end_point, request.goal,
                                       atol=GOAL_TOLERANCE_M)
