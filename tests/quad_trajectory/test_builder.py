"""build_trajectory end to end: default world, repair, feasibility, options and errors."""
# Tolerances: the start state and the end position are end values of the min-snap solve, met to
# ~30 eps of the terms of the first or last segment (see test_minsnap.py's TERM_ROUNDING); on
# these metre-scale paths of seconds those terms are below 1e3, so atol 1e-9 holds with a factor
# 1e3 to spare, and the time stretch's rescaling (a division by scale^d) stays inside it too.
import dataclasses
import pathlib

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from quad_model.vehicle import load_vehicle
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.feasibility import Envelope, FlightSamples
from quad_trajectory.minsnap import snap_cost_by_quadrature
from quad_world.occupancy import OccupancyMap, load_occupancy_map
from quad_world.world import World
from tests.fixtures import BLOCK_FIELD

MEAM620 = load_vehicle('meam620')

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
# quad_planner's pruned A* path from the default world's start to its goal.
DEFAULT_WAYPOINTS = np.array([[0.4, 0.4, 1.0], [1.35, 0.65, 1.25], [2.75, 1.95, 2.45],
                              [3.65, 2.65, 2.45], [4.25, 3.35, 2.45], [4.55, 3.55, 2.55],
                              [4.6, 4.6, 2.5]])
# No wall-time limit: results must not depend on the machine's load.
CONFIG = TrajectoryConfig(time_budget_s=1e9)
VEHICLE = MEAM620


@pytest.fixture(scope='module')
def default_map():
    return load_occupancy_map(BLOCK_FIELD)


@pytest.fixture(scope='module')
def corner_map():
    # Right after the corner of an L, a block that the min-snap overshoot runs into.
    world = World.from_dict({'bounds': {'extents': [0, 5, 0, 5, 0, 2]},
                             'blocks': [{'extents': [3.8, 4.5, 0.0, 1.2, 0, 2]}]})
    return OccupancyMap.from_world(world, 0.1, 0.2)


CORNER_PATH = np.array([[0.3, 0.5, 1.0], [3.5, 0.5, 1.0], [3.5, 4.5, 1.0]])


def assert_collision_free(trajectory, occupancy_map, spacing=0.002):
    times = np.arange(0.0, trajectory.duration, spacing / 3.0)  # top speed < 3 m/s here
    assert not occupancy_map.is_occupied(trajectory.evaluate(times)[:, :3]).any()


def assert_passes_through(trajectory, waypoints):
    positions = trajectory.evaluate(trajectory.breakpoints)[:, :3]
    for point in waypoints:
        assert np.linalg.norm(positions - point[:3], axis=1).min() < 1e-9


def assert_within_limits(result, config):
    limits = config.feasibility_limits()
    samples = FlightSamples.of(result.trajectory, 4 * limits.samples_per_segment)
    envelope = Envelope.of(samples, VEHICLE)
    assert envelope.max_speed_mps <= config.max_speed_mps * 1.001
    assert envelope.max_acceleration_mps2 <= config.max_acceleration_mps2 * 1.001
    assert envelope.violated(VEHICLE, limits) == ''


def test_default_world_end_to_end(default_map):
    result = build_trajectory(DEFAULT_WAYPOINTS, CONFIG, default_map)
    trajectory = result.trajectory
    assert_collision_free(trajectory, default_map)
    assert_passes_through(trajectory, DEFAULT_WAYPOINTS)
    assert_within_limits(result, CONFIG)
    np.testing.assert_allclose(trajectory.evaluate([0.0, trajectory.duration], 1), 0.0,
                               atol=1e-9)
    assert result.total_time_s == pytest.approx(result.segment_durations.sum())
    assert result.num_waypoints == result.segment_durations.size + 1
    assert result.num_waypoints >= DEFAULT_WAYPOINTS.shape[0]
    np.testing.assert_allclose(snap_cost_by_quadrature(trajectory), result.costs, rtol=1e-8)
    assert result.cost_mean == pytest.approx(result.costs.mean())
    assert result.iterations > 0 and result.optimization_stop == 'step_tolerance'
    # The trapezoid time over the path length is a lower bound: the smooth curve is stretched
    # until its speed, the binding limit, sits on the limit.
    assert result.time_scale > 1.0 and result.binding_limit == 'speed'
    assert result.max_speed_mps == pytest.approx(CONFIG.max_speed_mps, rel=1e-3)
    # The optimised times beat the proportional ones even before the stretch.
    assert result.costs[:3].sum() * result.time_scale ** 7 < result.initial_costs[:3].sum()
    stages = (result.min_snap_time_s, result.time_optimization_time_s, result.repair_time_s,
              result.feasibility_time_s)
    assert min(stages) >= 0.0 and sum(stages) <= result.solve_time_s


