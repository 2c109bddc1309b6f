"""quad_trajectory node: the planner's waypoints in, a minimum-snap trajectory out.

Subscribes /planned_path (nav_msgs/Path, latched). Its stamp is the switch time t_s: the
trajectory starts from the reference of the trajectories in force at t_s (position, velocity,
acceleration and jerk, so the controller's reference stays smooth), and /trajectory is stamped
t_s (an unstamped path starts start_delay_s from now, at rest). A path with no pose asks for a
stop along the trajectory in force (the planner found no path left); one whose poses all lie
within merge_distance_m of each other is a point to hold. A trajectory not ready by t_s is not
published: FAILED with ERROR_LATE, and the one in force goes on. Publishes, all latched:
/trajectory (quad_msgs/PolynomialTrajectory), /trajectory_path (dense nav_msgs/Path for RViz)
and /trajectory/status (IDLE, BUILDING, then SUCCEEDED with the figures or FAILED with the error
code and the switch time it was for).

The collision check uses the planner's map (/occupancy_map, latched, which carries the world's
blocks) with the /world_updates applied here in stamp order; resolution and margin have one
home, the planner. The vehicle limits are those of the `vehicle` parameter; when
/vehicle_description (the simulator's vehicle) differs, every build fails with
ERROR_VEHICLE_MISMATCH naming the fields. The trajectories in force are those published here,
less those /control/status reports dropped.

A swarm (the `vehicles` parameter: the world's, which quad-fly sets) is served by one node with
one map and one vehicle model: each vehicle's paths come on its own namespace (/cf1/planned_path)
and its trajectories, paths and statuses go out there (/cf1/trajectory, ...), built from its own
trajectories in force, and checked against its own /cf1/vehicle_description. With no vehicle
named, the one vehicle has the global topics.

A swarm's trajectories are deconflicted (the `deconfliction` parameter, on by default;
quad_trajectory.swarm_plans over quad_deconfliction): the path's first pose is the start and its
last the goal. The first paths wait until every vehicle has one, then are planned together from
rest and all start start_delay_s after the plan is ready; a later path replans its vehicle from
its switch time against the others' trajectories in force (which may replan those of lower
priority from the same switch), on the map as the world updates left it. A vehicle left without
a plan holds (its status says so, naming whom its hold conflicts with) and is tried again after
every replan that changed another vehicle. A stop (an empty path) brakes as for one vehicle.
"""
import dataclasses
import functools
import time
import traceback

import numpy as np
from nav_msgs.msg import Path
from quad_msgs.msg import ControlStatus
from quad_msgs.msg import OccupancyMap as OccupancyMapMsg
from quad_msgs.msg import PolynomialTrajectory, TrajectoryStatus, WorldUpdate
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import String

from quad_common import names
from quad_common.flown import FlownSchedule
from quad_common.node_main import run_node
from quad_common.occupancy_maps import (OccupancyMapMessageError, occupancy_map_from_msg,
                                        world_from_msg)
from quad_common.parameters import declare_parameters
from quad_common.qos import LATCHED, STREAM
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import trajectory_to_msg
from quad_common.vehicle_description import VehicleCheck
from quad_common.world_updates import world_update_from_msg
from quad_config.fields import ConfigError
from quad_deconfliction.motion import Motion
from quad_deconfliction.planning import PLANNED
from quad_model.flat_outputs import FlatOutputs
from quad_model.vehicle import load_vehicle
from quad_trajectory import conversions
from quad_trajectory.builder import build_trajectory, warm_up
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.conversions import Kind, path_kind
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.stopping import build_hold, build_stop
from quad_trajectory.swarm_plans import SwarmPlans, hold_kind_moving, outcomes, swarm_note
from quad_trajectory.waypoints import start_disagreement
from quad_world.updates import LiveWorld, WorldUpdateError

# Switch times the controller named that are kept to recognise an answered path (a restart finds
# the one latched path; the rest guards against a status that lags a little).
ANSWERED_KEPT = 16


