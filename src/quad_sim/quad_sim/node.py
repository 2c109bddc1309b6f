"""The quad_sim node: the simulator core on the ROS graph (console script quad-sim-node).

Publishes /odom (stamped with the sim time, STREAM QoS: the measured state, with the odometry
noise and latency of the parameters) and /sim/ground_truth (the true state, same layout and
stamp) once per control period, /sim/wind (geometry_msgs/Vector3Stamped, the wind applied in the
last period, world frame) at wind_rate_hz of sim time, /clock at
clock_rate_hz of sim time (the state it goes with is published in the same period), and
/sim/status (LATCHED: IDLE at start-up, then on every change and every status_period_s) and
/vehicle_description (LATCHED: the YAML of the simulated vehicle, which the controller and the
trajectory server check theirs against), and what viewers draw of the vehicle (quad_common.scene:
/tf decimated to tf_rate_hz, /tf_static, /vehicle_marker, /flown_path), and the copies of /odom,
/sim/ground_truth and /tf for viewers (quad_common.view_copies: /_view/..., view_rate_hz);
subscribes /cmd_rotor_speeds and /world_updates (blocks added and removed during the flight: the
crash check uses the current world; a bad update is refused with a warning, the world unchanged);
service ~/reset (std_srvs/Trigger) puts the vehicle back at its
start without turning the clock back.

Lock-step (default): publish the state at t, wait for the command stamped t, step to t + dt,
publish again. The step runs inside the command callback, so one round trip costs one publish and
one callback on each side. No period runs without its command: while none comes (a controller
that died, being restarted), no sim time passes; every command_timeout_s of wall time the
state waiting for it is published again on /odom (with /clock), so that a controller that
comes back answers it, and the status says how long the sim has waited: it never freezes
silently. Real-time: a steady-clock timer advances the sim to real_time_factor x wall time,
each period with the newest command; when commands stop, the vehicle's failsafe takes over
after command_timeout_s of sim time (level at hover thrust) and stops the motors after
motor_stop_timeout_s (quad_sim.failsafe, the Crazyflie's commander watchdog).

Start-up: with wait_for_controller (default), the first state is published once some node
subscribes to /odom and publishes /cmd_rotor_speeds, so nodes can start in any order and the
first command is not lost to discovery. The node's own timers use the steady clock: it is the
source of /clock and must not wait on it.
"""
from __future__ import annotations

import math
import time

from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from quad_msgs.msg import RotorSpeeds, SimStatus, WorldUpdate
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger

from quad_common import names
from quad_common.node_main import run_node
from quad_common.parameters import declare_parameters
from quad_common.qos import LATCHED, STREAM
from quad_common.scene import VehicleScene
from quad_common.stamps import set_stamp, stamp_to_nanoseconds
from quad_common.view_copies import ViewCopies
from quad_common.world_updates import world_update_from_msg
from quad_sim.config import SimNodeConfig, build_loop
from quad_sim.conversions import fill_clock, fill_odometry, sim_status_msg
from quad_sim.failsafe import FailsafeConfig
from quad_sim.loop import SimMode
from quad_sim.sensors import OdometryNoiseConfig
from quad_sim.simulator import SimulatorError
from quad_sim.wind import WindConfig
from quad_world.updates import WorldUpdateError

# /clock: reliable and volatile like the ROS default, as deep as the other streams so that a
# recorder that falls behind for a moment misses none; rclpy's TimeSource subscribes best
# effort, which a reliable publisher serves.
CLOCK_QOS = STREAM
# Real-time mode never runs more than this many periods in one timer tick; when it falls further
# behind it drops the backlog (and says so) instead of spiralling.
MAX_CATCH_UP_PERIODS = 10


