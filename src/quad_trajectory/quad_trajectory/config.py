"""Configuration of the trajectory server and the quad-traj CLI: the one home of every option,
limit and tolerance of quad_trajectory (no rclpy).

The node declares one ROS parameter per field (config/trajectory.yaml documents them under the key
`quad_trajectory`); the CLI reads the same YAML with quad_common.config.load_config. The pieces
of the pipeline take the small typed settings built by the methods at the end.
"""
import dataclasses

import numpy as np

from quad_config.fields import (documented, require, require_choice, require_non_negative,
                                require_positive)
from quad_model.separation import SeparationModel
from quad_model.vehicle import vehicle_field
from quad_world.collision import DEFAULT_SPACING_FRACTION
from quad_world.vehicles import is_vehicle_name
from quad_trajectory.minsnap import METHODS

ANALYTIC = 'analytic'
FINITE_DIFFERENCE = 'finite-difference'
GRADIENTS = (ANALYTIC, FINITE_DIFFERENCE)


@dataclasses.dataclass(frozen=True)
class TimeOptimizationSettings:
    """Projected gradient descent on the segment durations at fixed total time (seed section
    3.3)."""

    gradient: str                 # ANALYTIC or FINITE_DIFFERENCE
    min_segment_duration_s: float     # [s] lower bound of every segment duration
    step_tolerance_s: float       # [s] stop when no segment duration moves by more than this
    max_iterations: int
    time_budget_s: float          # [s] wall-time budget
    initial_step_fraction: float  # first trial step moves a time by this fraction of the mean
    sufficient_decrease: float    # Armijo constant
    backtracking_factor: float    # step shrink factor of the line search
    max_backtracks: int
    finite_difference_step: float  # relative to the shortest segment duration


@dataclasses.dataclass(frozen=True)
class FeasibilityLimits:
    """Vehicle limits that the feasibility check enforces by stretching time uniformly."""

    max_speed_mps: float
    max_acceleration_mps2: float
    thrust_fraction: float        # of the vehicle's maximum collective thrust
    rotor_speed_fraction: float   # of the vehicle's maximum rotor speed
    samples_per_segment: int
    scale_tolerance: float        # relative resolution of the time scale's bisection
    max_time_scale: float

    def covering(self, start_derivatives) -> 'FeasibilityLimits':
        """These limits, raised to the speed and acceleration of a given start state (a replan
        from a state above them cannot be stretched below it: it is flown down from there)."""
        if start_derivatives is None:
            return self
        speed = float(np.linalg.norm(start_derivatives[0, :3]))
        acceleration = float(np.linalg.norm(start_derivatives[1, :3]))
        margin = 1.0 + self.scale_tolerance
        return dataclasses.replace(
            self, max_speed_mps=max(self.max_speed_mps, speed * margin),
            max_acceleration_mps2=max(self.max_acceleration_mps2, acceleration * margin))


@dataclasses.dataclass(frozen=True)
class RepairSettings:
    """Collision check against the inflated map and midpoint insertion (Richter et al.)."""

    sample_spacing_fraction: float  # sample spacing along the path, in voxel edges
    max_rounds: int


