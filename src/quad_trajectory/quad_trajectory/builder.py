"""The trajectory build: waypoints in, a smooth, feasible, collision-free trajectory out (pure
core; what the node, the CLI and the orchestrator call).

Stages, each timed: waypoint checks and merging; initial segment durations (proportional to length,
for the configured total time or one from the speed and acceleration limits); the min-snap
solve; the segment-time optimisation at fixed total time; collision check and repair against the
inflated map (midpoint insertion, re-solve, bounded rounds; the repaired times are the halved
optimised ones, not re-optimised); the feasibility stretch for the vehicle limits (from a moving
start it re-solves, changing the path, so it alternates with further repair rounds). A failure
raises TrajectoryError whose code is the TrajectoryStatus ERROR_* of the stage.
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from quad_model.polynomial import PiecewisePolynomial
from quad_model.vehicle import VehicleParams, load_vehicle
from quad_trajectory.allocation import durations_from_limits, proportional_durations
from quad_trajectory.collision import check_waypoint_path, insert_midpoints, rounds_needed_message
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.feasibility import (ACCELERATION, SPEED, Envelope, FlightSamples,
                                         make_feasible)
from quad_trajectory.minsnap import SNAP, MinSnapError, MinSnapProblem, solve_min_snap
from quad_trajectory.time_optimization import optimize_segment_durations
from quad_trajectory.waypoints import POSITION_AXES, prepare_waypoints
from quad_world import kernels as segment_kernels
from quad_world.collision import colliding_segments

# A moving start cannot be stretched by time_scaled (it would slow the start state too): the
# stretched times are re-solved with the given start state and checked again, this many times
# (each round cuts the remaining excess about tenfold on the default world).
MAX_RESOLVED_STRETCHES = 8
# The snap cost of a trajectory stretched by alpha is alpha^-7 times the original.
COST_TIME_EXPONENT = -(2 * SNAP - 1)


@dataclasses.dataclass(frozen=True, eq=False)
class TrajectoryResult:
    """A built trajectory and everything quad_msgs/TrajectoryStatus reports about it.

    trajectory              x, y, z (and yaw if the waypoints had it), order 7
    waypoints               (m, 3|4) after merging and repair insertions
    segment_durations           [s] final (optimised, repaired, stretched)
    costs                   per axis, integral of squared snap of the final trajectory
                            [m^2/s^7; rad^2/s^7 for yaw]
    initial_segment_durations   [s] the allocation before optimisation
    initial_costs           per axis at the initial times
    iterations              time-optimisation iterations (0 when off)
    optimization_stop       why the optimisation stopped ('' when off)
    repair_rounds           collision-repair rounds that inserted waypoints
    time_scale              feasibility stretch alpha >= 1 (1: none)
    binding_limit           'speed', 'acceleration', 'thrust', 'rotor_speed' or ''
    max_speed_mps, max_acceleration_mps2   along the final trajectory
    *_time_s                [s] wall times of the stages and of the whole build
    merged_waypoints        input waypoints merged into a near neighbour
    """

    trajectory: PiecewisePolynomial
    waypoints: np.ndarray
    segment_durations: np.ndarray
    costs: np.ndarray
    initial_segment_durations: np.ndarray
    initial_costs: np.ndarray
    iterations: int
    optimization_stop: str
    repair_rounds: int
    time_scale: float
    binding_limit: str
    max_speed_mps: float
    max_acceleration_mps2: float
    min_snap_time_s: float
    time_optimization_time_s: float
    repair_time_s: float
    feasibility_time_s: float
    solve_time_s: float
    merged_waypoints: int

    @property
    def cost_mean(self) -> float:
        """Mean of the x, y, z costs, as the seed reports it [m^2/s^7]."""
        return float(self.costs[:POSITION_AXES].mean())

    @property
    def initial_cost_mean(self) -> float:
        return float(self.initial_costs[:POSITION_AXES].mean())

    @property
    def total_time_s(self) -> float:
        return self.trajectory.duration

    @property
    def num_waypoints(self) -> int:
        return self.waypoints.shape[0]


class _Stopwatch:
    def __init__(self):
        self.started = time.perf_counter()

    def lap(self) -> float:
        now = time.perf_counter()
        elapsed, self.started = now - self.started, now
        return elapsed


def _solve(problem: MinSnapProblem, times: np.ndarray, config: TrajectoryConfig):
    try:
        return solve_min_snap(problem, times, config.solver)
    except MinSnapError as error:
        raise TrajectoryError(TrajectoryErrorCode.SOLVER, str(error)) from None


def _problem(waypoints: np.ndarray, start_derivatives, config: TrajectoryConfig):
    return MinSnapProblem(waypoints, start_derivatives, config.free_end)


def _start_derivatives(num_axes: int, start_velocity, start_acceleration, start_jerk=None):
    """(3, num_axes) velocity, acceleration, jerk at the start, or None (at rest)."""
    given = ((0, start_velocity, 'start_velocity'), (1, start_acceleration, 'start_acceleration'),
             (2, start_jerk, 'start_jerk'))
    if all(value is None for _, value, _ in given):
        return None
    derivatives = np.zeros((3, num_axes))
    for row, value, name in given:
        if value is None:
            continue
        value = np.asarray(value, dtype=np.float64).ravel()
        if value.size != POSITION_AXES or not np.all(np.isfinite(value)):
            raise TrajectoryError(TrajectoryErrorCode.INVALID_PATH,
                                  f'{name} must be 3 finite numbers, got {value.tolist()}')
        derivatives[row, :POSITION_AXES] = value
    return derivatives


def initial_segment_durations(waypoints: np.ndarray, config: TrajectoryConfig) -> np.ndarray:
    if config.total_time_s > 0:
        return proportional_durations(waypoints, config.total_time_s)
    return durations_from_limits(waypoints, config.max_speed_mps, config.max_acceleration_mps2)


@dataclasses.dataclass(frozen=True)
class CollisionCheck:
    """What a build checks its trajectory against: the inflated map, and how far from its start
    a trajectory that starts inside the margin may cross occupied voxels on its way out."""

    occupancy_map: object
    spacing_fraction: float
    escape_radius: float = 0.0
    """[m] 0: the whole trajectory keeps clear of the map"""

    def segments(self, trajectory: PiecewisePolynomial) -> np.ndarray:
        return colliding_segments(trajectory, self.occupancy_map, self.spacing_fraction,
                                  self.escape_radius)

    def check_waypoints(self, waypoints: np.ndarray) -> None:
        """The repair's precondition; waypoints within the escape radius of an escaping start
        are on the way out, and are not checked."""
        if self.escape_radius > 0:
            positions = waypoints[:, :POSITION_AXES]
            waypoints = waypoints[np.linalg.norm(positions - positions[0], axis=1)
                                  > self.escape_radius]
        if len(waypoints):
            check_waypoint_path(waypoints, self.occupancy_map)


def _collision_check(occupancy_map, config: TrajectoryConfig, escape_radius: float):
    if occupancy_map is None:
        return None
    return CollisionCheck(occupancy_map, config.collision_sample_fraction, escape_radius)


def build_trajectory(waypoints, config: TrajectoryConfig = TrajectoryConfig(),
                     occupancy_map=None, vehicle: VehicleParams | None = None,
                     start_velocity=None, start_acceleration=None, start_jerk=None,
                     escape_radius: float = 0.0) -> TrajectoryResult:
    """The trajectory through `waypoints` ((m, 3) [m], or (m, 4) with yaw [rad]).

    occupancy_map  an inflated quad_world OccupancyMap: turns on the collision check and
                   repair (None: no check)
    vehicle        the limits' vehicle (None: the default preset, quad_model.vehicle)
    start_velocity, start_acceleration, start_jerk  (3,) [m/s, m/s^2, m/s^3] to start from a
                   moving state, a replan's reference at its switch time (None: at rest)
    escape_radius  [m] a start inside the inflated margin may cross occupied voxels this close
                   to it on its first segment (see CollisionCheck)
    TrajectoryError with the failing stage's code otherwise.
    """
    total = _Stopwatch()
    watch = _Stopwatch()
    raw_count = len(waypoints) if hasattr(waypoints, '__len__') else 0
    points = prepare_waypoints(waypoints, config.merge_distance_m)
    start = _start_derivatives(points.shape[1], start_velocity, start_acceleration, start_jerk)
    problem = _problem(points, start, config)
    times = initial_segment_durations(points, config)
    watch.lap()
    solution = _solve(problem, times, config)
    min_snap_time = watch.lap()
    initial = _Initial(times, solution.costs, min_snap_time, raw_count - points.shape[0])
    if config.optimize_durations and problem.num_segments > 1:
        try:
            optimised = optimize_segment_durations(problem, times, config.time_optimization())
        except MinSnapError as error:
            raise TrajectoryError(TrajectoryErrorCode.SOLVER,
                                  f'time optimisation: {error}') from None
        initial = dataclasses.replace(initial, iterations=optimised.iterations,
                                      optimization_stop=optimised.stop_reason)
        solution = _solve(problem, optimised.segment_durations, config)
    return _finish(problem, solution, config, _collision_check(occupancy_map, config,
                                                               escape_radius),
                   vehicle, initial, watch, total)


def build_with_durations(waypoints, segment_durations, config: TrajectoryConfig,
                         occupancy_map=None, vehicle: VehicleParams | None = None,
                         start_velocity=None, start_acceleration=None, start_jerk=None,
                         escape_radius: float = 0.0) -> TrajectoryResult:
    """The trajectory through `waypoints` with the given `segment_durations` [s] (a stop, a
    hold), without merging or optimisation: then the same repair and limits as
    build_trajectory. Consecutive waypoints may coincide (a stop and return to a point)."""
    total = _Stopwatch()
    watch = _Stopwatch()
    points = np.asarray(waypoints, dtype=np.float64)
    times = np.asarray(segment_durations, dtype=np.float64)
    if points.ndim != 2 or points.shape[0] != times.size + 1 or not np.all(np.isfinite(points)):
        raise TrajectoryError(TrajectoryErrorCode.INVALID_PATH,
                              f'{times.size} segment durations need {times.size + 1} finite '
                              f'waypoints, got an array of shape {points.shape}')
    start = _start_derivatives(points.shape[1], start_velocity, start_acceleration, start_jerk)
    problem = _problem(points, start, config)
    watch.lap()
    solution = _solve(problem, times, config)
    initial = _Initial(times, solution.costs, watch.lap(), 0)
    return _finish(problem, solution, config, _collision_check(occupancy_map, config,
                                                               escape_radius),
                   vehicle, initial, watch, total)


@dataclasses.dataclass(frozen=True)
class _Initial:
    """What a build knows before its repair and feasibility stages."""

    segment_durations: np.ndarray
    costs: np.ndarray
    min_snap_time_s: float
    merged_waypoints: int
    iterations: int = 0
    optimization_stop: str = ''


def _finish(problem, solution, config, check, vehicle, initial: _Initial, watch,
            total) -> TrajectoryResult:
    """Repair against `check` (None: no map), the feasibility stretch, and the result."""
    optimization_time = watch.lap()
    repair_rounds = 0
    if check is not None:
        problem, solution, repair_rounds = _repair(problem, solution, check, config)
    repair_time = watch.lap()
    feasible = _make_feasible(problem, solution, config, vehicle or load_vehicle(), check,
                              repair_rounds)
    feasibility_time = watch.lap()
    trajectory = feasible.trajectory
    return TrajectoryResult(
        trajectory=trajectory, waypoints=feasible.problem.waypoints,
        segment_durations=trajectory.segment_durations, costs=feasible.costs,
        initial_segment_durations=initial.segment_durations, initial_costs=initial.costs,
        iterations=initial.iterations, optimization_stop=initial.optimization_stop,
        repair_rounds=feasible.repair_rounds, time_scale=feasible.time_scale,
        binding_limit=feasible.binding_limit, max_speed_mps=feasible.envelope.max_speed_mps,
        max_acceleration_mps2=feasible.envelope.max_acceleration_mps2,
        min_snap_time_s=initial.min_snap_time_s, time_optimization_time_s=optimization_time,
        repair_time_s=repair_time, feasibility_time_s=feasibility_time,
        solve_time_s=total.lap(), merged_waypoints=initial.merged_waypoints)


def _repair(problem: MinSnapProblem, solution, check: CollisionCheck, config: TrajectoryConfig):
    """(problem, solution, rounds) collision-free in the map, or TrajectoryError(COLLISION)."""
    settings = config.repair_settings()
    check.check_waypoints(problem.waypoints)
    rounds = 0
    while True:
        segments = check.segments(solution.trajectory)
        if segments.size == 0:
            return problem, solution, rounds
        if rounds == settings.max_rounds:
            raise TrajectoryError(TrajectoryErrorCode.COLLISION,
                                  rounds_needed_message(rounds, segments))
        waypoints, times = insert_midpoints(problem.waypoints,
                                            solution.trajectory.segment_durations, segments)
        problem = _problem(waypoints, problem.start_derivatives, config)
        solution = _solve(problem, times, config)
        rounds += 1


@dataclasses.dataclass(frozen=True)
class _Feasible:
    """The outcome of the feasibility stage (a moving start may also have repaired further)."""

    problem: MinSnapProblem
    trajectory: PiecewisePolynomial
    costs: np.ndarray
    time_scale: float
    binding_limit: str
    envelope: Envelope
    repair_rounds: int


def _make_feasible(problem: MinSnapProblem, solution, config: TrajectoryConfig,
                   vehicle: VehicleParams, check, repair_rounds: int) -> _Feasible:
    limits = config.feasibility_limits().covering(problem.start_derivatives)
    trajectory = solution.trajectory
    if not config.check_feasibility:
        envelope = Envelope.of(FlightSamples.of(trajectory, limits.samples_per_segment), vehicle)
        return _Feasible(problem, trajectory, solution.costs, 1.0, '', envelope, repair_rounds)
    result = make_feasible(trajectory, vehicle, limits)
    if result.time_scale == 1.0:
        return _Feasible(problem, trajectory, solution.costs, 1.0, '', result.envelope,
                         repair_rounds)
    if not np.any(problem.start_derivatives):
        # J(alpha T) = alpha^-7 J(T) from rest: the stretched trajectory is the optimum for the
        # stretched times (the same path), and its cost follows exactly.
        costs = solution.costs * result.time_scale ** COST_TIME_EXPONENT
        return _Feasible(problem, result.trajectory, costs, result.time_scale,
                         result.binding_limit, result.envelope, repair_rounds)
    return _stretch_moving_start(problem, solution.trajectory.segment_durations, result, vehicle,
                                 config, check, repair_rounds)


def _stretch_moving_start(problem, times, result, vehicle, config, check,
                          repair_rounds) -> _Feasible:
    """From a moving start, time_scaled would slow the start state too, so the stretched times
    are re-solved with the given start state, which changes the path: the stretch and the
    collision repair then alternate until both hold (within max_repair_rounds in all)."""
    unstretched = float(times.sum())
    scale, binding = result.time_scale, result.binding_limit
    while True:
        solution, envelope, binding = _resolve_until_feasible(problem, times, scale, binding,
                                                              vehicle, config)
        segments = np.empty(0) if check is None else check.segments(solution.trajectory)
        if segments.size == 0:
            return _Feasible(problem, solution.trajectory, solution.costs,
                             solution.trajectory.duration / unstretched, binding, envelope,
                             repair_rounds)
        if repair_rounds == config.max_repair_rounds:
            raise TrajectoryError(TrajectoryErrorCode.COLLISION,
                                  rounds_needed_message(repair_rounds, segments)
                                  + ' and the stretch from the given start state')
        waypoints, times = insert_midpoints(problem.waypoints,
                                            solution.trajectory.segment_durations, segments)
        problem = _problem(waypoints, problem.start_derivatives, config)
        scale = 1.0
        repair_rounds += 1


def _next_stretch(previous, log_scale: float, log_excess: float) -> float:
    """The factor to stretch by after a check found `log_excess` at `log_scale`.

    The check's own stretch assumes pure time scaling (acceleration falling as 1/alpha^2), but
    the start state is held: a curve that must turn a fast start round re-solves with an
    acceleration falling only about as 1/alpha, and the pure stretch creeps up on the limit.
    From the second round on, a secant step in log-log through the last two rounds, between
    the pure stretch and its square."""
    if previous is None:
        return math.exp(log_excess)
    last_scale, last_excess = previous
    step = log_excess * (log_scale - last_scale) / (last_excess - log_excess)
    return math.exp(min(max(step, log_excess), 2.0 * log_excess))


def _resolve_until_feasible(problem, times, scale, binding, vehicle, config):
    """(solution at times * stretch meeting the limits, its envelope, the binding limit).

    A start state above a speed or acceleration limit, or moving towards it (accelerating
    along its velocity, jerking along its acceleration), may pass it whatever the stretch (a
    longer stretch can even raise the peak: the held acceleration lasts longer). The vehicle's
    own limits (thrust, rotor speeds) are never given up; when only the speed or acceleration
    limit is still passed after the last round, the stretch that passed it least is kept, and
    the binding limit says it comes from the start state."""
    limits = config.feasibility_limits().covering(problem.start_derivatives)
    previous = None  # (log of the stretch, log of the excess the check found there)
    least = None     # (excess, solution, envelope, limit) of the kinematic excess least passed
    for _ in range(MAX_RESOLVED_STRETCHES):
        solution = _solve(problem, times * scale, config)
        check = make_feasible(solution.trajectory, vehicle, limits)
        if check.time_scale == 1.0:
            return solution, check.envelope, binding
        binding = check.binding_limit
        if binding in (SPEED, ACCELERATION) and (least is None or check.time_scale < least[0]):
            envelope = Envelope.of(FlightSamples.of(solution.trajectory,
                                                    limits.samples_per_segment), vehicle)
            if not envelope.violated(vehicle, limits):
                least = (check.time_scale, solution, envelope, binding)
        checked = (math.log(scale), math.log(check.time_scale))
        if previous is not None and checked[1] >= previous[1]:
            break  # a longer stretch no longer helps
        scale *= _next_stretch(previous, *checked)
        previous = checked
        # Stretching by the tolerance more lands on the feasible side.
        scale *= 1.0 + limits.scale_tolerance
    if least is not None:
        _, solution, envelope, limit = least
        return solution, envelope, f'{limit} (start state)'
    raise TrajectoryError(TrajectoryErrorCode.INFEASIBLE,
                          f'the {binding} limit is still violated after stretching time '
                          f'{scale:.3g}x from the given start state')


WARM_UP_WAYPOINTS = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0))


def warm_up(config: TrajectoryConfig = TrajectoryConfig(),
            with_collision_check: bool = False) -> float:
    """[s] Build a tiny trajectory once, so that the first real build does not pay one-off
    costs (first LAPACK and OSQP calls, index caches; about 4 ms measured): the node calls this
    at start-up, the orchestrator may before it times a build. With the collision check, also
    load its compiled segment test (quad_world's numba kernels: a few hundred ms from their disk
    cache, seconds when they compile)."""
    began = time.perf_counter()
    build_trajectory(WARM_UP_WAYPOINTS, config)
    if with_collision_check:
        segment_kernels.warm_up()
    return time.perf_counter() - began
