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

A world file with `vehicles` makes it the swarm's simulator: every vehicle under its namespace
(/cf1/odom, ...), stepped in one compiled call, offboard or with an onboard law
(SwarmSimulation, below).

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

from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from quad_msgs.msg import RotorSpeeds, SimStatus, WorldUpdate
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage

from quad_common import names
from quad_common.node_main import run_node
from quad_common.parameters import declare_parameters
from quad_common.decimation import Decimator
from quad_common.qos import LATCHED, STREAM, TF
from quad_common.scene import VehicleScene
from quad_common.stamps import set_stamp, stamp_to_nanoseconds
from quad_common.view_copies import ViewCopies
from quad_common.world_updates import world_update_from_msg
from quad_config.fields import ConfigError
from quad_sim.config import (SimNodeConfig, SwarmConfig, build_loop, load_world_file,
                             swarm_world)
from quad_sim.conversions import (fill_clock, fill_odometry, fill_pose, fill_swarm_transforms,
                                  sim_status_msg, swarm_transforms)
from quad_sim.failsafe import FailsafeConfig
from quad_sim.loop import SimMode
from quad_sim.sensors import OdometryNoiseConfig
from quad_sim.simulator import SimulatorError
from quad_sim.swarm_loop import build_swarm_loop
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

    def __init__(self, onboard=None, **node_kwargs):
        """`onboard`: each vehicle's control law inside the step (quad_onboard gives it), for a
        world with vehicles; None: commands come on /cmd_rotor_speeds (offboard)."""
        super().__init__(names.SIM_NODE, **node_kwargs)
        self.config = declare_parameters(self, SimNodeConfig)
        self.wind_config = declare_parameters(self, WindConfig)
        self.noise_config = declare_parameters(self, OdometryNoiseConfig)
        self.failsafe_config = declare_parameters(self, FailsafeConfig)
        self.swarm = None
        world = load_world_file(self.config.world_file)
        if swarm_world(world):
            # Every vehicle under its namespace (SwarmSimulation, below); the rest of this class is
            # the one-vehicle node, unchanged.
            self.swarm = SwarmSimulation(self, world, onboard)
            return
        if onboard is not None:
            raise ConfigError(f'control on board needs a world with "vehicles"; '
                              f'{self.config.world_file or "no world"} has none')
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
        if self.swarm is not None:
            self.swarm.close()
            return
        self._watchdog.cancel()
        if self._pacer is not None:
            self._pacer.cancel()


# -- a swarm: every vehicle of a world with `vehicles` under its namespace --------------------
#
# The simulator node's swarm: every vehicle of a world with `vehicles`, under its namespace.
#
# quad_sim.node's SimulatorNode runs this when its world file has `vehicles` (a one-vehicle world
# keeps the node's own single-vehicle path and global names). For each vehicle cfN
# (quad_common.names.vehicle_topic):
# - /cfN/odom (Odometry, STREAM; child frame cfN) and /cfN/sim/ground_truth: every control period
#   when control is offboard (its controller answers each), at telemetry_rate_hz when it is on
#   board (what a real swarm's radio carries up);
# - /cfN/pose (geometry_msgs/PoseStamped in map, as Crazyswarm2 publishes it) at
#   telemetry_rate_hz;
# - /cfN/sim/status (SimStatus, LATCHED: on every change and every status_period_s) and
#   /cfN/vehicle_description (LATCHED: the YAML of its VehicleParams);
# - offboard: subscribes /cfN/cmd_rotor_speeds (RotorSpeeds, STREAM).
# And for the swarm: /clock, /sim/status (LATCHED: crashed when any vehicle is, naming each),
# /tf (one TFMessage of map -> cfN for every vehicle per publish, at tf_rate_hz), /world_updates
# and ~/reset (every vehicle to its start), as for one vehicle.
#
# Lock-step offboard: publish every vehicle's state at t, wait for every vehicle's command stamped
# t, step them all in one compiled call (quad_sim.swarm), publish again; while one is missing no
# sim time passes and every command_timeout_s the waiting states are published again. Onboard
# (an `onboard` law given to the node: quad_onboard), each vehicle's controller runs inside the
# step: lock-step runs the periods back to back, a few per executor callback so that
# subscriptions (the trajectories) are served between them; real time paces them by the wall
# clock.

# Lock-step onboard: control periods run per executor callback (then the executor serves the
# subscriptions): 5 periods = one 100 Hz telemetry period at 500 Hz control.
ONBOARD_PERIODS_PER_CALLBACK = 5
# [s] the steady timer of lock-step onboard: shorter than any period it runs, so that it is
# due again as soon as the executor is free.
ONBOARD_TICK_S = 1e-4


