"""The core engine: one quad-fly mission flown by the pure cores in one loop, without ROS.

The same mission (quad-fly's own options, checked by quad_bringup.mission.fly) and the same
parameters (config/<node>.yaml, the vehicle's gains, --params, the mission's overrides: the files
each node of the graph reads, in the same order) drive the planner (quad_planner.Planner), the
trajectory builder (quad_trajectory.build_trajectory) and the closed-loop harness (the SE3
controller and the simulator in lock-step, through quad_batch.harness); the report is quad-fly's
(quad_bringup.mission.report), so a batch's table reads both engines alike.

What the lock-step graph does, and this loop with it: the sim publishes the state at t, the
controller answers with the command for the reference at t (quad_control.reference's rules:
hover at the first position seen until the trajectory's start, then the trajectory, then its
end point), the sim holds it for one control period of physics sub-steps and publishes t + dt.

Where the graph differs by construction, and what this engine does instead:
- the switch time: the planner switches `latency_budget_s` ahead of now *at the measured sim
  rate*, a wall-clock figure, so the graph's start time, and its phase within the control
  period (which points of the trajectory the controller samples), vary from run to run: the
  graph's tracking figures move by micrometres. Here it is the goal time (quad-fly sends the
  goal SETTLE_BEFORE_GOAL_S after the start) plus the budget, on the control grid, or the
  `switch_time_s` given (a graph run's, to fly the same sequence);
- the time optimisation's wall-time budget (quad_trajectory's time_budget_s): under load it
  stops at another iterate, in the graph and here alike; a spec that wants the same trajectory
  in both engines sets a budget the optimisation never reaches (its step tolerance stops it);
- the plan's start: the graph plans from the /odom of the hovering vehicle when the goal comes,
  here from the start; the hover holds it to rounding.
What the harness cannot do is refused: odometry noise or latency (the harness feeds the
controller the true state), scripted world events, several goals, interactive options.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import time
import typing

import numpy as np

from quad_batch.harness import fly
from quad_bringup.mission.fly import mission_of, parse_arguments
from quad_bringup.mission.mission import (SETTLE_BEFORE_GOAL_S, Mission, parameter_files,
                                          write_parameters)
from quad_bringup.mission.report import (FlightRecord, FlownSpan, StreamSamples, build_report,
                                         write_report)
from quad_common import names
from quad_config.fields import from_mapping
from quad_config.files import read_ros_parameters
from quad_control.config import ControllerGains, ControllerNodeConfig
from quad_control.controller import SE3Controller
from quad_control.reference import ReferenceSchedule
from quad_model.vehicle import load_vehicle
from quad_planner.config import PlannerConfig
from quad_planner.errors import PlanningError
from quad_planner.live import switch_time_ns
from quad_planner.planner import Planner
from quad_sim.config import SECTIONS as SIM_SECTIONS
from quad_sim.config import build_loop
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.errors import TrajectoryError

EXIT_OK, EXIT_FAILED = 0, 1
MODE = 'core engine (pure cores in one loop, no ROS), lock-step'
# [s] sim time flown at a time after the trajectory's end while waiting for the vehicle to
# settle (each piece is one call of the harness).
SETTLE_CHUNK_S = 0.5


class CoreEngineError(ValueError):
    """The mission cannot be flown by the core engine (use the graph engine)."""


@dataclasses.dataclass(frozen=True)
class NodeConfigs:
    """Every node's configuration, read from the files that node reads in the graph."""

    planner: PlannerConfig
    trajectory: TrajectoryConfig
    gains: ControllerGains
    controller: ControllerNodeConfig
    sim: tuple
    """quad_sim.config.SECTIONS: (SimNodeConfig, WindConfig, OdometryNoiseConfig)"""


def _merged_parameters(mission: Mission, node: str, generated: pathlib.Path) -> dict:
    merged = {}
    for path in parameter_files(mission, node, generated):
        merged.update(read_ros_parameters(path, node))
    merged.pop('use_sim_time', None)
    return merged


def _sections(mapping: dict, classes, source: str) -> list:
    """Each dataclass from the keys it has; keys none has are given to the first (which names
    them in its error)."""
    rest, parts = dict(mapping), []
    for cls in classes:
        keys = {f.name for f in dataclasses.fields(cls)}
        parts.append({k: rest.pop(k) for k in list(rest) if k in keys})
    parts[0].update(rest)
    return [from_mapping(cls, part, source) for cls, part in zip(classes, parts)]


