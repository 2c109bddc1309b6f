"""quad_planner node: goals and world updates in; the waypoints to fly, from where the reference
will be when they take over, out.

Every goal on /goal_pose replaces the current one; it is planned from the reference at the
switch time t_s = now + latency_budget_s at the sim's rate (from the next /odom before any
trajectory), and /planned_path is stamped t_s. A bad goal gets a FAILED status and the flight
goes on. /world_updates are applied to the map in stamp order, and /world_markers and
/occupancy_map republished; when the trajectories in force touch the new map, the current goal is
replanned (trigger MAP), and when no path remains the node asks for a stop (an empty
/planned_path at t_s) and reports BLOCKED, trying again at every later update. A plan that the
trajectory server or the controller reports late is tried again with twice the budget, up to
max_attempts. The node follows /trajectory and /control/status to know the trajectories in force.
GetPlan on ~/plan answers an explicit start and goal without flying it. Parameters: PlannerConfig
(config/planner.yaml).

A swarm (a world file with `vehicles`) is served by one node on one map: each vehicle has its
own topics under its namespace (/cf1/goal_pose in; /cf1/planned_path, /cf1/planner/status out;
/cf1/trajectory, /cf1/odom, ... followed) and its own goal, plans and trajectories in force, so a
goal for one vehicle replans that vehicle alone, and a world update replans every vehicle whose
trajectories in force it blocks. With no vehicle named, the one vehicle has the global topics.
A deconflicted swarm's first trajectories start together, later than each vehicle's switch time:
one that ends at the goal requested answers the request all the same.
"""
import dataclasses
import functools
import time
import traceback

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from nav_msgs.srv import GetPlan
from quad_msgs.msg import ControlStatus
from quad_msgs.msg import OccupancyMap as OccupancyMapMsg
from quad_msgs.msg import PlannerStatus, PolynomialTrajectory, TrajectoryStatus, WorldUpdate
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from quad_common import names
from quad_common.flown import FlownSchedule
from quad_common.node_main import run_node
from quad_common.occupancy_maps import occupancy_map_to_msg
from quad_common.odometry import OdometryError, decode_odometry
from quad_common.parameters import declare_parameters
from quad_common.qos import LATCHED, STREAM
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import TrajectoryMessageError
from quad_common.world_updates import world_update_from_msg
from quad_config.fields import ConfigError
from quad_planner import conversions
from quad_planner.config import PlannerConfig
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.live import (LatencyBudget, LivePlanner, PlanRequest, SimRate, Trigger,
                               switch_time_ns)
from quad_planner.planner import Planner
from quad_world.occupancy import OccupancyMapError
from quad_world.updates import WorldUpdateError
from quad_world.world import WorldFileError

PLAN_SERVICE = '~/plan'
RATE_PERIOD_S = 0.1
"""[s] wall period of the samples of the sim's rate"""
REQUESTS_KEPT = 8
"""requests whose trajectory may still come, for the latency budget"""
ANSWER_GOAL_TOLERANCE_M = 1e-6
"""[m] a trajectory ends at the goal requested: min-snap's end constraint holds it to the banded
solve's rounding (about 1e-12 m at metre scale), and the path's poses are float64"""
# A goal that is no longer a request but the vehicle's task: kept while it is replanned.
GOAL_ERRORS = (PlanningErrorCode.INVALID_GOAL, PlanningErrorCode.GOAL_OUT_OF_BOUNDS,
               PlanningErrorCode.GOAL_OCCUPIED, PlanningErrorCode.UNREACHABLE)