def test_the_corner_overshoot_is_repaired_by_midpoint_insertion(corner_map):
    with pytest.raises(TrajectoryError, match='after 0 repair rounds') as error:
        build_trajectory(CORNER_PATH, dataclasses.replace(CONFIG, max_repair_rounds=0),
                         corner_map)
    assert error.value.code == TrajectoryErrorCode.COLLISION
    result = build_trajectory(CORNER_PATH, CONFIG, corner_map)
    assert result.repair_rounds >= 1
    assert result.num_waypoints > CORNER_PATH.shape[0]
    assert_collision_free(result.trajectory, corner_map)
    assert_passes_through(result.trajectory, CORNER_PATH)
    # The inserted points lie on the original straight segments.
    for point in result.waypoints:
        distances = [np.linalg.norm(np.cross(b - a, point - a)) / np.linalg.norm(b - a)
                     for a, b in zip(CORNER_PATH[:-1], CORNER_PATH[1:])]
        assert min(distances) < 1e-12


def test_a_path_through_an_obstacle_is_a_collision_error(default_map):
    with pytest.raises(TrajectoryError, match='touches the inflated map') as error:
        build_trajectory([[0.4, 0.4, 1.0], [4.6, 4.6, 2.5]], CONFIG, default_map)
    assert error.value.code == TrajectoryErrorCode.COLLISION


def test_a_path_grazing_an_obstacle_edge_is_a_collision_error(default_map):
    # The old planner's path (corner cutting): its segment 3 -> 4 passes exactly through the
    # edge of an occupied voxel, which no smooth curve through it can keep clear of.
    grazing = np.array([[0.4, 0.4, 1.0], [1.25, 0.65, 1.25], [2.75, 1.95, 2.45],
                        [3.35, 2.45, 2.45], [4.55, 3.65, 2.55], [4.6, 4.6, 2.5]])
    with pytest.raises(TrajectoryError, match='waypoint 3 .* touches the inflated map'):
        build_trajectory(grazing, CONFIG, default_map)


def test_total_time_is_kept_without_feasibility_scaling():
    config = dataclasses.replace(CONFIG, total_time_s=20.0, check_feasibility=False)
    result = build_trajectory(DEFAULT_WAYPOINTS, config)
    assert result.total_time_s == pytest.approx(20.0)
    assert (result.time_scale, result.binding_limit) == (1.0, '')
    assert result.initial_segment_durations.sum() == pytest.approx(20.0)


def test_a_short_total_time_is_stretched_to_the_limits():
    config = dataclasses.replace(CONFIG, total_time_s=2.0)
    result = build_trajectory(DEFAULT_WAYPOINTS, config)
    assert result.time_scale > 1.0 and result.binding_limit == 'speed'
    assert result.max_speed_mps == pytest.approx(config.max_speed_mps, rel=1e-3)
    assert result.total_time_s == pytest.approx(2.0 * result.time_scale)
    assert_within_limits(result, config)
    np.testing.assert_allclose(snap_cost_by_quadrature(result.trajectory), result.costs,
                               rtol=1e-8)


def test_without_optimisation_the_times_are_proportional():
    config = dataclasses.replace(CONFIG, optimize_durations=False, check_feasibility=False,
                                 total_time_s=10.0)
    result = build_trajectory(DEFAULT_WAYPOINTS, config)
    assert (result.iterations, result.optimization_stop) == (0, '')
    np.testing.assert_allclose(result.segment_durations, result.initial_segment_durations)
    lengths = np.linalg.norm(np.diff(DEFAULT_WAYPOINTS, axis=0), axis=1)
    np.testing.assert_allclose(result.segment_durations, 10.0 * lengths / lengths.sum())


def test_finite_difference_gradient_and_osqp_give_the_same_trajectory():
    reference = build_trajectory(DEFAULT_WAYPOINTS, CONFIG)
    other = build_trajectory(DEFAULT_WAYPOINTS, dataclasses.replace(
        CONFIG, gradient='finite-difference', solver='osqp'))
    # Both stop when no duration moves by more than step_tolerance_s (1e-4 s), a few steps' worth
    # from the optimum, so the times agree to ~1e-3 of ~1 s whatever path another CPU's rounding
    # takes; the cost is flat there (quadratic in the times), so it agrees to the square of that
    # and 1e-3 is loose. OSQP's polished solution equals the direct one to ~1e-12.
    np.testing.assert_allclose(other.segment_durations, reference.segment_durations, rtol=1e-3)
    np.testing.assert_allclose(other.costs, reference.costs, rtol=1e-3)