def node_configs(mission: Mission, generated: pathlib.Path) -> NodeConfigs:
    """The configurations of the four nodes (ConfigError for a bad parameter)."""
    def read(node, classes):
        return _sections(_merged_parameters(mission, node, generated), classes,
                         f'{node} parameters')
    planner, = read(names.PLANNER_NODE, (PlannerConfig,))
    trajectory, = read(names.TRAJECTORY_NODE, (TrajectoryConfig,))
    gains, controller = read(names.CONTROLLER_NODE, (ControllerGains, ControllerNodeConfig))
    sim = tuple(read(names.SIM_NODE, SIM_SECTIONS))
    return NodeConfigs(planner, trajectory, gains, controller, sim)


def core_mission(argv: typing.Sequence[str], out_dir) -> Mission:
    """The checked Mission of quad-fly options, refusing what the core engine cannot fly
    (CoreEngineError; quad_bringup's MissionError and UsageError for a bad mission)."""
    args = parse_arguments([*argv, '--in-process', '--out', str(out_dir)])
    mission = mission_of(args)
    refused = [(args.record, '--record (no topics to record)'),
               (args.realtime is not None, '--realtime (the loop is lock-step)'),
               (args.odom_noise is not None or args.odom_latency is not None,
                '--odom-noise/--odom-latency (the harness feeds the controller the true state)'),
               (bool(mission.events), 'a world with scripted events'),
               (len(mission.goals) != 1, 'a mission without exactly one goal')]
    for refuse, what in refused:
        if refuse:
            raise CoreEngineError(f'the core engine cannot fly {what}: use --engine graph')
    return mission


def _plan(mission: Mission, configs: NodeConfigs):
    """(PlanResult, TrajectoryResult) from the start, as the planner and the trajectory server
    make the first plan (planning and build errors raise)."""
    planner = Planner.from_config(configs.planner, world=mission.world)
    if planner.map.is_occupied(mission.start)[0]:
        raise CoreEngineError('the start lies inside the inflated margin: the graph engine '
                              'plans its escape')
    plan = planner.plan(mission.start, mission.goals[0])
    grid = planner.map if configs.trajectory.collision_check else None
    built = build_trajectory(plan.waypoints.copy(), configs.trajectory, grid,
                             load_vehicle(configs.trajectory.vehicle))
    return plan, built


@dataclasses.dataclass
class _Flight:
    """The concatenated samples of the harness's pieces of flight."""

    times: list = dataclasses.field(default_factory=list)
    positions: list = dataclasses.field(default_factory=list)
    crashed: bool = False

    def add(self, log) -> None:
        self.times.append(log.times)
        self.positions.append(log.positions)
        self.crashed = self.crashed or log.crashed

    def arrays(self):
        return np.concatenate(self.times), np.concatenate(self.positions)


def _settled_at(times, positions, goal, since_s: float, criteria) -> typing.Optional[float]:
    """[s] when the vehicle had been within the goal and speed tolerances for settle_time_s
    without a break, after `since_s` (None: not yet). Speeds by differences of positions."""
    speeds = np.zeros(len(times))
    if len(times) > 1:
        speeds[1:] = np.linalg.norm(np.diff(positions, axis=0), axis=1) / np.diff(times)
    near = ((np.linalg.norm(positions - goal, axis=1) <= criteria.goal_tolerance_m)
            & (speeds <= criteria.speed_tolerance_mps) & (times >= since_s))
    began = None
    for t, ok in zip(times, near):
        began = (began if began is not None else t) if ok else None
        if began is not None and t - began >= criteria.settle_time_s:
            return float(t)
    return None


def _status_dicts(plan, built) -> tuple:
    """The planner's and the trajectory server's status figures the report reads."""
    planner = {'path_length_m': plan.path_length_m, 'waypoints_length_m': plan.waypoints_length_m,
               'num_path_cells': plan.num_path_cells, 'num_waypoints': plan.num_waypoints,
               'expanded_nodes': plan.expanded_nodes, 'map_time_s': plan.map_time_s,
               'search_time_s': plan.search_time_s, 'pruning_time_s': plan.pruning_time_s}
    costs = [float(c) for c in built.costs[:3]]
    trajectory = {
        'segment_times_s': [float(v) for v in built.segment_durations],
        'cost_x': costs[0], 'cost_y': costs[1], 'cost_z': costs[2], 'cost_mean': built.cost_mean,
        'iterations': built.iterations, 'repair_rounds': built.repair_rounds,
        'time_scale': built.time_scale, 'binding_limit': built.binding_limit,
        'max_speed_mps': built.max_speed_mps, 'min_snap_time_s': built.min_snap_time_s,
        'time_optimization_time_s': built.time_optimization_time_s,
        'feasibility_time_s': built.feasibility_time_s, 'repair_time_s': built.repair_time_s}
    return planner, trajectory