class VehicleTrajectories:
    """One vehicle's paths in and trajectories out: its topics (the global ones for the vehicle
    None of a one-vehicle world) and its trajectories in force. The map, the vehicle model and
    its check are the node's, shared."""

    def __init__(self, node: 'TrajectoryNode', vehicle):
        self.node, self.vehicle, self.config = node, vehicle, node.config
        self.flown = FlownSchedule()  # what this node published, as the controller flies it
        topic = functools.partial(names.vehicle_topic, vehicle)
        # The simulator publishes each vehicle's description on its namespace (a one-vehicle
        # world's on /vehicle_description): each is checked against the node's vehicle.
        self.vehicle_check = VehicleCheck(node.vehicle)
        node.create_subscription(String, topic(names.VEHICLE_DESCRIPTION), self._on_vehicle,
                                 LATCHED)
        self._trajectory_publisher = node.create_publisher(
            PolynomialTrajectory, topic(names.TRAJECTORY), LATCHED)
        self._path_publisher = node.create_publisher(Path, topic(names.TRAJECTORY_PATH),
                                                     LATCHED)
        self.status_publisher = node.create_publisher(TrajectoryStatus,
                                                      topic(names.TRAJECTORY_STATUS), LATCHED)
        node.create_subscription(ControlStatus, topic(names.CONTROL_STATUS),
                                 self._on_control_status, LATCHED)
        # A node restarted mid-flight gets the planner's latched /planned_path, which its
        # predecessor may have answered already: paths wait (recovery_wait_s at most) for the
        # controller's latched status, which names the switch times it has seen. The latched
        # path may also come before the latched map: it waits for that too (map_wait_s at most).
        self._answered: list = []   # switch times [ns] the controller named, newest last
        self.controller_heard = False
        self.recovering = True
        self.held_path = None       # the newest path that came while one could not be built
        self._held_since = None     # time.monotonic() [s] the first held path came
        node.create_subscription(Path, topic(names.PLANNED_PATH), self._on_path, LATCHED)

    def _now(self):
        return self.node.get_clock().now().to_msg()

    def _now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def _who(self) -> str:
        """'cf1: ' before a log line of a swarm's vehicle, nothing for the one vehicle."""
        return '' if self.vehicle is None else f'{self.vehicle}: '

    def _on_vehicle(self, msg: String) -> None:
        problem = self.vehicle_check.update(msg.data)
        if problem:
            self.fail(TrajectoryErrorCode.VEHICLE_MISMATCH, problem, 0)

    def _on_control_status(self, msg: ControlStatus) -> None:
        for stamp in (msg.accepted_stamp, msg.trajectory_stamp, msg.last_dropped_stamp):
            stamp_ns = stamp_to_nanoseconds(stamp)
            if stamp_ns and stamp_ns not in self._answered:
                self._answered = self._answered[-(ANSWERED_KEPT - 1):] + [stamp_ns]
        if not self.controller_heard:
            self.controller_heard = True
            self.node.end_recovery()
        dropped = self.flown.follow(msg)
        if dropped is not None:
            self.fail(TrajectoryErrorCode.LATE, f'the controller dropped the trajectory of '
                      f'switch time {dropped * 1e-9:.3f} s: {msg.message}', 0, dropped)

    # -- paths ----------------------------------------------------------------------------------

    def end_recovery(self) -> None:
        """Paths are answered from now on: the one kept while recovering first."""
        self.recovering = False
        self.release_held_path()

    def _holding(self) -> bool:
        """Whether a path must wait: for the controller's status at start-up (recovery_wait_s at
        most), for the planner's map (map_wait_s at most; then it fails with ERROR_NO_MAP)."""
        if self.recovering:
            return True
        return (self.config.collision_check and self.node.occupancy_map is None
                and self._held_since is not None
                and time.monotonic() < self._held_since + self.config.map_wait_s)

    def release_held_path(self) -> None:
        """Answer the path held, once nothing holds it any more."""
        if self.held_path is None or self._holding():
            return
        held, self.held_path, self._held_since = self.held_path, None, None
        self._build_path(held)

    def _on_path(self, msg: Path) -> None:
        if self._held_since is None:
            self._held_since = time.monotonic()
        self.held_path = msg  # the newest: /planned_path keeps one
        self.release_held_path()

    def _build_path(self, msg: Path) -> None:
        count = len(msg.poses)
        switch_ns = stamp_to_nanoseconds(msg.header.stamp)
        if switch_ns in self._answered:
            # The latched path a predecessor of this node answered: its trajectory is in force
            # (or was dropped) already; building it again would send it twice.
            self.node.get_logger().info(
                f'{self._who()}the path of switch time {switch_ns * 1e-9:.3f} s was answered '
                'before this node started: not built again')
            return
        if switch_ns == 0:  # not a plan for a switch time: start after the delay, at rest
            switch_ns = self._now_ns() + round(self.config.start_delay_s * 1e9)
        kind = Kind.PLAN
        self.status_publisher.publish(conversions.building_status(count, self._now(),
                                                                  switch_ns, kind))
        try:
            self.node.check_inputs(self.vehicle_check)
            waypoints = conversions.waypoints_from_path(msg)
            kind = path_kind(waypoints, self.config.merge_distance_m)
            # A swarm's goal (a path, or a point to hold) is deconflicted; a stop brakes along
            # the trajectory in force, as for one vehicle.
            if self.node.swarm is not None and kind is not Kind.STOP:
                self.node.deconflict(self, waypoints, switch_ns)
                return
            result, note = self._build(kind, waypoints, switch_ns * 1e-9)
        except TrajectoryError as error:
            self.fail(error.code, error.message, count, switch_ns, kind)
            return
        except Exception as error:  # the node must survive any path, and say why
            self.node.get_logger().error(traceback.format_exc())
            self.fail(TrajectoryErrorCode.INTERNAL, f'internal error: {error!r}', count,
                      switch_ns, kind)
            return
        late_ns = self._now_ns() - switch_ns
        if late_ns >= 0 and self._moving_at(switch_ns * 1e-9):
            self.fail(TrajectoryErrorCode.LATE, f'ready {late_ns * 1e-9:.3f} s after its switch '
                      f'time (built in {1e3 * result.solve_time_s:.1f} ms): the trajectory in '
                      'force goes on', count, switch_ns, kind)
            return
        self._publish(result, switch_ns, kind, note)

    def moving_at(self, t: float) -> bool:
        return self._moving_at(t)

    def publish_deconflicted(self, outcome, switch_ns: int, note: str) -> None:
        """A swarm's deconflicted (or held) motion from the switch on: each of its pieces on
        /trajectory, and a SUCCEEDED status; a hold's (KIND_HOLD, or KIND_STOP when it brakes)
        says that it holds and names the vehicles its hold conflicts with."""
        kind = (Kind.PLAN if not outcome.held else
                Kind.STOP if hold_kind_moving(outcome.pieces) else Kind.HOLD)
        for index, (start, trajectory) in enumerate(outcome.pieces):
            stamp_ns = switch_ns if index == 0 else round(start * 1e9)
            stamp = nanoseconds_to_stamp(stamp_ns)
            self._trajectory_publisher.publish(trajectory_to_msg(trajectory, stamp))
            self.flown.schedule.add(trajectory, stamp_ns * 1e-9, stamp_ns)
            self._path_publisher.publish(conversions.path_from_trajectory(
                trajectory, stamp, self.config.path_sample_step_s))
        self.flown.forget_before(self._now_ns() * 1e-9)
        if outcome.held:
            note = (f'held: no deconflicted plan to its goal, it holds where it is (tried again '
                    f'whenever another vehicle\'s trajectory changes); its hold conflicts with '
                    f'{", ".join(outcome.conflicts_with) or "no vehicle"}; {note}')
        latest = outcome.pieces[-1][1] if outcome.pieces else None
        self.status_publisher.publish(conversions.deconflicted_status(
            latest, self._now(), switch_ns, kind, note))
        line = (f'{self._who()}{kind.name.lower()} from {switch_ns * 1e-9:.3f} s, arriving at '
                f'{outcome.arrival_time:.3f} s; {note}')
        # rclpy fixes a logging call site's severity at its first call: one site per severity.
        if outcome.held:
            self.node.get_logger().warning(line)
        else:
            self.node.get_logger().info(line)

    def _moving_at(self, t: float) -> bool:
        """Whether a trajectory is flown (not yet ended) at time t [s]: a plan late for a switch
        then is dropped; at rest the controller starts it on arrival."""
        entry = self.flown.schedule.in_force(t)
        return entry is not None and t < entry.end_time

    def _build(self, kind: Kind, waypoints: np.ndarray, switch_time: float):
        """(TrajectoryResult, a note for the status) of one path, from the reference in force."""
        node = self.node
        entry = self.flown.schedule.in_force(switch_time)
        start = None if entry is None else entry.reference_at(switch_time)
        grid = node.occupancy_map if self.config.collision_check else None
        if kind is Kind.STOP:
            if entry is None:
                raise TrajectoryError(TrajectoryErrorCode.INVALID_PATH,
                                      'a stop (a path with no pose) with no trajectory in force')
            result, plan = build_stop(entry, switch_time, self.config, grid, node.vehicle,
                                      node.escape_radius(start.position, None))
            note = (f'stopping after {plan.distance_m:.2f} m'
                    + ('' if plan.distance_m >= plan.braking_distance_m else
                       f', short of an obstacle (open-space braking: '
                       f'{plan.braking_distance_m:.2f} m)'))
            return result, note
        if kind is Kind.HOLD:
            return build_hold(start if start is not None else FlatOutputs.hover(waypoints[-1]),
                              waypoints[-1], self.config, grid, node.vehicle), ''
        config, derivatives = self.config, {}
        moved = ''
        if start is not None:
            moved = start_disagreement(waypoints[0], start.position,
                                       self.config.merge_distance_m)
            waypoints[0] = start.position
            derivatives = dict(start_velocity=start.velocity,
                               start_acceleration=start.acceleration, start_jerk=start.jerk)
            # total_time_s is the first flight's, from the start at rest: a replan takes its
            # duration from the limits.
            config = dataclasses.replace(config, total_time_s=0.0)
        escape = node.escape_radius(waypoints[0], waypoints[1])
        if moved:
            node.get_logger().warning(f'{self._who()}{moved}')
        try:
            result = build_trajectory(waypoints, config, grid, node.vehicle,
                                      escape_radius=escape, **derivatives)
        except TrajectoryError as error:
            # A start moved far is the planner's and this node's schedules disagreeing: a
            # segment the planner found free may then cross anything; say so in the failure.
            raise TrajectoryError(error.code, f'{moved}: {error.message}' if moved
                                  else error.message) from None
        return result, ('leaving the margin from a start inside it' if escape else '')

    def _publish(self, result, switch_ns: int, kind: Kind, note: str) -> None:
        stamp = nanoseconds_to_stamp(switch_ns)
        self._trajectory_publisher.publish(trajectory_to_msg(result.trajectory, stamp))
        self.flown.schedule.add(result.trajectory, switch_ns * 1e-9, switch_ns)
        self.flown.forget_before(self._now_ns() * 1e-9)
        self._path_publisher.publish(conversions.path_from_trajectory(
            result.trajectory, stamp, self.config.path_sample_step_s))
        self.status_publisher.publish(conversions.status_from_result(
            result, self._now(), switch_ns, kind, note=note))
        self.node.get_logger().info(
            f'{self._who()}{kind.name.lower()}: {result.num_waypoints} waypoints, '
            f'{result.total_time_s:.2f} s from {switch_ns * 1e-9:.3f} s, cost '
            f'{result.cost_mean:.4g}, {result.iterations} iterations, time scale '
            f'{result.time_scale:.3f} ({result.binding_limit or "no limit"} binding), '
            f'{result.repair_rounds} repair rounds, {1e3 * result.solve_time_s:.1f} ms'
            + (f'; {note}' if note else ''))

    def fail(self, code, message: str, num_waypoints: int, switch_ns: int = 0,
             kind: Kind = Kind.PLAN) -> None:
        self.node.get_logger().warning(
            f'{self._who()}trajectory failed ({TrajectoryErrorCode(code).name}): {message}')
        self.status_publisher.publish(conversions.status_from_error(
            code, message, num_waypoints, self._now(), switch_ns, kind))


