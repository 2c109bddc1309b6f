"""The orchestrator's node: sends the mission's goals and scripted events, follows the status
topics and records what the report needs (the ground truth, the trajectories, the world
updates), and judges the flight through quad_bringup.mission.progress.

It never subscribes /goal_pose: a goal another node publishes (quad-topic pub --once matches one
subscription) must reach the planner, and the planner's status says which goal it flies. Every
callback survives any message: one that cannot be read is noted and changes nothing.
"""
from __future__ import annotations

import math
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import Header
from nav_msgs.msg import Odometry, Path
from quad_msgs.msg import (ControlStatus, PlannerStatus, PolynomialTrajectory, SimStatus,
                           TrajectoryStatus, WorldUpdate)
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from quad_bringup.mission.monitor_criteria import SettleCriteria
from quad_bringup.mission.progress import MissionProgress, Phase
from quad_bringup.mission.swarm_progress import SwarmProgress
from quad_bringup.mission.supervision import Heartbeats, Supervisor
from quad_common import names
from quad_common.cdr import header_stamp_ns
from quad_common.odometry import decode_odometry
from quad_common.heartbeat import heartbeat_topic
from quad_common.qos import HEARTBEAT, LATCHED, LATCHED_READER, STREAM, STREAM_LOSSLESS
from quad_common.world_updates import world_update_from_msg, world_update_to_msg
from quad_planner.conversions import path_from_msg
from quad_world.updates import LiveWorld

MONITOR_NODE = 'quad_fly'
# [ns] sim time between two judgements of the flight: each decodes the newest ground truth.
JUDGE_PERIOD_NS = 10_000_000

__all__ = ['FlightMonitor', 'OdometryStream', 'Phase', 'MONITOR_NODE', 'VehicleWatch']


class OdometryStream:
    """The serialized nav_msgs/Odometry messages of one topic, decoded only when asked.

    The ground truth runs at the control rate; decoding each on arrival cost the lock-step
    graph a measurable share of its CPU, so the callback keeps the bytes and reads only the
    stamp (the first field, at a fixed offset of the CDR encoding).
    """

    def __init__(self):
        self.data = []
        self.latest_ns = None
        self.lost = 0  # messages the middleware reports lost before they were taken

    def note_lost(self, info) -> None:
        self.lost = info.total_count

    def add(self, data: bytes) -> None:
        self.data.append(data)
        self.latest_ns = header_stamp_ns(data)

    def __len__(self) -> int:
        return len(self.data)

    def latest(self):
        """The newest message as an OdometryMotion, or None."""
        if not self.data:
            return None
        return decode_odometry(self.data[-1])

    def arrays(self):
        """(stamps (n,) int64 [ns], positions (n, 3) [m], velocities (n, 3) [m/s])."""
        motions = [decode_odometry(d) for d in self.data]
        return (np.array([m.stamp_ns for m in motions], dtype=np.int64),
                np.array([m.position for m in motions]).reshape(-1, 3),
                np.array([m.velocity for m in motions]).reshape(-1, 3))


class VehicleWatch:
    """What the monitor follows of one vehicle, on its topics (the global ones for the vehicle
    None of a one-vehicle world): its progress, ground truth, paths and trajectories."""

    def __init__(self, monitor: 'FlightMonitor', vehicle, goals, events, mission, criteria):
        self.vehicle = vehicle
        self.progress = MissionProgress(goals, events, criteria, mission.wait_for_goal,
                                        mission.timeouts.planning_wall_s)
        self.odom = OdometryStream()
        self.planned_path = self.grid_path = None
        self._monitor = monitor

        def topic(name):
            return names.vehicle_topic(vehicle, name)
        self.goal_publisher = monitor.create_publisher(PoseStamped, topic(names.GOAL_POSE),
                                                       STREAM)
        progress = self.progress
        # (time.monotonic() [s], sim time [s]) of the newest status of a lock-step sim waiting
        # for a command: the sim time it halted at (a controller is down).
        self.lock_step_wait = None
        handlers = ((names.PLANNER_STATUS, PlannerStatus, self._on_planner_status),
                    (names.TRAJECTORY_STATUS, TrajectoryStatus, progress.on_trajectory_status),
                    (names.SIM_STATUS, SimStatus, self._on_sim_status),
                    (names.CONTROL_STATUS, ControlStatus, self._on_control_status))
        guarded = monitor.guarded
        for name, msg_type, handler in handlers:
            monitor.create_subscription(msg_type, topic(name),
                                        guarded(topic(name), handler, progress, True),
                                        LATCHED_READER)
        monitor.create_subscription(Path, topic(names.PLANNED_PATH), guarded(
            topic(names.PLANNED_PATH), self._on_planned_path, progress), LATCHED)
        monitor.create_subscription(Path, topic(names.GRID_PATH), guarded(
            topic(names.GRID_PATH), self._on_grid_path, progress), LATCHED)
        monitor.create_subscription(PolynomialTrajectory, topic(names.TRAJECTORY), guarded(
            topic(names.TRAJECTORY), progress.on_trajectory, progress), LATCHED_READER)
        # Only the ground truth (`odom` holds it: /sim/ground_truth has /odom's layout and
        # stamps, without the odometry noise and latency, so the report measures the true
        # tracking error): every subscriber of a control-rate stream costs the lock-step loop a
        # delivery per step, and /reference is the schedule of trajectories evaluated at these
        # stamps, which the report recomputes (report.reference_samples).
        monitor.create_subscription(
            Odometry, topic(names.GROUND_TRUTH), self.odom.add, STREAM_LOSSLESS, raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=self.odom.note_lost))

    def _on_sim_status(self, msg) -> None:
        if msg.message.startswith(LOCK_STEP_WAIT):
            self.lock_step_wait = (time.monotonic(), float(msg.sim_time_s))
        self.progress.on_sim_status(msg)

    def _on_planner_status(self, msg: PlannerStatus) -> None:
        self.progress.on_planner_status(msg, self._monitor.latest_time_ns(), time.monotonic())

    def _on_control_status(self, msg: ControlStatus) -> None:
        self.progress.on_control_status(msg, time.monotonic())

    def _on_planned_path(self, msg: Path) -> None:
        self.planned_path = path_from_msg(msg)

    def _on_grid_path(self, msg: Path) -> None:
        self.grid_path = path_from_msg(msg)

    def publish_goal(self, goal) -> None:
        msg = PoseStamped()
        msg.header.frame_id = names.MAP_FRAME
        msg.header.stamp = self._monitor.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = map(float, goal)
        self.goal_publisher.publish(msg)

    def distance_to_goal(self) -> float:
        motion = self.odom.latest()
        record = self.progress.current
        if motion is None or record is None:
            return math.inf
        return math.dist(motion.position, record.position)