def _fly_mission(mission, configs, trajectory, start_s: float, deadline: float):
    """(_Flight, reached at [s] or None, failure) of the closed loop from t = 0."""
    sim_config = configs.sim[0]
    loop = build_loop(*configs.sim)
    simulator, controller = loop.simulator, SE3Controller(
        load_vehicle(configs.controller.vehicle), configs.gains)
    schedule = ReferenceSchedule()
    body = simulator.rigid_body
    first_position, first_orientation = body[0:3], body[6:10]
    schedule.submit(trajectory, start_s)

    def reference(t):
        return schedule.reference_at(t, first_position, first_orientation)

    rate = sim_config.control_rate_hz
    criteria, flight = mission.criteria, _Flight()
    end_s = start_s + trajectory.duration
    flight.add(fly(simulator, controller, reference, end_s + criteria.settle_time_s, rate,
                   loop.wind))
    while True:
        if flight.crashed:
            return flight, None, f'crashed: {simulator.crash.message}'
        times, positions = flight.arrays()
        settled = _settled_at(times, positions, mission.goals[0], end_s, criteria)
        if settled is not None:
            return flight, settled, ''
        if times[-1] - end_s > criteria.settle_timeout_s:
            return flight, None, (f'did not settle within {criteria.settle_timeout_s:g} s of '
                                  'the trajectory\'s end')
        if time.monotonic() > deadline:
            return flight, None, 'wall-time limit reached'
        flight.add(fly(simulator, controller, reference, SETTLE_CHUNK_S, rate, loop.wind))


def _record(mission, flight, plan, built, switch_ns, start_s, settled, failure,
            wall_s) -> FlightRecord:
    times, positions = flight.arrays()
    stamps = np.round(times * 1e9).astype(np.int64)
    if settled is not None:
        keep = times <= settled + 1e-12
        stamps, positions, times = stamps[keep], positions[keep], times[keep]
    velocities = (np.gradient(positions, times, axis=0) if len(times) > 1
                  else np.zeros_like(positions))
    planner_status, trajectory_status = _status_dicts(plan, built)
    goal_ns = round(SETTLE_BEFORE_GOAL_S * 1e9)
    return FlightRecord(
        world=mission.world, world_file=str(mission.world_file), vehicle=mission.vehicle.name,
        start=mission.start, goal=mission.goals[0], mode=MODE,
        odom=StreamSamples(stamps, positions, velocities),
        flown=[FlownSpan(built.trajectory, start_s, math.inf, switch_ns)],
        environment=mission.environment, planner_status=planner_status,
        trajectory_status=trajectory_status, grid_path=plan.path, waypoints=plan.waypoints,
        first_goal_ns=goal_ns, end_ns=int(stamps[-1]), flight_wall_time_s=wall_s,
        reached_goal=settled is not None, crashed=flight.crashed, failure=failure)


def _failed_report(mission, failure: str) -> dict:
    record = FlightRecord(world=mission.world, world_file=str(mission.world_file),
                          vehicle=mission.vehicle.name, start=mission.start,
                          goal=mission.goals[0], mode=MODE, odom=StreamSamples.empty(),
                          environment=mission.environment, failure=failure)
    return build_report(record)


def fly_core(argv: typing.Sequence[str], out_dir, switch_time_s: typing.Optional[float] = None,
             start_time_s: typing.Optional[float] = None, timeout_s: float = math.inf) -> int:
    """Fly the quad-fly mission of `argv` with the core engine into `out_dir` (params.yaml and
    report.json as quad-fly writes them); the exit code quad-fly would give (0 reached, 1
    failed). `switch_time_s` / `start_time_s` [s]: the plan's switch time and the time its
    trajectory came into force (default: the goal time plus the planner's latency budget, both).
    """
    began = time.monotonic()
    mission = core_mission(argv, out_dir)
    generated = write_parameters(mission)
    configs = node_configs(mission, generated)
    if switch_time_s is None:
        switch_ns = switch_time_ns(round(SETTLE_BEFORE_GOAL_S * 1e9),
                                   configs.planner.latency_budget_s, 1.0)
    else:
        switch_ns = round(switch_time_s * 1e9)
    start_s = switch_ns * 1e-9 if start_time_s is None else float(start_time_s)
    try:
        plan, built = _plan(mission, configs)
    except (PlanningError, TrajectoryError) as error:
        write_report(_failed_report(mission, f'no trajectory: {error}'), mission.out_dir)
        return EXIT_FAILED
    flight, settled, failure = _fly_mission(mission, configs, built.trajectory, start_s,
                                            began + timeout_s)
    record = _record(mission, flight, plan, built, switch_ns, start_s, settled, failure,
                     time.monotonic() - began)
    write_report(build_report(record), mission.out_dir)
    return EXIT_OK if record.reached_goal else EXIT_FAILED