class VehiclePlanner:
    """One vehicle's goals and plans on the node's map: its topics (the global ones for the
    vehicle None of a one-vehicle world), the goal being planned for and the trajectories in
    force. The map, the sim's rate and the latency budget are the node's, shared."""

    def __init__(self, node: 'PlannerNode', vehicle):
        self.node, self.vehicle = node, vehicle
        self.config, self.live = node.config, node.live
        self.flown = FlownSchedule()  # the trajectories in force, as the controller flies them
        self.goal = None             # (3,) [m] the goal being planned for
        self.flown_goal = None       # (3,) [m] the goal of the last plan a trajectory came for
        self.blocked = False         # no path remained to the goal at the last attempt
        self.request = None          # the PlanRequest last sent
        self._waiting_goal = None    # a goal waiting for its start from /odom
        self._odometry = None        # the /odom subscription, only while a goal waits
        self._odometry_deadline = None
        self._requested = {}         # switch time [ns] -> wall time [s] of the request
        self._cause = Trigger.GOAL   # the trigger of the current chain of attempts
        self._after_stop = None      # a stop for a late plan: plan again once it has come
        self._stopping = False       # the last request was a stop (an empty path)
        topic = self.topic = functools.partial(names.vehicle_topic, vehicle)
        self._path_publisher = node.create_publisher(Path, topic(names.PLANNED_PATH), LATCHED)
        self._grid_path_publisher = node.create_publisher(Path, topic(names.GRID_PATH), LATCHED)
        self.status_publisher = node.create_publisher(PlannerStatus, topic(names.PLANNER_STATUS),
                                                      LATCHED)
        node.create_subscription(PoseStamped, topic(names.GOAL_POSE), self._on_goal, STREAM)
        node.create_subscription(PolynomialTrajectory, topic(names.TRAJECTORY),
                                 self._on_trajectory, LATCHED)
        node.create_subscription(ControlStatus, topic(names.CONTROL_STATUS),
                                 self._on_control_status, LATCHED)
        node.create_subscription(TrajectoryStatus, topic(names.TRAJECTORY_STATUS),
                                 self._on_trajectory_status, LATCHED)

    def _now(self):
        return self.node.get_clock().now().to_msg()

    def _now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def _log(self):
        return self.node.get_logger()

    def _who(self) -> str:
        """'cf1: ' before a log line of a swarm's vehicle, nothing for the one vehicle."""
        return '' if self.vehicle is None else f'{self.vehicle}: '

    # -- the world ------------------------------------------------------------------------------

    def on_world_changed(self, update) -> None:
        """A world update was applied to the map: replan when the trajectories in force touch
        it (or the last attempt found no path), else say that it was applied."""
        now_s = self._now_ns() * 1e-9
        if self.goal is not None and (
                self.blocked or self.live.first_collision(self.flown.schedule, now_s) is not None):
            self._replan(self.goal, Trigger.MAP)
            return
        self.status_publisher.publish(conversions.updated_status(
            f'world update {self.live.version} applied: {update.describe()}'
            + ('' if self.goal is None else '; the trajectory in force stays clear of it'),
            self.live.planner.map_time_s, self._now(), self.config.frame_id, self.live.version,
            self.request if self.goal is not None else None))

    # -- goals ----------------------------------------------------------------------------------

    def _on_goal(self, msg: PoseStamped) -> None:
        goal = np.array([msg.pose.position.x, msg.pose.position.y, msg.pose.position.z])
        try:
            goal = conversions.position_from_pose(msg, self.config.frame_id, 'goal')
        except PlanningError as error:
            self.fail(error.code, error.message, None, goal)
            return
        self._replan(goal, Trigger.GOAL)

    def _replan(self, goal, trigger: Trigger, attempt: int = 1, not_before_ns: int = 0) -> None:
        """Plan `goal` from the reference at a new switch time, `not_before_ns` at the earliest
        (from the next /odom when no trajectory is in force yet)."""
        request = self._request(goal, trigger, attempt, not_before_ns)
        if attempt == 1:
            self._cause = trigger  # what started this chain of attempts
        reference = self.flown.schedule.reference_at(request.switch_time_ns * 1e-9)
        if reference is None:
            self._wait_for_odometry(request)
            return
        self._plan(request, np.array(reference.position))

    def _request(self, goal, trigger: Trigger, attempt: int,
                 not_before_ns: int = 0) -> PlanRequest:
        """A request switching the budget ahead of now (at the sim's rate), `not_before_ns` at
        the earliest; its wall time is kept to measure how long the graph takes to bring its
        trajectory."""
        node = self.node
        request = PlanRequest(goal, trigger, max(not_before_ns, switch_time_ns(
            self._now_ns(), node.budget.seconds, node.rate.rate, attempt)), attempt)
        self._requested[request.switch_time_ns] = time.monotonic()
        while len(self._requested) > REQUESTS_KEPT:
            del self._requested[next(iter(self._requested))]
        return request

    def _plan(self, request: PlanRequest, start) -> None:
        frame_id = self.config.frame_id
        planner = self.live.planner
        self.status_publisher.publish(conversions.planning_status(
            start, request, planner.map_time_s, self._now(), frame_id, self.live.version))
        try:
            plan = self.live.plan(start, request.goal)
        except PlanningError as error:
            self._refuse(request, start, error)
            return
        except Exception as error:  # the node must survive any request, and say why
            self._log().error(traceback.format_exc())
            self.fail(PlanningErrorCode.INTERNAL, f'internal error: {error!r}', start,
                      request.goal, request)
            return
        self.goal, self.blocked, self.request = request.goal, False, request
        self._stopping = False
        stamp = nanoseconds_to_stamp(request.switch_time_ns)
        self._grid_path_publisher.publish(
            conversions.path_to_msg(plan.result.path, stamp, frame_id))
        self._path_publisher.publish(conversions.path_to_msg(plan.result.waypoints, stamp,
                                                             frame_id))
        self.status_publisher.publish(conversions.status_from_result(
            plan, request, self._now(), frame_id, self.live.version))
        self._log().info(
            f'{self._who()}planned ({request.trigger.name.lower()}, attempt {request.attempt}) '
            f'from ({", ".join(f"{v:.3f}" for v in start)}): '
            f'{plan.result.num_waypoints} waypoints, {plan.result.waypoints_length_m:.2f} m, '
            f'{1e3 * plan.result.planning_time_s:.1f} ms, switching at '
            f'{request.switch_time_ns * 1e-9:.3f} s (budget '
            f'{1e3 * self.node.budget.seconds:.0f} ms)')

    def _in_flight(self, goal) -> bool:
        return self.flown_goal is not None and np.array_equal(goal, self.flown_goal)

    def _refuse(self, request: PlanRequest, start, error: PlanningError) -> None:
        """A goal that cannot be flown: a new one is refused and the flight goes on; for the
        goal in flight (a map change) no path remains, so the vehicle stops."""
        if not self._in_flight(request.goal) or error.code not in GOAL_ERRORS:
            self.fail(error.code, error.message, start, request.goal, request)
            if not self._in_flight(request.goal):
                self.goal = self.flown_goal  # the new goal cannot be flown: the old one goes on
                self._brake_if_blocked(f'the goal {_format(request.goal)} cannot be planned '
                                       f'({error.message})')
            return
        self._brake(request.goal, error.code,
                    f'no path remains to the goal: braking to a hover ({error})', start)

    def _brake(self, goal, code, message: str, start=None, attempt: int = 1,
               failed_switch_ns: int = 0) -> None:
        """Ask the trajectory server to brake along the trajectory in force, from a switch time
        ahead of now (an empty path), and report BLOCKED; a late stop is asked again. After a
        failed plan the stop takes its switch time when that is still a least budget ahead
        (a stop builds in milliseconds): every moment flown on nears the block."""
        stop = self._request(goal, Trigger.MAP, attempt)
        earliest_ns = switch_time_ns(self._now_ns(), self.config.latency_budget_s,
                                     self.node.rate.rate)
        if attempt == 1 and earliest_ns <= failed_switch_ns < stop.switch_time_ns:
            stop = dataclasses.replace(stop, switch_time_ns=failed_switch_ns)
            self._requested[failed_switch_ns] = time.monotonic()
        self.request, self.blocked, self._stopping = stop, True, True
        self._path_publisher.publish(conversions.path_to_msg(
            np.empty((0, 3)), nanoseconds_to_stamp(stop.switch_time_ns), self.config.frame_id))
        self.fail(code, message, start, goal, stop, blocked=True)

    def fail(self, code, message: str, start, goal, request=None, blocked=False) -> None:
        text = f'{self._who()}planning failed ({PlanningErrorCode(code).name}): {message}'
        # rclpy fixes a logging call site's severity at its first call: one site per severity.
        if blocked:
            self._log().error(text)
        else:
            self._log().warning(text)
        self.status_publisher.publish(conversions.status_from_error(
            code, message, start, goal, self.live.planner.map_time_s, self._now(),
            self.config.frame_id, request, self.live.version, blocked))

    # -- the start before any trajectory: the next /odom -----------------------------------------
    #
    # /odom runs at the control rate, and every subscriber of it costs the lock-step loop of sim
    # and controller a delivery per step, so the planner subscribes only while a goal waits.

    def _wait_for_odometry(self, request: PlanRequest) -> None:
        self._waiting_goal = request
        if self._odometry is None:
            self._odometry = self.node.create_subscription(
                Odometry, self.topic(names.ODOM), self._on_odometry, STREAM, raw=True)
            self._odometry_deadline = self.node.create_timer(
                self.config.odometry_timeout_s, self._on_odometry_timeout,
                clock=self.node.steady)

    def _stop_listening(self) -> None:
        self.node.destroy_subscription(self._odometry)
        self.node.destroy_timer(self._odometry_deadline)
        self._odometry = self._odometry_deadline = None

    def _on_odometry(self, data: bytes) -> None:
        if self._waiting_goal is None:
            return
        waiting, self._waiting_goal = self._waiting_goal, None
        self._stop_listening()
        try:
            start = np.array(decode_odometry(data, self.config.frame_id).position)
        except OdometryError as error:
            self.fail(PlanningErrorCode.NO_ODOMETRY,
                      f'{self.topic(names.ODOM)} cannot give the start: {error}', None,
                      waiting.goal, waiting)
            return
        # The switch time counts from now: the wait for /odom is not the plan's.
        self._plan(self._request(waiting.goal, waiting.trigger, waiting.attempt), start)

    def _on_odometry_timeout(self) -> None:
        waiting, self._waiting_goal = self._waiting_goal, None
        self._stop_listening()
        self.fail(PlanningErrorCode.NO_ODOMETRY,
                  f'no {self.topic(names.ODOM)} within {self.config.odometry_timeout_s:g} s: '
                  'the start of a plan is the next odometry position', None,
                  None if waiting is None else waiting.goal, waiting)

    # -- what the graph flies ---------------------------------------------------------------

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        try:
            stamp_ns = self.flown.add(msg)
        except TrajectoryMessageError as error:
            self._log().warning(f'{self._who()}ignored a trajectory: {error}')
            return
        self.flown.forget_before(self._now_ns() * 1e-9)
        requested = self._requested.pop(stamp_ns, None)
        if requested is not None:
            self.node.budget.observe(time.monotonic() - requested)
        if stamp_ns == self._after_stop:
            # From rest at the stop's end: a way the moving vehicle could not take may need it.
            self._after_stop = None
            stop_end_s = self.flown.schedule.latest.end_time
            self._replan(self.goal, Trigger.RETRY, not_before_ns=round(stop_end_s * 1e9))
        if self.request is not None and (stamp_ns == self.request.switch_time_ns
                                         or self._answers_later(stamp_ns)):
            self.flown_goal = self.request.goal
        elif self.request is None and self.goal is None and self.flown.schedule.latest:
            # A planner started while a trajectory is in force (quad-fly restarts one that
            # died) takes the goal in flight from the latched /trajectory, where it ends, so
            # that a world update in its way is replanned around.
            latest = self.flown.schedule.latest
            self.goal = self.flown_goal = np.array(latest.trajectory.evaluate(
                latest.trajectory.duration, 0)[:3])

    def _answers_later(self, stamp_ns: int) -> bool:
        """Whether a trajectory that starts after the request's switch time answers it: a
        deconflicted swarm's first plan starts every vehicle together, once all are planned,
        and ends at the goal requested."""
        latest = self.flown.schedule.latest
        if self.flown_goal is not None or latest is None or \
                stamp_ns <= self.request.switch_time_ns:
            return False
        end = latest.trajectory.evaluate(latest.trajectory.duration, 0)[:3]
        return bool(np.linalg.norm(end - self.request.goal) <= ANSWER_GOAL_TOLERANCE_M)

    def _on_control_status(self, msg: ControlStatus) -> None:
        dropped = self.flown.follow(msg)
        if dropped is not None:
            self._retry_if_mine(dropped, f'the controller dropped it: {msg.message}')

    def _on_trajectory_status(self, msg: TrajectoryStatus) -> None:
        if msg.state != TrajectoryStatus.FAILED or self.request is None:
            return
        switch = stamp_to_nanoseconds(msg.switch_time)
        if msg.error_code == TrajectoryStatus.ERROR_LATE:
            self._retry_if_mine(switch, msg.message)
        elif switch != self.request.switch_time_ns:
            return
        elif self._stopping:
            return  # the stop failed: nothing is flown but the trajectory in force
        elif not self._in_flight(self.request.goal) or self.request.trigger is not Trigger.MAP:
            # The trajectory in force goes on (for a new goal, the old goal with it), unless
            # the map blocks it ahead: an update may have come before this failure.
            if not self._in_flight(self.request.goal):
                self.goal = self.flown_goal
            self._brake_if_blocked(f'the trajectory server refused the plan to '
                                   f'{_format(self.request.goal)} ({msg.message})', switch)
        else:
            # The way around a new obstacle cannot be flown from the moving start (it may need
            # to turn harder than the limits allow): stop short of it, then plan from rest.
            self._brake(self.request.goal, PlanningErrorCode.UNREACHABLE,
                        f'the replan around the changed map failed ({msg.message}): braking '
                        'to a hover, then planning again', failed_switch_ns=switch)
            self._after_stop = self.request.switch_time_ns

    def _retry_if_mine(self, switch_time_ns: int, why: str) -> None:
        request = self.request
        if request is None or switch_time_ns != request.switch_time_ns:
            return
        # Not flown, whichever status said so first: the next attempt starts from the
        # reference the trajectory server and the controller have.
        self.flown.discard(switch_time_ns)
        if self._stopping:  # a late stop: ask again, with more time
            self._brake(request.goal, PlanningErrorCode.LATE, f'the stop missed its switch '
                        f'time ({why}): braking from a later one', attempt=request.attempt + 1)
        elif self._cause is Trigger.MAP:
            # The trajectory in force meets the changed map: a later switch would fly on
            # towards the obstacle. A stop is quick to build; the goal is planned again once
            # it is in force.
            self._brake(request.goal, PlanningErrorCode.LATE,
                        f'the replan around the changed map missed its switch time ({why}): '
                        'braking to a hover, then planning again')
            self._after_stop = self.request.switch_time_ns
        elif request.attempt < self.config.max_attempts:
            self._replan(request.goal, Trigger.RETRY, request.attempt + 1)
        else:
            self.fail(PlanningErrorCode.LATE, f'{request.attempt} attempts missed their switch '
                      f'time ({why}): the trajectory in force goes on', None, request.goal,
                      request)
            if not self._in_flight(request.goal):
                self.goal = self.flown_goal
            self._brake_if_blocked(f'{request.attempt} attempts missed their switch time')

    def _brake_if_blocked(self, why: str, failed_switch_ns: int = 0) -> None:
        """A plan was refused or failed, so the trajectory in force goes on: when the current
        map blocks it ahead, brake (a stop), then plan the goal in force again from rest. The
        other order (the failure first, then the map update that blocks the trajectory in
        force) is on_world_changed's replan of the goal in force."""
        if self._stopping:
            return  # a stop is asked for already
        now_s = self._now_ns() * 1e-9
        if self.live.first_collision(self.flown.schedule, now_s) is None:
            return
        if self.goal is None:  # in force but never planned here: its end is the goal
            latest = self.flown.schedule.latest
            self.goal = np.array(latest.trajectory.evaluate(latest.trajectory.duration, 0)[:3])
        self._brake(self.goal, PlanningErrorCode.UNREACHABLE,
                    f'{why}, and the trajectory in force meets the map ahead: braking to a '
                    'hover, then planning again', failed_switch_ns=failed_switch_ns)
        self._after_stop = self.request.switch_time_ns