LOCK_STEP_WAIT = 'lock-step: waiting'  # how /sim/status begins while the sim waits (quad_sim)


def _update_key(update) -> tuple:
    """What tells one world update from another: its stamp and the blocks it adds and removes."""
    added = tuple((block.name, tuple(block.extents)) for block in update.add_blocks)
    return update.stamp_ns, added, tuple(update.remove_blocks)


class FlightMonitor(Node):
    """Publishes goals and events, watches the graph, keeps the data; `progress` says how the
    mission goes. Spin it with the executor that runs the graph (in-process) or with its own
    (separate processes), and call update() between spins.

    A swarm's monitor watches each vehicle on its namespace (`watches`, in the world's order),
    each with its own MissionProgress; `progress` is then their SwarmProgress."""

    def __init__(self, mission, criteria: SettleCriteria = None, **node_kwargs):
        super().__init__(MONITOR_NODE, **node_kwargs)
        criteria = criteria or mission.criteria
        self.status = {}
        self.status_at = {}  # topic -> time.monotonic() [s] of its last status
        # topic -> [ns] the newest sim time this monitor had seen when that status came: a
        # restarted node's status is published before it can act, so no later sim time counts.
        self.status_sim_ns = {}
        # Who is alive (heartbeats) and what was restarted (quad_bringup.mission.supervision).
        self.heartbeats = Heartbeats(mission.hang_timeout_s)
        self.supervisor = Supervisor(mission.restart_limit)
        self.world = LiveWorld(mission.world)
        self.world_updates: list = []   # (stamp [ns], WorldUpdate) applied, in arrival order
        self._seen_updates = set()      # their _update_key
        self._judged_ns = {}            # vehicle -> [ns] the ground truth judged last
        self.started = False  # goals and events go out once start() is called
        self._update_publisher = self.create_publisher(WorldUpdate, names.WORLD_UPDATES, STREAM)
        goals = {spec.name: spec.goals for spec in mission.vehicles} or {None: mission.goals}
        self.progress = None
        # vehicle name (None: the one vehicle) -> what is watched of it
        self.watches = {vehicle: VehicleWatch(self, vehicle, goals[vehicle],
                                              mission.events_of(vehicle), mission, criteria)
                        for vehicle in mission.vehicle_names}
        if mission.swarm:
            self.progress = SwarmProgress({v: w.progress for v, w in self.watches.items()})
        else:
            self.progress = self.watches[None].progress
        self.create_subscription(WorldUpdate, names.WORLD_UPDATES,
                                 self.guarded(names.WORLD_UPDATES, self._on_world_update),
                                 STREAM)
        for node_name in mission.node_names:
            self.create_subscription(Header, heartbeat_topic(node_name),
                                     self._beat_of(node_name), HEARTBEAT)

    @property
    def odom(self) -> OdometryStream:
        """The one vehicle's ground truth (a swarm's are its watches')."""
        return self._only.odom

    @property
    def planned_path(self):
        return self._only.planned_path

    @property
    def grid_path(self):
        return self._only.grid_path

    @property
    def _only(self) -> VehicleWatch:
        if len(self.watches) != 1:
            raise AttributeError('a swarm has no single vehicle: see FlightMonitor.watches')
        return next(iter(self.watches.values()))

    def _beat_of(self, node_name: str):
        def beat(msg):
            self.heartbeats.beat(node_name, time.monotonic())
        return beat

    def guarded(self, topic: str, handler, progress=None, keep_status: bool = False):
        """`handler(msg)` that survives anything: a message it cannot use is noted (in
        `progress`, the vehicle's, else the mission's), not fatal."""
        def callback(msg):
            if keep_status:
                self.status[topic] = msg
                self.status_at[topic] = time.monotonic()
                self.status_sim_ns[topic] = self.latest_time_ns()
            try:
                handler(msg)
            except Exception as error:  # any node may publish anything on these topics
                what = f'{topic}: {type(error).__name__}: {error}'
                (progress or self.progress).ignore(what)
                self.get_logger().warning(f'ignored a message on {what}')
        return callback

    # -- what quad-fly publishes ------------------------------------------------------------

    def start(self) -> None:
        """The graph is up: send each vehicle's first goal and time its events from it (from
        now when the mission has no goal of its own and its events give them; from the first
        goal another node sends with --wait-for-goal)."""
        self.started = True
        for watch in self.watches.values():
            if self._send_next_goal(watch):
                continue
            watch.progress.phase = Phase.WAITING_FOR_GOAL
            if not watch.progress.wait_for_goal:
                watch.progress.first_goal_ns = self.latest_time_ns()

    def send_next_goal(self) -> bool:
        """Publish the one vehicle's next mission goal, if any is queued (True when sent)."""
        return self._send_next_goal(self._only)

    def _send_next_goal(self, watch: VehicleWatch) -> bool:
        goal = watch.progress.next_goal(self.latest_time_ns(), time.monotonic())
        if goal is None:
            return False
        watch.publish_goal(goal)
        return True

    def resend_unanswered_goals(self) -> list:
        """Send again the goals a dead planner never answered (quad-fly restarted it)."""
        goals = []
        for watch in self.watches.values():
            unanswered = watch.progress.unanswered_goals(time.monotonic())
            for record in unanswered:
                watch.publish_goal(record.position)
            goals += unanswered
        return goals

    def _publish_due_events(self, watch: VehicleWatch, now_ns: int) -> None:
        for event in watch.progress.due_events(now_ns, time.monotonic()):
            update = event.update(now_ns)
            if update is not None:
                self._update_publisher.publish(world_update_to_msg(update))
            if event.goal is not None:
                watch.publish_goal(event.goal)
            self.get_logger().info(f'event {event.index} at {now_ns * 1e-9:.3f} s: '
                                   f'{event.describe()}')

    # -- what the graph says ----------------------------------------------------------------

    def _on_world_update(self, msg: WorldUpdate) -> None:
        update = world_update_from_msg(msg)
        if _update_key(update) in self._seen_updates:
            return  # sent again (resend_world_updates): applied here already
        self.world.apply(update)
        self.world_updates.append((update.stamp_ns, update))
        self._seen_updates.add(_update_key(update))

    def resend_world_updates(self) -> int:
        """Send again every world update seen, in order, for a restarted planner: it starts from
        the world file, and the updates are a stream (the simulator and the trajectory server
        refuse again what they hold). How many were sent."""
        for _, update in self.world_updates:
            self._update_publisher.publish(world_update_to_msg(update))
        return len(self.world_updates)

    # -- judging ----------------------------------------------------------------------------

    def update(self) -> None:
        """Publish what is due and judge each vehicle's newest ground truth; call it often (the
        orchestrator's loop does, a few times per wall second at least)."""
        for watch in self.watches.values():
            self._update_vehicle(watch)

    def _update_vehicle(self, watch: VehicleWatch) -> None:
        latest_ns = watch.odom.latest_ns
        judged_ns = self._judged_ns.get(watch.vehicle, -JUDGE_PERIOD_NS)
        progress = watch.progress
        if (self.finished or progress.finished or latest_ns is None
                or latest_ns - judged_ns < JUDGE_PERIOD_NS):
            return
        self._judged_ns[watch.vehicle] = latest_ns
        if self.started:
            self._publish_due_events(watch, latest_ns)
        motion = watch.odom.latest()
        progress.judge(motion.stamp_ns, motion.position, motion.velocity)
        if not self.started or progress.finished or not progress.goal_done():
            return
        if not self._send_next_goal(watch):
            progress.conclude()
            if progress.wait_for_goal:
                progress.phase = Phase.WAITING_FOR_GOAL

    @property
    def finished(self) -> bool:
        return self.progress.finished

    @property
    def phase(self) -> Phase:
        return self.progress.phase

    def latest_time_ns(self) -> int:
        """[ns] the newest sim time seen on the ground truths (0 before any)."""
        return max((watch.odom.latest_ns or 0 for watch in self.watches.values()), default=0)

    def streaming(self) -> bool:
        """Every vehicle's ground truth flows (the sim steps)."""
        return all(len(watch.odom) for watch in self.watches.values())

    def distance_to_goal(self) -> float:
        return self._only.distance_to_goal()