def test_a_moving_start_keeps_its_state_through_the_stretch():
    velocity, acceleration = np.array([0.8, -0.3, 0.2]), np.array([0.5, 0.0, -0.4])
    config = dataclasses.replace(CONFIG, total_time_s=3.0)
    result = build_trajectory(DEFAULT_WAYPOINTS, config, start_velocity=velocity,
                              start_acceleration=acceleration)
    assert result.time_scale > 1.0
    start = result.trajectory.evaluate_derivatives(0.0, 3)
    np.testing.assert_allclose(start[1, :3], velocity, atol=1e-9)
    np.testing.assert_allclose(start[2, :3], acceleration, atol=1e-9)
    assert_within_limits(result, config)
    with pytest.raises(TrajectoryError, match='start_velocity') as error:
        build_trajectory(DEFAULT_WAYPOINTS, config, start_velocity=[1.0, np.nan, 0.0])
    assert error.value.code == TrajectoryErrorCode.INVALID_PATH


@pytest.mark.parametrize('goal', [(0.6, 1.0, 0.0), (-1.0, 0.5, 0.0), (-0.5, 0.0, 0.3)],
                         ids=['sideways', 'behind', 'back-and-up'])
def test_a_replan_that_turns_a_fast_start_round_meets_the_limits(goal):
    # 2 m/s along x and a goal beside or behind: the acceleration of the re-solved curve falls
    # only as 1/stretch, which a stretch assuming pure time scaling never catches up with.
    velocity, jerk = np.array([2.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    result = build_trajectory(np.array([(0.0, 0.0, 0.0), goal]), CONFIG, start_velocity=velocity,
                              start_jerk=jerk)
    start = result.trajectory.evaluate_derivatives(0.0, 3)
    np.testing.assert_allclose(start[1, :3], velocity, atol=1e-9)
    np.testing.assert_allclose(start[3, :3], jerk, atol=1e-9)
    assert result.max_acceleration_mps2 <= CONFIG.max_acceleration_mps2 * 1.01
    np.testing.assert_allclose(result.trajectory.evaluate(result.total_time_s)[:3], goal,
                               atol=1e-9)


def test_a_start_speeding_up_at_the_speed_limit_is_flown_down_from_its_peak():
    # At the 1.5 m/s limit and still accelerating along x: no stretch keeps it under 1.5 m/s
    # (the start acceleration and jerk are held), so the peak it must reach is allowed.
    velocity, acceleration = np.array([1.5, 0.0, 0.0]), np.array([2.0, 0.0, 0.0])
    result = build_trajectory(np.array([(0.0, 0.0, 0.0), (3.0, 1.0, 0.0)]), CONFIG,
                              start_velocity=velocity, start_acceleration=acceleration)
    start = result.trajectory.evaluate_derivatives(0.0, 3)
    np.testing.assert_allclose(start[2, :3], acceleration, atol=1e-9)
    # Measured: a peak of 2.29 m/s over 3.87 s (the unstretched curve peaks at 2.23 m/s, and
    # every stretch raises the peak: the acceleration is held longer).
    assert CONFIG.max_speed_mps < result.max_speed_mps < 1.1 * 2.29
    assert result.binding_limit == 'speed (start state)'
    assert result.total_time_s < 1.1 * 3.87


def vector_of_norm(draw, largest: float) -> np.ndarray:
    direction = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(3)]) + 1e-3
    return direction / np.linalg.norm(direction) * draw(st.floats(0.0, largest))


@st.composite
def moving_starts(draw):
    """A reference within the limits (speed <= 1.5 m/s, acceleration <= 3 m/s^2), its jerk,
    and a goal 0.1 m to 3 m away on each axis (a goal where the reference is is a hold, not a
    build): what a replan starts from."""
    goal = np.array([draw(st.floats(-3.0, 3.0)) for _ in range(3)])
    assume(np.linalg.norm(goal) >= 0.1)
    return (vector_of_norm(draw, CONFIG.max_speed_mps),
            vector_of_norm(draw, CONFIG.max_acceleration_mps2), vector_of_norm(draw, 5.0), goal)