def _format(point) -> str:
    return '(' + ', '.join(f'{v:.3f}' for v in point) + ')'


class PlannerNode(Node):
    """The planner node; raises ConfigError/ParameterError for unusable parameters."""

    def __init__(self, **node_kwargs):
        super().__init__(names.PLANNER_NODE, **node_kwargs)
        self.config = declare_parameters(self, PlannerConfig)
        self.live = LivePlanner(self._build_planner(self.config))
        self.rate = SimRate()
        self.budget = LatencyBudget(self.config.latency_budget_s, self.config.budget_margin)
        self.steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self._marker_publisher = self.create_publisher(MarkerArray, names.WORLD_MARKERS, LATCHED)
        self._map_publisher = self.create_publisher(OccupancyMapMsg, names.OCCUPANCY_MAP, LATCHED)
        # vehicle name (None: the one vehicle of a world without a swarm) -> its planning
        self.vehicles = {name: VehiclePlanner(self, name)
                         for name in self.live.planner.world.vehicle_names}
        self.create_subscription(WorldUpdate, names.WORLD_UPDATES, self._on_world_update, STREAM)
        self.create_service(GetPlan, PLAN_SERVICE, self._on_plan_request)
        self.create_timer(RATE_PERIOD_S, self._sample_rate, clock=self.steady)
        self._publish_world()
        planner = self.live.planner
        grid = planner.map
        summary = (f'map {"x".join(map(str, grid.shape))} at {grid.resolution:g} m, margin '
                   f'{grid.margin:g} m, {100 * grid.occupied.mean():.1f}% occupied, built in '
                   f'{1e3 * planner.map_time_s:.1f} ms')
        for vehicle in self.vehicles.values():
            vehicle.status_publisher.publish(
                conversions.idle_status(planner.map_time_s, self._now(), self.config.frame_id,
                                        summary))
        swarm = planner.world.vehicles
        served = (f' for {len(swarm)} vehicles ({", ".join(v.name for v in swarm)})'
                  if swarm else '')
        self.get_logger().info(f'{self.config.world_file}: {summary}; kernels ready in '
                               f'{planner.compile_time_s:.2f} s{served}')

    @property
    def _only(self) -> VehiclePlanner:
        """The vehicle of a one-vehicle world (its goal and trajectories are the node's)."""
        if len(self.vehicles) != 1:
            raise AttributeError('a swarm has no single vehicle: see PlannerNode.vehicles')
        return next(iter(self.vehicles.values()))

    @property
    def goal(self):
        return self._only.goal

    @property
    def flown(self) -> FlownSchedule:
        return self._only.flown

    @staticmethod
    def _build_planner(config: PlannerConfig) -> Planner:
        if not config.world_file:
            raise ConfigError('parameter world_file: required (a world JSON file or a shipped '
                              "world's name, e.g. default)")
        try:
            return Planner.from_config(config)
        except WorldFileError as error:
            raise ConfigError(f'parameter world_file: {error}') from None
        except OccupancyMapError as error:
            raise ConfigError(f'parameter resolution/margin: {error}') from None

    def _now(self):
        return self.get_clock().now().to_msg()

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _sample_rate(self) -> None:
        self.rate.sample(time.monotonic(), self._now_ns() * 1e-9)

    # -- the world ------------------------------------------------------------------------------

    def _publish_world(self) -> None:
        planner, stamp = self.live.planner, self._now()
        self._marker_publisher.publish(
            conversions.world_to_markers(planner.world, stamp, self.config.frame_id))
        self._map_publisher.publish(occupancy_map_to_msg(
            planner.map, self._now_ns(), self.live.version, str(planner.world.source),
            self.config.frame_id, planner.world.blocks))

    def _on_world_update(self, msg: WorldUpdate) -> None:
        try:
            update = world_update_from_msg(msg, self.config.frame_id)
            changed = self.live.apply(update)
        except WorldUpdateError as error:
            for vehicle in self.vehicles.values():
                vehicle.fail(PlanningErrorCode.INVALID_UPDATE, f'world update refused: {error}',
                             None, None)
            return
        self._publish_world()
        self.get_logger().info(f'world update {self.live.version}: {update.describe()} '
                               f'({len(changed)} blocks, map updated in '
                               f'{1e3 * self.live.update_time_s:.1f} ms)')
        for vehicle in self.vehicles.values():
            vehicle.on_world_changed(update)

    # -- GetPlan ----------------------------------------------------------------------------

    def _on_plan_request(self, request, response):
        """An explicit start and goal, not flown; its status goes to the one vehicle's topic
        (a swarm's answer is the response alone, and a warning in the log)."""
        response.plan.header.frame_id = self.config.frame_id
        response.plan.header.stamp = self._now()
        try:
            start = conversions.position_from_pose(request.start, self.config.frame_id, 'start')
            goal = conversions.position_from_pose(request.goal, self.config.frame_id, 'goal')
        except PlanningError as error:
            self._service_failed(error.code, error.message, None, None)
            return response
        query = PlanRequest(goal, Trigger.SERVICE, self._now_ns())
        try:
            plan = self.live.plan(start, goal)
        except PlanningError as error:
            self._service_failed(error.code, error.message, start, goal, query)
            return response
        response.plan = conversions.path_to_msg(plan.result.waypoints, self._now(),
                                                self.config.frame_id)
        if len(self.vehicles) == 1:
            self._only.status_publisher.publish(conversions.status_from_result(
                plan, query, self._now(), self.config.frame_id, self.live.version))
        return response

    def _service_failed(self, code, message: str, start, goal, request=None) -> None:
        if len(self.vehicles) == 1:
            self._only.fail(code, message, start, goal, request)
        else:
            self.get_logger().warning(f'{PLAN_SERVICE}: planning failed '
                                      f'({PlanningErrorCode(code).name}): {message}')


def main(args=None) -> int:
    return run_node(PlannerNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