class SwarmSimulation:
    """The publishers, subscriptions and stepping of a swarm on the simulator node `node`."""

    def __init__(self, node, world, onboard=None):
        self.node = node
        self.swarm_config = declare_parameters(node, SwarmConfig)
        config = node.config
        try:
            self.loop = build_swarm_loop(config, world, node.wind_config, node.noise_config,
                                         node.failsafe_config)
        except SimulatorError as error:
            raise ConfigError(f'vehicles: {error}') from None
        self.onboard = onboard
        self.names = self.loop.names
        count = len(self.loop)
        self._lock_step = config.mode == SimMode.LOCK_STEP.value
        self._clock_msg = Clock()
        self._clock_period_ns = round(1e9 / config.clock_rate_hz)
        self._next_clock_ns = 0
        self._telemetry = Decimator(self.swarm_config.telemetry_rate_hz)
        self._tf_due = Decimator(config.tf_rate_hz)
        self._odom_msgs = [self._odometry(name) for name in self.names]
        self._truth_msgs = [self._odometry(name) for name in self.names]
        self._pose_msgs = [PoseStamped() for _ in self.names]
        for msg in self._pose_msgs:
            msg.header.frame_id = names.MAP_FRAME
        self._tf_msg = swarm_transforms([names.vehicle_frame(name) for name in self.names])
        topic = names.vehicle_topic
        self._odom_pubs = [node.create_publisher(Odometry, topic(n, names.ODOM), STREAM)
                           for n in self.names]
        self._truth_pubs = [node.create_publisher(Odometry, topic(n, names.GROUND_TRUTH), STREAM)
                            for n in self.names]
        self._pose_pubs = [node.create_publisher(PoseStamped, topic(n, names.POSE), STREAM)
                           for n in self.names]
        self._status_pubs = [node.create_publisher(SimStatus, topic(n, names.SIM_STATUS), LATCHED)
                             for n in self.names]
        for name, simulator in zip(self.names, self.loop.swarm.simulators):
            node.create_publisher(String, topic(name, names.VEHICLE_DESCRIPTION), LATCHED).publish(
                String(data=simulator.params.description))
        self._swarm_status_pub = node.create_publisher(SimStatus, names.SIM_STATUS, LATCHED)
        self._clock_pub = node.create_publisher(Clock, names.CLOCK, STREAM)
        self._tf_pub = node.create_publisher(TFMessage, names.TF, TF)
        self._command_subs = []
        if onboard is None:
            self._command_subs = [node.create_subscription(
                RotorSpeeds, topic(name, names.CMD_ROTOR_SPEEDS),
                lambda msg, index=index: self._on_command(index, msg), STREAM)
                for index, name in enumerate(self.names)]
        else:
            onboard.attach(node, self.names, [s.params for s in self.loop.swarm.simulators])
        node.create_subscription(WorldUpdate, names.WORLD_UPDATES, self._on_world_update, STREAM)
        node.create_service(Trigger, '~/reset', self._on_reset)
        self._steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self._started_at = None
        self._awaiting_ns = None             # lock-step offboard: stamp of the states waiting
        self._commands = [None] * count      # this period's commands (offboard)
        self._missing = set()                # vehicles whose command of this period is due
        self._last_offer = 0.0
        self._status_at = -math.inf
        self._command_timeout_s = node.failsafe_config.command_timeout_s
        self._runner = None
        watch_period = min(self._command_timeout_s / 4, config.status_period_s)
        self._watchdog = node.create_timer(watch_period, self._on_watchdog, clock=self._steady)
        if onboard is not None or not config.wait_for_controller:
            self._start()
        else:
            self.loop.note(f'waiting for a controller on every vehicle: subscribers on '
                           f'{topic(self.names[0], names.ODOM)}, ... and publishers on '
                           f'{topic(self.names[0], names.CMD_ROTOR_SPEEDS)}, ...')
        self._publish_statuses(force=True)

    @staticmethod
    def _odometry(name) -> Odometry:
        msg = Odometry()
        msg.header.frame_id = names.MAP_FRAME
        msg.child_frame_id = names.vehicle_frame(name)
        return msg

    # -- start-up and stepping --------------------------------------------------------------

    def _controllers_present(self) -> bool:
        return all(pub.get_subscription_count() > 0 for pub in self._odom_pubs) and all(
            sub.get_publisher_count() > 0 for sub in self._command_subs)

    def _start(self) -> None:
        self._started_at = time.monotonic()
        period_s = self.loop.period_ns * 1e-9
        if not self._lock_step:
            self._runner = self.node.create_timer(
                period_s / self.node.config.real_time_factor, self._on_pace, clock=self._steady)
        elif self.onboard is not None:
            self._runner = self.node.create_timer(ONBOARD_TICK_S, self._on_onboard_tick,
                                                  clock=self._steady)
        self._publish_states(self.loop.measured_rigid_bodies())

    def _publish_states(self, measured) -> None:
        """Publish the states of this period: /clock when due, each vehicle's odometry (every
        period offboard, at the telemetry rate onboard), poses and /tf when due."""
        now_ns = self.loop.time_ns
        if now_ns >= self._next_clock_ns:
            fill_clock(self._clock_msg, now_ns)
            self._clock_pub.publish(self._clock_msg)
            self._next_clock_ns = now_ns + self._clock_period_ns
        telemetry = self._telemetry.due(now_ns)
        if self.onboard is None or telemetry:
            truths = self.loop.swarm.bodies.tolist()
            for msg, pub, body in zip(self._odom_msgs, self._odom_pubs, measured):
                fill_odometry(msg, body, now_ns)
                pub.publish(msg)
            for msg, pub, body in zip(self._truth_msgs, self._truth_pubs, truths):
                fill_odometry(msg, body, now_ns)
                pub.publish(msg)
        if self.onboard is None and self._lock_step:
            self._awaiting_ns = now_ns
            self._missing = set(range(len(self.loop)))
            self._last_offer = time.monotonic()
        if telemetry:
            for msg, pub, body in zip(self._pose_msgs, self._pose_pubs, measured):
                fill_pose(msg, body, now_ns)
                pub.publish(msg)
        if self._tf_due.due(now_ns):
            fill_swarm_transforms(self._tf_msg, measured, now_ns)
            self._tf_pub.publish(self._tf_msg)

    def _advance(self, commands) -> None:
        """One control period of every vehicle, then publish the states."""
        self.loop.advance(commands)
        try:
            self._publish_states(self.loop.measured_rigid_bodies())
            self._publish_statuses()
        except _rclpy.RCLError:
            if self.node.context.ok():
                raise

    def _onboard_period(self) -> None:
        measured = self._measured_for_onboard
        commands = self.onboard.commands(self.loop.time_ns, measured)
        self._advance(commands)

    @property
    def _measured_for_onboard(self) -> list:
        # The true states for the law: the noise and latency of the odometry are applied to what
        # is published (the law on board reads its own estimator, not the radio's stream).
        return self.loop.swarm.bodies.tolist()

    def _on_onboard_tick(self) -> None:
        for _ in range(ONBOARD_PERIODS_PER_CALLBACK):
            self._onboard_period()

    def _on_command(self, index: int, msg: RotorSpeeds) -> None:
        command = msg.rotor_speeds.tolist()
        if not all(math.isfinite(v) for v in command):
            self.loop.reject(index, f'rotor speeds not finite: {command}')
            return
        if not self._lock_step:
            self._commands[index] = command
            return
        stamp_ns = stamp_to_nanoseconds(msg.header.stamp)
        if stamp_ns != self._awaiting_ns or index not in self._missing:
            self.loop.reject(index, f'stamp {stamp_ns * 1e-9:.6f} s, waiting for '
                                    f'{(self._awaiting_ns or 0) * 1e-9:.6f} s')
            return
        self._commands[index] = command
        self._missing.discard(index)
        if self._missing:
            return
        commands, self._commands = self._commands, [None] * len(self.loop)
        self._awaiting_ns = None
        try:
            self._advance(commands)
        except SimulatorError as error:
            self.loop.note(f'step refused: {error}')

    def _on_pace(self) -> None:
        elapsed = time.monotonic() - self._started_at
        due = int(elapsed * self.node.config.real_time_factor * 1e9 // self.loop.period_ns)
        for _ in range(max(0, min(due - self.loop.steps, 10))):
            if self.onboard is not None:
                self._onboard_period()
            else:
                commands, self._commands = self._commands, [None] * len(self.loop)
                self._advance(commands)

    def _on_watchdog(self) -> None:
        now = time.monotonic()
        if self._started_at is None:
            if self._controllers_present():
                self.loop.note('controllers found: starting')
                self._start()
        elif (self._awaiting_ns is not None and self._missing
              and now - self._last_offer > self._command_timeout_s):
            waiting = ', '.join(self.loop.swarm.label(i) for i in sorted(self._missing))
            for index in self._missing:
                self._odom_pubs[index].publish(self._odom_msgs[index])
            self._last_offer = now
            self.loop.note(f'lock-step: waiting for the command of t = '
                           f'{self._awaiting_ns * 1e-9:.3f} s from {waiting}')
        self._publish_statuses(force=now - self._status_at >= self.node.config.status_period_s)

    def _publish_statuses(self, force: bool = False) -> None:
        elapsed = time.monotonic() - self._started_at if self._started_at is not None else 0.0
        changed = False
        for loop, pub in zip(self.loop.loops, self._status_pubs):
            if loop.take_changed() or force:
                pub.publish(sim_status_msg(loop.report(elapsed)))
                changed = True
        if changed:
            self._swarm_status_pub.publish(sim_status_msg(self.loop.report(elapsed)))
            self._status_at = time.monotonic()

    def _on_world_update(self, msg: WorldUpdate) -> None:
        try:
            problem = self.loop.apply_world_update(world_update_from_msg(msg))
        except WorldUpdateError as error:
            problem = str(error)
        if problem:
            self.node.get_logger().warning(f'world update refused: {problem}')
            self.loop.note(f'world update refused: {problem}')
        self._publish_statuses()

    def _on_reset(self, request, response):
        replies = {loop.request_reset() for loop in self.loop.loops}
        response.message = '; '.join(sorted(replies)).replace('vehicle', 'every vehicle', 1)
        response.success = True
        self._publish_statuses(force=True)
        return response

    def close(self) -> None:
        self._watchdog.cancel()
        if self._runner is not None:
            self._runner.cancel()


def main(args=None) -> int:
    return run_node(SimulatorNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