class TrajectoryNode(Node):
    """The trajectory server; raises ConfigError/ParameterError for unusable parameters."""

    def __init__(self, **node_kwargs):
        super().__init__(names.TRAJECTORY_NODE, **node_kwargs)
        self.config = declare_parameters(self, TrajectoryConfig)
        self.vehicle = load_vehicle(self.config.vehicle)
        self.occupancy_map = None
        self.live = None            # LiveWorld of the map's blocks, to apply updates to
        self.map_version = 0        # world updates the map holds
        self._map_stamp_ns = 0      # [ns] when the planner made the map: older updates are in it
        warm_up_s = warm_up(self.config, with_collision_check=self.config.collision_check)
        # A swarm's trajectories deconflicted (quad_deconfliction), once the map has come.
        self.swarm = (SwarmPlans(self.config.vehicles, self.config, self.config.separation())
                      if self.config.vehicles and self.config.deconfliction else None)
        self._swarm_map_version = 0  # the map version the deconfliction last planned on
        self._held: dict = {}  # a swarm's held vehicle -> (3,) [m] the goal it could not fly
        if self.swarm is not None and not self.config.collision_check:
            raise ConfigError('deconfliction plans on the planner\'s /occupancy_map: it needs '
                              'collision_check true (or deconfliction false)')
        if self.config.collision_check:
            self.create_subscription(OccupancyMapMsg, names.OCCUPANCY_MAP, self._on_map, LATCHED)
            self.create_subscription(WorldUpdate, names.WORLD_UPDATES, self._on_world_update,
                                     STREAM)
        # vehicle name (None: the one vehicle of a world without a swarm) -> its trajectories
        self.vehicles = {name: VehicleTrajectories(self, name)
                         for name in (self.config.vehicles or (None,))}
        self._recovery_ends = time.monotonic() + self.config.recovery_wait_s
        self.create_timer(0.1, self._release_paths, clock=Clock(clock_type=ClockType.STEADY_TIME))
        if not self.config.collision_check:
            self._publish_idle()
        # else IDLE once the map has come: a status says the node can build (quad-fly waits
        # for one; a path before the map would be refused, ERROR_NO_MAP)
        check = (f'collision check on {names.OCCUPANCY_MAP}' if self.config.collision_check
                 else 'no collision check')
        served = (f', {len(self.vehicles)} vehicles ({", ".join(self.config.vehicles)})'
                  if self.config.vehicles else '')
        self.get_logger().info(f'ready ({self.vehicle.name}, {check}{served}; warm-up '
                               f'{1e3 * warm_up_s:.1f} ms)')

    @property
    def _only(self) -> VehicleTrajectories:
        """The vehicle of a one-vehicle world (its trajectories are the node's)."""
        if len(self.vehicles) != 1:
            raise AttributeError('a swarm has no single vehicle: see TrajectoryNode.vehicles')
        return next(iter(self.vehicles.values()))

    @property
    def flown(self) -> FlownSchedule:
        return self._only.flown

    @property
    def vehicle_check(self) -> VehicleCheck:
        return self._only.vehicle_check

    @property
    def _controller_heard(self) -> bool:
        return self._only.controller_heard

    def _now(self):
        return self.get_clock().now().to_msg()

    def _publish_idle(self) -> None:
        for vehicle in self.vehicles.values():
            vehicle.status_publisher.publish(conversions.idle_status(self._now()))

    # -- inputs other than paths ----------------------------------------------------------------

    def _on_map(self, msg: OccupancyMapMsg) -> None:
        if self.occupancy_map is not None and msg.version <= self.map_version:
            return  # the planner's copy of what the updates applied here already made
        try:
            grid, world = occupancy_map_from_msg(msg), world_from_msg(msg)
        except OccupancyMapMessageError as error:
            self.get_logger().warning(f'ignored an unusable {names.OCCUPANCY_MAP}: {error}')
            return
        first = self.occupancy_map is None
        self.occupancy_map, self.live, self.map_version = grid, LiveWorld(world), msg.version
        if self.swarm is not None:
            self.swarm.on_map(grid)  # the lattice is built for the first map (before IDLE)
        if first:
            self._publish_idle()
            for vehicle in self.vehicles.values():
                vehicle.release_held_path()
        self._map_stamp_ns = stamp_to_nanoseconds(msg.header.stamp)
        self.get_logger().info(f'occupancy map from {msg.source or "the planner"} (version '
                               f'{msg.version}): {"x".join(map(str, grid.shape))} at '
                               f'{grid.resolution:g} m, margin {grid.margin:g} m')

    def _on_world_update(self, msg: WorldUpdate) -> None:
        if self.live is None:
            return  # the map still to come carries the updates
        try:
            update = world_update_from_msg(msg)
            if update.stamp_ns <= self._map_stamp_ns:
                return  # made before the planner's map, which holds it already
            world, changed = self.live.apply(update)
        except WorldUpdateError as error:
            self.get_logger().warning(f'world update refused: {error}')
            return
        self.occupancy_map = self.occupancy_map.updated(world, changed)
        self.map_version += 1
        if self.swarm is not None:
            self.swarm.on_map(self.occupancy_map)

    # -- what every build needs -----------------------------------------------------------------

    def check_inputs(self, vehicle_check: VehicleCheck) -> None:
        """TrajectoryError for what stops every build of a vehicle: its description differs
        from the node's vehicle (`vehicle_check`), no map yet."""
        if vehicle_check.problem:
            raise TrajectoryError(TrajectoryErrorCode.VEHICLE_MISMATCH, vehicle_check.problem)
        if self.config.collision_check and self.occupancy_map is None:
            raise TrajectoryError(TrajectoryErrorCode.NO_MAP,
                                  f'no {names.OCCUPANCY_MAP} from the planner yet: the '
                                  'trajectory cannot be checked for collisions')

    # -- a swarm's deconfliction ----------------------------------------------------------------

    def deconflict(self, vehicle: VehicleTrajectories, waypoints: np.ndarray,
                   switch_ns: int) -> None:
        """A swarm's path: gathered until every vehicle's first path has come (then all are
        planned together), or replanned against the others' trajectories in force."""
        swarm = self.swarm
        if not swarm.started:
            if swarm.gather(vehicle.vehicle, waypoints[0], waypoints[-1]):
                self._plan_swarm()
            else:
                self.get_logger().info(f'{vehicle.vehicle}: first path kept until every '
                                       f'vehicle has one ({len(swarm.first)} of '
                                       f'{len(swarm.names)})')
            return
        self._replan_swarm(vehicle, waypoints[-1], switch_ns)

    def _plan_swarm(self) -> None:
        """Every vehicle's first plan, together from rest; started start_delay_s after it is
        ready (the vehicles wait at their starts: a plan late for a switch time would start on
        arrival at each controller, out of step with the others)."""
        try:
            plan = self.swarm.plan_first()
        except ValueError as error:
            for name in self.swarm.names:
                self.vehicles[name].fail(TrajectoryErrorCode.INVALID_PATH,
                                         f'the swarm cannot be planned: {error}', 0)
            self.swarm.first.clear()
            return
        start_ns = self.get_clock().now().nanoseconds + round(self.config.start_delay_s * 1e9)
        changed = self.swarm.start_at(plan, start_ns * 1e-9)
        self._swarm_map_version = self.map_version
        note = swarm_note(plan, start_ns * 1e-9)
        goals = {name: goal for name, (_, goal) in self.swarm.gathered.items()}
        self._publish_swarm(changed, goals, start_ns, note)
        self.get_logger().info(f'swarm planned from rest: {note}')

    def _publish_swarm(self, changed: dict, goals: dict, switch_ns: int, note: str) -> None:
        """Publish what a plan changed; remember who holds (and with which goal)."""
        for name, outcome in changed.items():
            if outcome.held:
                self._held[name] = goals[name]
            else:
                self._held.pop(name, None)
            self.vehicles[name].publish_deconflicted(outcome, switch_ns, note)

    def _motions(self) -> dict:
        """{name: Motion} every vehicle's trajectories in force (its flown schedule)."""
        return {name: Motion.from_schedule(v.flown.schedule)
                for name, v in self.vehicles.items() if v.flown.schedule.latest is not None}

    def _retry_held(self) -> None:
        """Another vehicle's trajectory changed: each held vehicle is tried again to its goal,
        from start_delay_s ahead (a hold is flown slowly, and its switch is this node's)."""
        for name, goal in list(self._held.items()):
            switch_ns = self.get_clock().now().nanoseconds + round(self.config.start_delay_s
                                                                   * 1e9)
            motions = self._motions()
            if name not in motions:
                continue
            try:
                plan = self.swarm.replan(motions, name, goal, switch_ns * 1e-9, False,
                                         self._wanted(name))
            except ValueError:
                continue
            if plan.vehicles[name].status != PLANNED:
                continue  # its hold in force goes on
            changed = outcomes(plan, switch_ns * 1e-9)
            if self._late(changed, switch_ns):
                continue  # tried again at the next change
            goals = self._goals(motions, name, goal)
            self._publish_swarm(changed, goals, switch_ns, 'tried again: ' + swarm_note(plan))

    def _late(self, changed: dict, switch_ns: int) -> bool:
        """Whether a plan is ready too late for its switch: a vehicle it changes is flying
        then (at rest, a late trajectory would start on arrival, out of step)."""
        return (self.get_clock().now().nanoseconds >= switch_ns
                and any(self.vehicles[name].moving_at(switch_ns * 1e-9) for name in changed))

    def _wanted(self, name: str) -> dict:
        """The goals the held vehicles other than `name` still want."""
        return {n: goal for n, goal in self._held.items() if n != name}

    @staticmethod
    def _goals(motions: dict, name: str, goal) -> dict:
        """The goals of a replan: `name`'s new one, the others' ends in force."""
        return {n: m.end_point for n, m in motions.items()} | {name: np.asarray(goal, float)}

    def _replan_swarm(self, vehicle: VehicleTrajectories, goal, switch_ns: int) -> None:
        """One vehicle's new goal, or a changed map under it, from its switch time against the
        others in force; nothing changes unless the whole outcome is in time."""
        motions = self._motions()
        if vehicle.vehicle not in motions:
            vehicle.fail(TrajectoryErrorCode.INVALID_PATH, 'no trajectory in force to replan '
                         'from (the swarm\'s first plan gave it none)', 0, switch_ns)
            return
        switch_s = switch_ns * 1e-9
        changed_map = self._swarm_map_version != self.map_version
        try:
            plan = self.swarm.replan(motions, vehicle.vehicle, goal, switch_s, changed_map,
                                     self._wanted(vehicle.vehicle))
        except ValueError as error:
            vehicle.fail(TrajectoryErrorCode.INVALID_PATH, f'cannot be replanned: {error}', 0,
                         switch_ns)
            return
        self._swarm_map_version = self.map_version
        changed = outcomes(plan, switch_s)
        if self._late(changed, switch_ns):
            late_ns = self.get_clock().now().nanoseconds - switch_ns
            vehicle.fail(TrajectoryErrorCode.LATE, f'deconflicted {late_ns * 1e-9:.3f} s after '
                         f'its switch time (planned in {1e3 * plan.planning_time_s:.1f} ms): '
                         'the trajectories in force go on', 0, switch_ns)
            return
        goals = self._goals(motions, vehicle.vehicle, goal)
        goals.update({n: self._held[n] for n in changed if n != vehicle.vehicle
                      and n in self._held})  # a held one replanned keeps the goal it wants
        self._publish_swarm(changed, goals, switch_ns, swarm_note(plan))
        if any(not outcome.held for outcome in changed.values()):
            self._retry_held()

    def end_recovery(self) -> None:
        """Each vehicle's controller status came, or recovery_wait_s passed: answer the paths
        kept (a vehicle whose controller spoke answers at once)."""
        timed_out = time.monotonic() >= self._recovery_ends
        for vehicle in self.vehicles.values():
            if vehicle.recovering and (timed_out or vehicle.controller_heard):
                vehicle.end_recovery()

    def _release_paths(self) -> None:
        """Every 0.1 s: the recovery's end, and the paths held past their wait."""
        self.end_recovery()
        for vehicle in self.vehicles.values():
            vehicle.release_held_path()

    def escape_radius(self, start, next_point) -> float:
        """[m] how far a start inside the inflated margin may cross occupied voxels on its way
        out: to the next waypoint (the free voxel the planner searched from), and a voxel."""
        grid = self.occupancy_map
        if grid is None or not self.config.collision_check or not grid.is_occupied(start)[0]:
            return 0.0
        reach = grid.margin if next_point is None else float(np.linalg.norm(
            np.asarray(next_point) - np.asarray(start)))
        return reach + grid.resolution


def main(args=None) -> int:
    return run_node(TrajectoryNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