class SimulatorNode(Node):
    """quad_sim: see the module docstring."""

    def __init__(self, **node_kwargs):
        super().__init__(names.SIM_NODE, **node_kwargs)
        self.config = declare_parameters(self, SimNodeConfig)
        self.wind_config = declare_parameters(self, WindConfig)
        self.noise_config = declare_parameters(self, OdometryNoiseConfig)
        self.failsafe_config = declare_parameters(self, FailsafeConfig)
        self.loop = build_loop(self.config, self.wind_config, self.noise_config,
                               self.failsafe_config)
        self._lock_step = self.config.mode == SimMode.LOCK_STEP.value
        self._odom_msg = Odometry()
        self._odom_msg.header.frame_id = names.MAP_FRAME
        self._odom_msg.child_frame_id = names.BASE_FRAME
        self._truth_msg = Odometry()
        self._truth_msg.header.frame_id = names.MAP_FRAME
        self._truth_msg.child_frame_id = names.BASE_FRAME
        self._wind_msg = Vector3Stamped()
        self._wind_msg.header.frame_id = names.MAP_FRAME
        self._wind_period_ns = round(1e9 / self.config.wind_rate_hz)
        self._next_wind_ns = 0
        self._clock_msg = Clock()
        self._odom_pub = self.create_publisher(Odometry, names.ODOM, STREAM)
        self._truth_pub = self.create_publisher(Odometry, names.GROUND_TRUTH, STREAM)
        self._wind_pub = self.create_publisher(Vector3Stamped, names.SIM_WIND, STREAM)
        self._clock_pub = self.create_publisher(Clock, names.CLOCK, CLOCK_QOS)
        self._status_pub = self.create_publisher(SimStatus, names.SIM_STATUS, LATCHED)
        self._vehicle_pub = self.create_publisher(String, names.VEHICLE_DESCRIPTION, LATCHED)
        self._vehicle_pub.publish(String(data=self.loop.simulator.params.description))
        self._view = ViewCopies(self, self.config.view_rate_hz,
                                {names.ODOM: Odometry, names.GROUND_TRUTH: Odometry})
        self._scene = VehicleScene(
            self, self.loop.simulator.params, self.config.tf_rate_hz,
            self.config.flown_path_rate_hz, self.config.flown_path_publish_rate_hz,
            self.config.flown_path_duration_s, self._view)
        self._command_sub = self.create_subscription(
            RotorSpeeds, names.CMD_ROTOR_SPEEDS, self._on_command, STREAM)
        self.create_subscription(WorldUpdate, names.WORLD_UPDATES, self._on_world_update,
                                 STREAM)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self._steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self._started_at = None        # wall time of the first published state
        self._awaiting_ns = None       # lock-step: stamp of the state waiting for its command
        self._published_at = 0.0       # wall time of the last published state
        self._last_offer = 0.0         # wall time it was last published (again)
        self._waited_since = None      # lock-step: wall time the wait began, once it was long
        self._newest_command = None    # real-time: newest valid command not applied yet
        self._status_at = -math.inf
        self._clock_period_ns = round(1e9 / self.config.clock_rate_hz)
        self._next_clock_ns = 0        # sim time [ns] at or after which /clock is due
        self._pacer = None
        self._command_timeout_s = self.failsafe_config.command_timeout_s
        watch_period = min(self._command_timeout_s / 4, self.config.status_period_s)
        self._watchdog = self.create_timer(watch_period, self._on_watchdog, clock=self._steady)
        if not self.config.wait_for_controller:
            self._start()
        else:
            self.loop.note(f'waiting for a controller: a subscriber on {names.ODOM} and a '
                           f'publisher on {names.CMD_ROTOR_SPEEDS}')
        self._publish_status()

    # -- start-up and stepping --------------------------------------------------------------

    def _controller_present(self) -> bool:
        return (self._odom_pub.get_subscription_count() > 0
                and self._command_sub.get_publisher_count() > 0)

    def _start(self) -> None:
        self._started_at = time.monotonic()
        if not self._lock_step:
            self._pacer = self.create_timer(
                self.loop.period_ns * 1e-9 / self.config.real_time_factor, self._on_pace,
                clock=self._steady)
        self._publish_state()

    def _publish_state(self) -> None:
        now_ns = self.loop.time_ns
        if now_ns >= self._next_clock_ns:
            fill_clock(self._clock_msg, now_ns)
            self._clock_pub.publish(self._clock_msg)
            self._next_clock_ns = now_ns + self._clock_period_ns
        truth = self.loop.simulator.rigid_body
        measured = self.loop.measured_rigid_body(truth)
        fill_odometry(self._odom_msg, measured, now_ns)
        self._odom_pub.publish(self._odom_msg)
        self._awaiting_ns = now_ns
        # The rest is for observers: the controller can step already.
        fill_odometry(self._truth_msg, truth, now_ns)
        self._truth_pub.publish(self._truth_msg)
        copy = self._view.due(now_ns)
        if copy:
            self._view.publish(names.ODOM, self._odom_msg)
            self._view.publish(names.GROUND_TRUTH, self._truth_msg)
        if now_ns >= self._next_wind_ns:
            set_stamp(self._wind_msg.header.stamp, now_ns)
            vector = self._wind_msg.vector
            vector.x, vector.y, vector.z = self.loop.wind_speed
            self._wind_pub.publish(self._wind_msg)
            self._next_wind_ns = now_ns + self._wind_period_ns
        self._published_at = self._last_offer = time.monotonic()
        self._scene.update(now_ns, measured, copy)  # /tf: the pose of /odom, as an estimate would

    def _advance(self, command) -> None:
        """One control period with `command` (None: none new, real time: the last one while
        fresh, then the failsafe), then publish the state."""
        self.loop.advance(command)
        try:
            self._publish_state()
            if self.loop.take_changed():
                self._publish_status()
        except _rclpy.RCLError:
            # SIGINT/SIGTERM shut the context down while a command was being handled: the
            # executor stops next; anything else is a real error.
            if self.context.ok():
                raise

    def _on_world_update(self, msg: WorldUpdate) -> None:
        try:
            problem = self.loop.apply_world_update(world_update_from_msg(msg))
        except WorldUpdateError as error:
            problem = str(error)
        if problem:
            self.get_logger().warning(f'world update refused: {problem}')
            self.loop.note(f'world update refused: {problem}')
        self._publish_status()

    def _on_command(self, msg: RotorSpeeds) -> None:
        stamp_ns = stamp_to_nanoseconds(msg.header.stamp)
        command = msg.rotor_speeds.tolist()
        if not all(math.isfinite(v) for v in command):
            self.loop.reject(f'rotor speeds not finite: {command}')
            return
        if not self._lock_step:
            self._newest_command = command
            return
        if stamp_ns != self._awaiting_ns:
            # A late answer to a period that already timed out, or a foreign publisher.
            self.loop.reject(f'stamp {stamp_ns * 1e-9:.6f} s, waiting for '
                             f'{(self._awaiting_ns or 0) * 1e-9:.6f} s')
            return
        self._awaiting_ns = None
        try:
            self._advance(command)
        except SimulatorError as error:
            self.loop.reject(str(error))
        if self._waited_since is not None:
            # Said after the step (whose own news, such as the first 'running', comes first).
            self.loop.note(f'lock-step: the command came after '
                           f'{time.monotonic() - self._waited_since:.1f} s; running')
            self._waited_since = None

    def _on_pace(self) -> None:
        """Real-time tick: run the periods that the wall clock says are due."""
        elapsed = time.monotonic() - self._started_at
        due = int(elapsed * self.config.real_time_factor * 1e9 // self.loop.period_ns)
        behind = due - self.loop.steps
        if behind > MAX_CATCH_UP_PERIODS:
            # Re-anchor the wall clock: the sim runs slower than asked rather than in bursts.
            self._started_at += (behind - 1) * self.loop.period_ns * 1e-9 / \
                self.config.real_time_factor
            self.loop.note(f'cannot keep real_time_factor {self.config.real_time_factor}: '
                           f'dropped {behind - 1} periods')
            behind = 1
        for _ in range(max(0, behind)):
            command, self._newest_command = self._newest_command, None
            self._advance(command)

    def _on_watchdog(self) -> None:
        now = time.monotonic()
        if self._started_at is None:
            if self._controller_present():
                self.loop.note('controller found: starting')
                self._start()
        elif (self._lock_step and self._awaiting_ns is not None
              and now - self._last_offer > self._command_timeout_s):
            self._offer_again(now)
        if self.loop.take_changed() or now - self._status_at >= self.config.status_period_s:
            self._publish_status()

    def _offer_again(self, now: float) -> None:
        """Lock-step without the command: publish the waiting state again, unchanged and with
        the same stamp (a controller started since missed it: /odom is volatile), and the clock,
        so that a node started since has the time; no sim time passes."""
        fill_clock(self._clock_msg, self._awaiting_ns)
        self._clock_pub.publish(self._clock_msg)
        self._odom_pub.publish(self._odom_msg)
        self._last_offer = now
        if self._waited_since is None:
            self._waited_since = self._published_at
        self.loop.note(f'lock-step: waiting {now - self._published_at:.1f} s for the command of '
                       f't = {self._awaiting_ns * 1e-9:.3f} s (no sim time passes; the state '
                       f'is published again every {self._command_timeout_s:g} s)')

    def _publish_status(self) -> None:
        elapsed = time.monotonic() - self._started_at if self._started_at is not None else 0.0
        self._status_pub.publish(sim_status_msg(self.loop.report(elapsed)))
        self._status_at = time.monotonic()

    def _on_reset(self, request, response):
        response.message = self.loop.request_reset()
        response.success = True
        self._publish_status()
        return response

    def close(self) -> None:
        """Stop the timers (quad_common.node_main calls this before destroying the node)."""
        self._watchdog.cancel()
        if self._pacer is not None:
            self._pacer.cancel()


def main(args=None) -> int:
    return run_node(SimulatorNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
