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

__all__ = ['FlightMonitor', 'OdometryStream', 'Phase', 'MONITOR_NODE']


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


class FlightMonitor(Node):
    """Publishes goals and events, watches the graph, keeps the data; `progress` says how the
    mission goes. Spin it with the executor that runs the graph (in-process) or with its own
    (separate processes), and call update() between spins."""

    def __init__(self, mission, criteria: SettleCriteria = None, **node_kwargs):
        super().__init__(MONITOR_NODE, **node_kwargs)
        self.progress = MissionProgress(
            mission.goals, mission.events, criteria or mission.criteria, mission.wait_for_goal,
            mission.timeouts.planning_wall_s)
        self.status = {}
        self.status_at = {}  # topic -> time.monotonic() [s] of its last status
        # topic -> [ns] the newest sim time this monitor had seen when that status came: a
        # restarted node's status is published before it can act, so no later sim time counts.
        self.status_sim_ns = {}
        # Who is alive (heartbeats) and what was restarted (quad_bringup.mission.supervision).
        self.heartbeats = Heartbeats(mission.hang_timeout_s)
        self.supervisor = Supervisor(mission.restart_limit)
        self.odom = OdometryStream()
        self.planned_path = self.grid_path = None
        self.world = LiveWorld(mission.world)
        self.world_updates: list = []   # (stamp [ns], WorldUpdate) applied, in arrival order
        self._judged_ns = -JUDGE_PERIOD_NS
        self.started = False  # goals and events go out once start() is called
        self._goal_publisher = self.create_publisher(PoseStamped, names.GOAL_POSE, STREAM)
        self._update_publisher = self.create_publisher(WorldUpdate, names.WORLD_UPDATES, STREAM)
        progress = self.progress
        handlers = ((names.PLANNER_STATUS, PlannerStatus, self._on_planner_status),
                    (names.TRAJECTORY_STATUS, TrajectoryStatus, progress.on_trajectory_status),
                    (names.SIM_STATUS, SimStatus, progress.on_sim_status),
                    (names.CONTROL_STATUS, ControlStatus, self._on_control_status))
        for topic, msg_type, handler in handlers:
            self.create_subscription(msg_type, topic, self._guarded(topic, handler, True),
                                     LATCHED_READER)
        self.create_subscription(Path, names.PLANNED_PATH,
                                 self._guarded(names.PLANNED_PATH, self._on_planned_path), LATCHED)
        self.create_subscription(Path, names.GRID_PATH,
                                 self._guarded(names.GRID_PATH, self._on_grid_path), LATCHED)
        self.create_subscription(PolynomialTrajectory, names.TRAJECTORY,
                                 self._guarded(names.TRAJECTORY, self._on_trajectory),
                                 LATCHED_READER)
        self.create_subscription(WorldUpdate, names.WORLD_UPDATES,
                                 self._guarded(names.WORLD_UPDATES, self._on_world_update),
                                 STREAM)
        for node_name in (names.PLANNER_NODE, names.TRAJECTORY_NODE, names.CONTROLLER_NODE,
                          names.SIM_NODE):
            self.create_subscription(Header, heartbeat_topic(node_name),
                                     self._beat_of(node_name), HEARTBEAT)
        # Only the ground truth (`odom` holds it: /sim/ground_truth has /odom's layout and
        # stamps, without the odometry noise and latency, so the report measures the true
        # tracking error): every subscriber of a control-rate stream costs the lock-step loop a
        # delivery per step, and /reference is the schedule of trajectories evaluated at these
        # stamps, which the report recomputes (report.reference_samples).
        self.create_subscription(
            Odometry, names.GROUND_TRUTH, self.odom.add, STREAM_LOSSLESS, raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=self.odom.note_lost))

    def _beat_of(self, node_name: str):
        def beat(msg):
            self.heartbeats.beat(node_name, time.monotonic())
        return beat

    def _guarded(self, topic: str, handler, keep_status: bool = False):
        """`handler(msg)` that survives anything: a message it cannot use is noted, not fatal."""
        def callback(msg):
            if keep_status:
                self.status[topic] = msg
                self.status_at[topic] = time.monotonic()
                self.status_sim_ns[topic] = self.latest_time_ns()
            try:
                handler(msg)
            except Exception as error:  # any node may publish anything on these topics
                what = f'{topic}: {type(error).__name__}: {error}'
                self.progress.ignore(what)
                self.get_logger().warning(f'ignored a message on {what}')
        return callback

    # -- what quad-fly publishes ------------------------------------------------------------

    def start(self) -> None:
        """The graph is up: send the first goal and time the events from it (from now when the
        mission has no goal of its own and its events give them; from the first goal another
        node sends with --wait-for-goal)."""
        self.started = True
        if self.send_next_goal():
            return
        self.progress.phase = Phase.WAITING_FOR_GOAL
        if not self.progress.wait_for_goal:
            self.progress.first_goal_ns = self.latest_time_ns()

    def send_next_goal(self) -> bool:
        """Publish the mission's next goal, if any is queued (True when one was sent)."""
        goal = self.progress.next_goal(self.latest_time_ns(), time.monotonic())
        if goal is None:
            return False
        self._publish_goal(goal)
        return True

    def _publish_goal(self, goal) -> None:
        msg = PoseStamped()
        msg.header.frame_id = names.MAP_FRAME
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = map(float, goal)
        self._goal_publisher.publish(msg)

    def resend_unanswered_goals(self) -> list:
        """Send again the goals a dead planner never answered (quad-fly restarted it)."""
        goals = self.progress.unanswered_goals(time.monotonic())
        for record in goals:
            self._publish_goal(record.position)
        return goals

    def _publish_due_events(self, now_ns: int) -> None:
        for event in self.progress.due_events(now_ns, time.monotonic()):
            update = event.update(now_ns)
            if update is not None:
                self._update_publisher.publish(world_update_to_msg(update))
            if event.goal is not None:
                self._publish_goal(event.goal)
            self.get_logger().info(f'event {event.index} at {now_ns * 1e-9:.3f} s: '
                                   f'{event.describe()}')

    # -- what the graph says ----------------------------------------------------------------

    def _on_planner_status(self, msg: PlannerStatus) -> None:
        self.progress.on_planner_status(msg, self.latest_time_ns(), time.monotonic())

    def _on_control_status(self, msg: ControlStatus) -> None:
        self.progress.on_control_status(msg, time.monotonic())

    def _on_planned_path(self, msg: Path) -> None:
        self.planned_path = path_from_msg(msg)

    def _on_grid_path(self, msg: Path) -> None:
        self.grid_path = path_from_msg(msg)

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        self.progress.on_trajectory(msg)

    def _on_world_update(self, msg: WorldUpdate) -> None:
        update = world_update_from_msg(msg)
        self.world.apply(update)
        self.world_updates.append((update.stamp_ns, update))

    # -- judging ----------------------------------------------------------------------------

    def update(self) -> None:
        """Publish what is due and judge the newest ground truth; call it often (the
        orchestrator's loop does, a few times per wall second at least)."""
        latest_ns = self.odom.latest_ns
        if self.finished or latest_ns is None or latest_ns - self._judged_ns < JUDGE_PERIOD_NS:
            return
        self._judged_ns = latest_ns
        if self.started:
            self._publish_due_events(latest_ns)
        motion = self.odom.latest()
        progress = self.progress
        progress.judge(motion.stamp_ns, motion.position, motion.velocity)
        if not self.started or progress.finished or not progress.goal_done():
            return
        if not self.send_next_goal():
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
        """[ns] the newest sim time seen on the ground truth (0 before any)."""
        return self.odom.latest_ns or 0

    def distance_to_goal(self) -> float:
        motion = self.odom.latest()
        record = self.progress.current
        if motion is None or record is None:
            return math.inf
        return math.dist(motion.position, record.position)