@given(moving_starts())
@settings(max_examples=60, derandomize=True, deadline=None)
def test_every_replan_from_a_state_within_the_limits_is_built(start):
    # Measured on 300 seeded starts before this rule: 12 raised INFEASIBLE (4 %).
    velocity, acceleration, jerk, goal = start
    result = build_trajectory(np.array([np.zeros(3), goal]), CONFIG, start_velocity=velocity,
                              start_acceleration=acceleration, start_jerk=jerk)
    held = result.trajectory.evaluate_derivatives(0.0, 3)[1:, :3]
    np.testing.assert_allclose(held, [velocity, acceleration, jerk], atol=1e-9)
    limits = CONFIG.feasibility_limits().covering(np.array([velocity, acceleration, jerk]))
    envelope = Envelope.of(FlightSamples.of(result.trajectory, limits.samples_per_segment),
                           VEHICLE)
    assert envelope.violated(VEHICLE, limits) == '', 'the vehicle limits hold always'
    if not result.binding_limit.endswith('(start state)'):
        assert envelope.max_speed_mps <= limits.max_speed_mps * 1.001
        assert envelope.max_acceleration_mps2 <= limits.max_acceleration_mps2 * 1.001


def test_free_end_keeps_moving_at_the_goal():
    config = dataclasses.replace(CONFIG, free_end=True, check_feasibility=False,
                                 total_time_s=8.0)
    result = build_trajectory(DEFAULT_WAYPOINTS, config)
    end_speed = np.linalg.norm(result.trajectory.evaluate(result.total_time_s, 1))
    assert end_speed > 0.01


def test_yaw_waypoints_give_a_yaw_axis():
    waypoints = np.column_stack([DEFAULT_WAYPOINTS, np.linspace(0.0, 1.0, len(DEFAULT_WAYPOINTS))])
    result = build_trajectory(waypoints, CONFIG)
    assert result.trajectory.num_axes == 4 and result.costs.shape == (4,)
    np.testing.assert_allclose(result.trajectory.evaluate(result.trajectory.breakpoints)[:, 3],
                               waypoints[:, 3], atol=1e-9)
    assert result.cost_mean == pytest.approx(result.costs[:3].mean())


def test_near_duplicates_are_merged_and_counted():
    waypoints = np.insert(DEFAULT_WAYPOINTS, 2, DEFAULT_WAYPOINTS[1] + 0.001, axis=0)
    result = build_trajectory(waypoints, CONFIG)
    assert result.merged_waypoints == 1
    assert result.num_waypoints == DEFAULT_WAYPOINTS.shape[0]


def test_invalid_waypoints_and_infeasible_limits_raise_with_their_codes():
    with pytest.raises(TrajectoryError) as error:
        build_trajectory([[0.0, 0.0, 1.0]], CONFIG)
    assert error.value.code == TrajectoryErrorCode.INVALID_PATH
    weak = dataclasses.replace(CONFIG, rotor_speed_fraction=0.5)
    with pytest.raises(TrajectoryError) as error:
        build_trajectory(DEFAULT_WAYPOINTS, weak)
    assert error.value.code == TrajectoryErrorCode.INFEASIBLE


def test_a_stretched_moving_start_is_checked_for_collisions_again(default_map):
    # Heading towards the second waypoint, too fast for the given total time.
    direction = DEFAULT_WAYPOINTS[1] - DEFAULT_WAYPOINTS[0]
    velocity = 0.8 * direction / np.linalg.norm(direction)
    config = dataclasses.replace(CONFIG, total_time_s=3.0)
    result = build_trajectory(DEFAULT_WAYPOINTS, config, default_map, start_velocity=velocity)
    assert result.time_scale > 1.0
    np.testing.assert_allclose(result.trajectory.evaluate(0.0, 1)[:3], velocity, atol=1e-9)
    assert_collision_free(result.trajectory, default_map)
    assert_within_limits(result, config)


WARM_UP_PROBE = """
import sys
from quad_world import kernels
from quad_trajectory.builder import warm_up
warm_up(with_collision_check=sys.argv[1] == 'on')
print(len(kernels.segment_is_free.signatures), len(kernels.blocked_chords.signatures))
"""


@pytest.mark.parametrize('check, compiled', [('off', '0 0'), ('on', '1 1')])
def test_warm_up_loads_the_collision_check_only_when_it_is_on(check, compiled):
    # In a fresh interpreter: in this one other tests have compiled the kernels already.
    import subprocess
    import sys
    done = subprocess.run([sys.executable, '-c', WARM_UP_PROBE, check], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == compiled.split()
