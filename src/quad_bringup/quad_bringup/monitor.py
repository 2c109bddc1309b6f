"""The orchestrator's node: sends the goal, follows the status topics and records what the report
needs (/odom, the paths, the trajectory), then judges the flight."""
from __future__ import annotations

import enum
import math
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from quad_msgs.msg import (ControlStatus, PlannerStatus, PolynomialTrajectory, SimStatus,
                           TrajectoryStatus)
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from quad_bringup.monitor_criteria import SettleCriteria
from quad_common import names
from quad_common.cdr import header_stamp_ns
from quad_common.odometry import decode_odometry
from quad_common.qos import LATCHED, STREAM, STREAM_LOSSLESS
from quad_common.stamps import stamp_to_nanoseconds

MONITOR_NODE = 'quad_fly'
# [ns] sim time between two judgements of the flight: each decodes the newest /odom.
JUDGE_PERIOD_NS = 10_000_000


class Phase(enum.Enum):
    STARTING = 'starting nodes'
    PLANNING = 'planning'
    SMOOTHING = 'smoothing'
    WAITING_FOR_START = 'waiting for the trajectory start'
    FLYING = 'flying'
    SETTLING = 'settling at the goal'
    SUCCEEDED = 'reached the goal'
    FAILED = 'failed'


class OdometryStream:
    """The serialized nav_msgs/Odometry messages of one topic, decoded only when asked.

    /odom and /reference run at the control rate; decoding each on arrival cost the lock-step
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
        """(stamps (n,) int64 [ns], positions (n, 3) [m], velocities (n, 3) [m/s], world)."""
        motions = [decode_odometry(d) for d in self.data]
        return (np.array([m.stamp_ns for m in motions], dtype=np.int64),
                np.array([m.position for m in motions]).reshape(-1, 3),
                np.array([m.velocity for m in motions]).reshape(-1, 3))


class FlightMonitor(Node):
    """Publishes the goal, watches the graph, keeps the data; `phase` and `failure` say how the
    flight goes. Spin it with the executor that runs the graph (in-process) or with its own
    (separate processes), and call update() between spins."""

    def __init__(self, goal, criteria: SettleCriteria = SettleCriteria(), **node_kwargs):
        """goal: (3,) [m] to send, or None to wait for one on /goal_pose from another node
        (RViz's goal tool, quad-topic pub, ros2 topic pub)."""
        super().__init__(MONITOR_NODE, **node_kwargs)
        self.goal = None if goal is None else np.asarray(goal, dtype=np.float64)
        self.criteria = criteria
        self.phase = Phase.STARTING
        self.failure = ''
        self.crashed = False
        self.status = {}
        self.odom = OdometryStream()
        self.planned_path = self.grid_path = self.trajectory = None
        self.goal_sent_ns = None
        self.goal_wall_time = None  # [s] time.monotonic() when the goal was sent or seen
        self.settled_since_ns = None
        self._judged_ns = -JUDGE_PERIOD_NS
        self._goal_publisher = self.create_publisher(PoseStamped, names.GOAL_POSE, STREAM)
        self.create_subscription(PoseStamped, names.GOAL_POSE, self._on_goal, STREAM)
        for topic, msg_type in ((names.PLANNER_STATUS, PlannerStatus),
                                (names.TRAJECTORY_STATUS, TrajectoryStatus),
                                (names.SIM_STATUS, SimStatus),
                                (names.CONTROL_STATUS, ControlStatus)):
            self.create_subscription(msg_type, topic,
                                     lambda msg, topic=topic: self._on_status(topic, msg),
                                     LATCHED)
        self.create_subscription(Path, names.PLANNED_PATH, self._on_planned_path, LATCHED)
        self.create_subscription(Path, names.GRID_PATH, self._on_grid_path, LATCHED)
        self.create_subscription(PolynomialTrajectory, names.TRAJECTORY, self._on_trajectory,
                                 LATCHED)
        # Only the ground truth (`odom` holds it: /sim/ground_truth has /odom's layout and
        # stamps, without the odometry noise and latency, so the report measures the true
        # tracking error): every subscriber of a control-rate stream costs the lock-step loop a
        # delivery per step, and /reference is the trajectory the controller follows evaluated
        # at these stamps, which the report recomputes (report.reference_samples).
        self.create_subscription(
            Odometry, names.GROUND_TRUTH, self.odom.add, STREAM_LOSSLESS, raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=self.odom.note_lost))

    # -- the goal ---------------------------------------------------------------------------

    def goal_subscribers(self) -> int:
        return self._goal_publisher.get_subscription_count()

    def send_goal(self) -> None:
        msg = PoseStamped()
        msg.header.frame_id = names.MAP_FRAME
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = map(float, self.goal)
        self._new_goal(self.goal)
        self._goal_publisher.publish(msg)

    def _on_goal(self, msg: PoseStamped) -> None:
        """Every goal on /goal_pose: the planner plans each one, so the flight follows the
        newest. Our own comes back too, and changes nothing."""
        position = msg.pose.position
        goal = np.array([position.x, position.y, position.z])
        if not self.finished and (self.goal is None or not np.array_equal(goal, self.goal)):
            self._new_goal(goal)

    def _new_goal(self, goal) -> None:
        self.goal = goal
        self.goal_sent_ns = self.latest_time_ns()
        self.goal_wall_time = time.monotonic()
        self.trajectory = None
        self.settled_since_ns = None
        self.phase = Phase.PLANNING

    # -- what the graph says ----------------------------------------------------------------

    def _on_status(self, topic: str, msg) -> None:
        self.status[topic] = msg
        if self.phase in (Phase.SUCCEEDED, Phase.FAILED):
            return
        if topic == names.SIM_STATUS and msg.state == SimStatus.CRASHED:
            self.crashed = True
            self._fail(f'the vehicle crashed: {msg.message}')
        elif topic == names.CONTROL_STATUS and msg.state == ControlStatus.FAULT:
            self._fail(f'the controller refuses to fly: {msg.message}')
        elif self.phase is Phase.PLANNING and topic == names.PLANNER_STATUS:
            if msg.state == PlannerStatus.FAILED:
                self._fail(f'planning failed: {msg.message}')
            elif msg.state == PlannerStatus.SUCCEEDED:
                self.phase = Phase.SMOOTHING
        elif self.phase is Phase.SMOOTHING and topic == names.TRAJECTORY_STATUS:
            if msg.state == TrajectoryStatus.FAILED:
                self._fail(f'trajectory failed: {msg.message}')

    def _fail(self, reason: str) -> None:
        self.phase, self.failure = Phase.FAILED, reason

    def _on_planned_path(self, msg: Path) -> None:
        self.planned_path = msg

    def _on_grid_path(self, msg: Path) -> None:
        self.grid_path = msg

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        self.trajectory = msg
        if self.phase in (Phase.SMOOTHING, Phase.PLANNING):
            self.phase = Phase.WAITING_FOR_START

    def update(self) -> None:
        """Judge the newest odometry against the trajectory and the goal; call it often (the
        orchestrator's loop does, a few times per wall second at least)."""
        latest_ns = self.odom.latest_ns
        if (self.trajectory is None or self.finished or latest_ns is None
                or latest_ns - self._judged_ns < JUDGE_PERIOD_NS):
            return
        self._judged_ns = latest_ns
        self._follow(self.odom.latest())

    def _follow(self, motion) -> None:
        start_ns, end_ns = self.trajectory_window_ns()
        now = motion.stamp_ns
        if now < start_ns:
            return
        if now < end_ns:
            self.phase = Phase.FLYING
            return
        self.phase = Phase.SETTLING
        arrived = (math.dist(motion.position, self.goal) <= self.criteria.goal_tolerance_m
                   and math.hypot(*motion.velocity) <= self.criteria.speed_tolerance_mps)
        if not arrived:
            self.settled_since_ns = None
        elif self.settled_since_ns is None:
            self.settled_since_ns = now
        if (self.settled_since_ns is not None
                and now - self.settled_since_ns >= self.criteria.settle_time_s * 1e9):
            self.phase = Phase.SUCCEEDED
        elif now - end_ns > self.criteria.settle_timeout_s * 1e9:
            self._fail(f'did not settle within {self.criteria.goal_tolerance_m:g} m of the goal '
                       f'{self.criteria.settle_timeout_s:g} s after the trajectory ended '
                       f'(distance {self.distance_to_goal():.3f} m)')

    # -- summaries --------------------------------------------------------------------------

    def trajectory_window_ns(self):
        """(start, end) [ns] sim time of the current trajectory: from its stamp, or later when
        the controller received it late and started it on arrival (its status says so)."""
        start = stamp_to_nanoseconds(self.trajectory.header.stamp)
        control = self.status.get(names.CONTROL_STATUS)
        if control is not None and control.trajectory_start_s * 1e9 > start:
            start = round(control.trajectory_start_s * 1e9)
        return start, start + round(sum(self.trajectory.segment_durations) * 1e9)

    def latest_time_ns(self) -> int:
        """[ns] the newest sim time seen on /odom (0 before any)."""
        return self.odom.latest_ns or 0

    def distance_to_goal(self) -> float:
        motion = self.odom.latest()
        if motion is None or self.goal is None:
            return math.inf
        return math.dist(motion.position, self.goal)

    @property
    def finished(self) -> bool:
        return self.phase in (Phase.SUCCEEDED, Phase.FAILED)
