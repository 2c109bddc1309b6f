"""Stops and holds: they start from the reference at the switch time, end at rest, keep clear of
the map, and a stop short of an obstacle ahead stops there."""
# Tolerances: a stop is one min-snap segment from the reference's state to rest, its end values
# met to ~30 eps of its terms (test_minsnap.py's TERM_ROUNDING), which a short, hard stop makes
# large (its jerk over T^3): atol 1e-9, seen at most 7e-11 over CPU kernels; a hold is a constant
# polynomial, exact to an ulp of its position: 1e-12.
import numpy as np
import pytest

from quad_model.flat_outputs import FlatOutputs
from quad_model.schedule import TrajectorySchedule
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.minsnap import MinSnapProblem, solve_min_snap
from quad_trajectory.stopping import (HOLD_DURATION_S, STOP_DECELERATION_SHARE, build_hold,
                                      build_stop, plan_stop)
from quad_world.occupancy import OccupancyMap
from quad_world.world import World

CONFIG = TrajectoryConfig(time_budget_s=1e9)
OPEN = OccupancyMap.from_world(World.from_dict({'bounds': {'extents': [0, 10, 0, 3, 0, 3]}}),
                               0.1, 0.2)
WALLED_WORLD = World.from_dict({'bounds': {'extents': [0, 10, 0, 3, 0, 3]},
                                'blocks': [{'extents': [4.0, 4.2, 0, 3, 0, 3]}]})
WALLED = OccupancyMap.from_world(WALLED_WORLD, 0.1, 0.2)


def cruise():
    """From rest at x = 1 to rest at x = 9 in 12 s: 1.46 m/s in the middle."""
    trajectory = solve_min_snap(MinSnapProblem(np.array([[1, 1.5, 1.5], [9, 1.5, 1.5]])),
                                [12.0]).trajectory
    schedule = TrajectorySchedule()
    return schedule.add(trajectory, 100.0)


def assert_starts_at_the_reference_and_ends_at_rest(result, reference):
    trajectory = result.trajectory
    for d, expected in enumerate((reference.position, reference.velocity,
                                  reference.acceleration, reference.jerk)):
        np.testing.assert_allclose(trajectory.evaluate(0.0, d)[:3], expected, atol=1e-9)
    for d in (1, 2, 3):
        np.testing.assert_allclose(trajectory.evaluate(trajectory.duration, d)[:3], 0.0,
                                   atol=1e-9)


def test_a_stop_brakes_along_the_path_within_the_limits_in_open_space():
    entry = cruise()
    switch = 104.0
    reference = entry.reference_at(switch)
    result, plan = build_stop(entry, switch, CONFIG, OPEN)
    assert_starts_at_the_reference_and_ends_at_rest(result, reference)
    speed = np.linalg.norm(reference.velocity)
    deceleration = STOP_DECELERATION_SHARE * CONFIG.max_acceleration_mps2
    assert plan.distance_m == pytest.approx(speed ** 2 / (2 * deceleration))
    end = result.trajectory.evaluate(result.trajectory.duration)[:3]
    assert end[0] - reference.position[0] == pytest.approx(plan.distance_m, rel=1e-6)
    # Half the limit for the deceleration, the rest for the blend: stops from every point of
    # this flight measured at most 1.12x the limit.
    assert result.max_acceleration_mps2 <= CONFIG.max_acceleration_mps2 * 1.2


def test_a_stop_ends_short_of_an_obstacle_ahead_and_keeps_clear_of_it():
    entry = cruise()
    # The switch time at which the reference is 0.2 m before the wall inflated by the margin
    # (x = 3.8): closer than the braking distance.
    times = np.linspace(100.0, 112.0, 12001)
    switch = times[np.searchsorted(entry.trajectory.evaluate(times - 100.0)[:, 0], 3.6)]
    reference = entry.reference_at(switch)
    result, plan = build_stop(entry, switch, CONFIG, WALLED)
    assert plan.distance_m < plan.braking_distance_m, 'the wall forces a harder stop'
    samples = result.trajectory.sample(0.01)[1][:, :3]
    assert not WALLED.is_occupied(samples).any() and samples[:, 0].max() < 3.8
    assert_starts_at_the_reference_and_ends_at_rest(result, reference)


def test_a_stop_inside_the_margin_brakes_at_the_limit_and_short_of_the_wall():
    entry = cruise()
    # A 0.5 m margin, and the reference 0.1 m inside it at 1.46 m/s: the wall appeared too
    # close ahead for a stop at half the limit (0.71 m), not for one at the limit (0.36 m).
    walled = OccupancyMap.from_world(WALLED_WORLD, 0.1, 0.5)
    times = np.linspace(100.0, 112.0, 12001)
    switch = times[np.searchsorted(entry.trajectory.evaluate(times - 100.0)[:, 0], 3.6)]
    reference = entry.reference_at(switch)
    assert walled.is_occupied([reference.position])[0]
    result, plan = build_stop(entry, switch, CONFIG, walled, escape_radius=0.6)
    assert_starts_at_the_reference_and_ends_at_rest(result, reference)
    speed = np.linalg.norm(reference.velocity)
    assert plan.distance_m == pytest.approx(speed ** 2 / (2 * CONFIG.max_acceleration_mps2))
    samples = result.trajectory.sample(0.01)[1][:, :3]
    assert samples[:, 0].max() < 4.0, 'it stops short of the wall itself'


def test_a_hold_at_rest_is_the_point_itself():
    result = build_hold(FlatOutputs.hover((2.0, 1.5, 1.5)), (2.0, 1.5, 1.5), CONFIG, OPEN)
    assert result.trajectory.duration == pytest.approx(HOLD_DURATION_S)
    np.testing.assert_allclose(result.trajectory.sample(0.1)[1][:, :3], [[2.0, 1.5, 1.5]] * 11,
                               atol=1e-12)


def test_a_hold_while_moving_comes_back_to_the_point():
    moving = FlatOutputs(position=(2.0, 1.5, 1.5), velocity=(1.0, 0.0, 0.0))
    result = build_hold(moving, (2.0, 1.5, 1.5), CONFIG, OPEN)
    assert_starts_at_the_reference_and_ends_at_rest(result, moving)
    np.testing.assert_allclose(result.trajectory.evaluate(result.trajectory.duration)[:3],
                               (2.0, 1.5, 1.5), atol=1e-9)
    assert result.max_acceleration_mps2 <= CONFIG.max_acceleration_mps2 * 1.4  # measured 1.26x


def test_a_stop_from_rest_holds_in_place():
    entry = cruise()
    plan = plan_stop(entry, 100.0, OPEN, CONFIG.max_acceleration_mps2)
    assert plan.distance_m == 0.0 and np.array_equal(plan.waypoints[0], plan.waypoints[1])