@dataclasses.dataclass(frozen=True)
class TrajectoryConfig:
    """Options of the trajectory build (quad_trajectory.builder.build_trajectory), the node and
    the CLI. SI units."""

    total_time_s: float = documented(
        0.0, '[s] trajectory duration before feasibility scaling; 0: from max_speed_mps and '
        'max_acceleration_mps2 (a trapezoidal speed profile over the path length). The node '
        'applies it to the first trajectory only (from rest, no trajectory in force); replans '
        'take theirs from the limits')
    max_speed_mps: float = documented(
        1.5, '[m/s] speed limit: sets the duration when total_time_s is 0 and is enforced by '
        'the feasibility scaling')
    max_acceleration_mps2: float = documented(
        3.0, '[m/s^2] acceleration limit, used like max_speed_mps')
    solver: str = documented(
        'direct', "min-snap solver: 'direct' (banded KKT solve, fast) or 'osqp' (the seed's QP)")
    free_end: bool = documented(
        False, 'true: velocity, acceleration and jerk at the last waypoint are free; '
        'false: the trajectory stops there')
    merge_distance_m: float = documented(
        0.005, '[m] a waypoint closer than this to the previous one is merged into it')
    optimize_durations: bool = documented(
        True, 'optimise the segment durations at fixed total time (seed section 3.3)')
    gradient: str = documented(
        ANALYTIC, "gradient of the cost in the segment durations: 'analytic' (exact, from the "
        "solver) or 'finite-difference' (the seed's, central differences)")
    min_segment_duration_s: float = documented(
        0.02, '[s] lower bound of a segment duration during the optimisation')
    step_tolerance_s: float = documented(
        1e-4, '[s] the optimisation stops when no segment duration changes by more than this')
    max_iterations: int = documented(100, 'iteration limit of the time optimisation')
    time_budget_s: float = documented(
        0.03, '[s] wall-time budget of the time optimisation (the result so far is kept)')
    initial_step_fraction: float = documented(
        0.1, '[-] the first trial step changes a segment duration by at most this fraction of the '
        'mean segment duration; later ones start from the Barzilai-Borwein step')
    sufficient_decrease: float = documented(1e-4, '[-] Armijo constant of the line search')
    backtracking_factor: float = documented(0.5, '[-] step shrink factor of the line search')
    max_backtracks: int = documented(30, 'line-search step reductions before giving up')
    finite_difference_step: float = documented(
        1e-5, '[-] finite-difference step relative to the shortest segment duration')
    check_feasibility: bool = documented(
        True, 'stretch time uniformly until the speed, acceleration, thrust and rotor speed '
        'limits hold')
    thrust_fraction: float = documented(
        0.8, '[-] share of the maximum collective thrust the feed-forward may use (the rest is '
        'left to the feedback)')
    rotor_speed_fraction: float = documented(
        0.9, '[-] share of the maximum rotor speed the feed-forward may use')
    feasibility_samples_per_segment: int = documented(
        64, 'samples per segment for the limit checks')
    scale_tolerance: float = documented(
        1e-3, '[-] relative resolution of the time-scale bisection (thrust, rotor limits)')
    max_time_scale: float = documented(
        100.0, '[-] largest uniform time stretch tried before declaring the path infeasible')
    collision_sample_fraction: float = documented(
        DEFAULT_SPACING_FRACTION,
        '[voxels] spacing of the collision samples along the path, in voxel edges')
    max_repair_rounds: int = documented(
        8, 'collision repair rounds (midpoint insertions) before giving up')
    vehicle: str = vehicle_field()
    collision_check: bool = documented(
        True, "node: check and repair every trajectory against the planner's occupancy map "
        '(/occupancy_map); a path that comes before the map fails')
    start_delay_s: float = documented(
        0.5, '[s] node: the trajectory starts this long after it is published (node clock), so '
        'that the controller holds it before t = 0')
    path_sample_step_s: float = documented(
        0.05, '[s] node: time step of the dense /trajectory_path samples')
    recovery_wait_s: float = documented(
        1.0, '[s] node: wall time a path waits at start-up for the controller\'s latched '
        '/control/status, which says which switch times it has seen: a node restarted '
        'mid-flight then answers the latched /planned_path only if its predecessor had not; '
        'a path waits no longer than this without a controller')
    map_wait_s: float = documented(
        10.0, '[s] node: wall time a path that came before the planner\'s latched '
        '/occupancy_map waits for it before it fails with ERROR_NO_MAP: the planner publishes '
        'its map before its first path, but a node restarted mid-flight may get the latched '
        'path first (under load, seconds first)')
    vehicles: tuple[str, ...] = documented(
        (), "node: the swarm's vehicles (the world's, which quad-fly sets), each served on its "
        "own namespace's topics (/cf1/planned_path in, /cf1/trajectory out, ...) with the one "
        'map; empty: one vehicle on the global topics (/planned_path, /trajectory)')
    deconfliction: bool = documented(
        True, "node, a swarm only: plan the vehicles' trajectories deconflicted "
        '(quad_deconfliction: the first paths together, every later one against the others\' '
        'trajectories in force); false: each vehicle on its own, blind to the others')
    separation_radius_xy: float = documented(
        SeparationModel().radius_xy, "[m] node, a swarm only: the downwash ellipsoid's radius "
        "along map x and y that the deconfliction keeps (the world's `separation`, which "
        'quad-fly sets)')
    separation_radius_z: float = documented(
        SeparationModel().radius_z, "[m] node, a swarm only: the downwash ellipsoid's radius "
        'along map z, likewise')

    def __post_init__(self):
        for name in self.vehicles:
            require(is_vehicle_name(name), f'vehicles: {name!r} is not a vehicle name (a ROS '
                    "namespace token, not 'all')")
        twice = sorted({name for name in self.vehicles if self.vehicles.count(name) > 1})
        require(not twice, f'vehicles: {", ".join(twice)} named more than once')
        require_non_negative(self, 'total_time_s', 'merge_distance_m', 'start_delay_s',
                             'recovery_wait_s', 'map_wait_s')
        require_positive(self, 'max_speed_mps', 'max_acceleration_mps2', 'min_segment_duration_s',
                         'step_tolerance_s', 'time_budget_s', 'initial_step_fraction',
                         'finite_difference_step', 'scale_tolerance', 'max_time_scale',
                         'collision_sample_fraction', 'path_sample_step_s',
                         'separation_radius_xy', 'separation_radius_z')
        require_choice(self, 'solver', METHODS)
        require_choice(self, 'gradient', GRADIENTS)
        for name in ('sufficient_decrease', 'backtracking_factor'):
            value = getattr(self, name)
            require(0.0 < value < 1.0, f'{name} must be in (0, 1), got {value!r}')
        for name in ('thrust_fraction', 'rotor_speed_fraction'):
            value = getattr(self, name)
            require(0.0 < value <= 1.0, f'{name} must be in (0, 1], got {value!r}')
        for name in ('max_iterations', 'max_backtracks', 'max_repair_rounds'):
            require(getattr(self, name) >= 0, f'{name} must be >= 0, got {getattr(self, name)}')
        require(self.feasibility_samples_per_segment >= 2,
                'feasibility_samples_per_segment must be >= 2')
        require(self.max_time_scale >= 1.0, 'max_time_scale must be >= 1')

    def separation(self) -> SeparationModel:
        return SeparationModel(self.separation_radius_xy, self.separation_radius_z)

    def time_optimization(self) -> TimeOptimizationSettings:
        return TimeOptimizationSettings(
            gradient=self.gradient, min_segment_duration_s=self.min_segment_duration_s,
            step_tolerance_s=self.step_tolerance_s, max_iterations=self.max_iterations,
            time_budget_s=self.time_budget_s, initial_step_fraction=self.initial_step_fraction,
            sufficient_decrease=self.sufficient_decrease,
            backtracking_factor=self.backtracking_factor, max_backtracks=self.max_backtracks,
            finite_difference_step=self.finite_difference_step)

    def feasibility_limits(self) -> FeasibilityLimits:
        return FeasibilityLimits(
            max_speed_mps=self.max_speed_mps, max_acceleration_mps2=self.max_acceleration_mps2,
            thrust_fraction=self.thrust_fraction, rotor_speed_fraction=self.rotor_speed_fraction,
            samples_per_segment=self.feasibility_samples_per_segment,
            scale_tolerance=self.scale_tolerance, max_time_scale=self.max_time_scale)

    def repair_settings(self) -> RepairSettings:
        return RepairSettings(sample_spacing_fraction=self.collision_sample_fraction,
                              max_rounds=self.max_repair_rounds)
