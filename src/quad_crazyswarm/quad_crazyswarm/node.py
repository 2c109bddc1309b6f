"""The crazyflie_server node of `quad-fly --crazyswarm2`: what Crazyswarm2's crazyflie_py
finds and talks to, served by simulated Crazyflies (quad_crazyswarm.vehicle).

- Parameters: every entry of the crazyflies.yaml (`robots.<name>.uri`,
  `robots.<name>.initial_position`, ...), and the firmware parameters crazyflie_py lists and sets,
  `<name>.params.<group>.<name>` and `all.params.<group>.<name>` (the yaml's firmware_params and
  FIRMWARE_PARAMETERS; a set of `all.params.X` sets it on every vehicle). list, describe, get
  and set parameters are rclpy's own services.
- Per vehicle, and the same under all/: the services emergency, takeoff, land, go_to,
  upload_trajectory, start_trajectory, notify_setpoints_stop and arm, the subscriptions
  cmd_full_state and cmd_position; per vehicle the publications pose and status, and /tf
  (the reference frame to the vehicle's name).
- The swarm is stepped on a timer, so that its clock keeps up with the wall clock times
  `realtime_factor` (crazyflie_py's TimeHelper sleeps on wall time).
"""
from __future__ import annotations

import collections
import functools
import math
import time

from crazyflie_interfaces.msg import FullState, Position, Status
from crazyflie_interfaces.srv import (Arm, GoTo, Land, NotifySetpointsStop, StartTrajectory,
                                      Takeoff, UploadTrajectory)
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from std_srvs.srv import Empty
from tf2_msgs.msg import TFMessage

from quad_common import qos
from quad_crazyflie.commander import CommandRefused
from quad_crazyflie.memory import TrajectoryMemoryError
from quad_crazyswarm import conversions
from quad_crazyswarm.config import Swarm as SwarmConfig
from quad_crazyswarm.vehicle import Swarm

NODE_NAME = 'crazyflie_server'
BROADCAST = 'all'
# Firmware parameters every simulated vehicle has besides the yaml's firmware_params (their
# firmware defaults): those Crazyswarm2's examples and crazyflie_py set (usd.logging: figure8.py,
# multi_trajectory.py; led.bitmask: set_param.py; hlCommander.groupmask: setGroupMask). They are
# kept and listed; the simulation acts on the group mask only (the commander's).
GROUP_MASK = 'hlCommander.groupmask'
FIRMWARE_PARAMETERS = {'usd.logging': 0, 'commander.enHighLevel': 1, 'led.bitmask': 0,
                       GROUP_MASK: 0}
# [s] the swarm's stepping timer (the commander's 100 Hz).
STEP_PERIOD_S = 0.01
# [s] the most sim time one timer call steps: a slow machine falls behind the wall clock (and
# is warned of) rather than blocking the services for long.
MAX_CATCH_UP_S = 0.1
# [s] a lag behind the wall clock beyond which the server warns that it is slower than real
# time (commands still take effect at their wall-clock time: the swarm catches up first).
LAG_WARNING_S = 0.25
# Commands kept for a look back (the tests), bounded for a server that runs for hours.
COMMANDS_KEPT = 10000


def _group_mask(value, name: str) -> int:
    """The firmware's group mask: an 8-bit integer."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 255:
        raise ValueError(f'{name} must be an integer in 0..255 (8 group bits), got {value!r}')
    return value


class CrazyflieServerNode(Node):
    """The simulated swarm behind a crazyflie_server (see the module docstring)."""

    def __init__(self, swarm: SwarmConfig, realtime_factor: float = 1.0, recorder=None,
                 context=None):
        if not (math.isfinite(realtime_factor) and realtime_factor > 0):
            raise ValueError(f'realtime_factor must be a finite number > 0, got '
                             f'{realtime_factor!r}')
        super().__init__(NODE_NAME, context=context)
        self.config = swarm
        self.robots = {robot.name: robot for robot in swarm.robots}
        self.swarm = Swarm(swarm.robots)
        self.realtime_factor = realtime_factor
        # (vehicle, what was refused and why) of the last refusals, for the log and the tests
        self.refused = collections.deque(maxlen=COMMANDS_KEPT)
        # (sim time [s], vehicle, service, request) of the last commands carried out
        self.commands = collections.deque(maxlen=COMMANDS_KEPT)
        self._declare_parameters()
        # Each vehicle's services before all/'s: crazyflie_py waits for all/'s, then lists the
        # services to find the vehicles.
        for name in self.robots:
            self._serve(name, [name])
        self._serve(BROADCAST, list(self.robots))
        self._poses = {name: self.create_publisher(PoseStamped, f'{name}/pose', qos.STREAM)
                       for name in self.robots}
        self._statuses = {name: self.create_publisher(Status, f'{name}/status', qos.STREAM)
                          for name in self.robots}
        self._tf = self.create_publisher(TFMessage, '/tf', qos.TF)
        self._next_pose_s = self._next_status_s = 0.0
        self._lag_warned = False
        self._start = time.monotonic()
        self._timer = self.create_timer(STEP_PERIOD_S, self._tick)
        self.recorder = recorder(self) if recorder is not None else None
        self.get_logger().info(
            f'serving {", ".join(self.robots)} (crazyflie preset, the firmware\'s high-level '
            f'commander on board), {realtime_factor:g}x real time')

    # --- parameters ---------------------------------------------------------------------

    def _declare_parameters(self) -> None:
        for name, value in self.config.parameters.items():
            self.declare_parameter(name, value)
        firmware = dict(FIRMWARE_PARAMETERS, **self.config.all_firmware_params)
        for name, value in firmware.items():
            self.declare_parameter(f'{BROADCAST}.params.{name}', value)
        for robot in self.config.robots:
            values = dict(firmware, **robot.firmware_params)
            for name, value in values.items():
                self.declare_parameter(f'{robot.name}.params.{name}', value)
            self.swarm.vehicles[robot.name].commander.group_mask = _group_mask(
                values[GROUP_MASK], f'{robot.name}.params.{GROUP_MASK}')
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        for parameter in parameters:
            if '.params.' not in parameter.name:
                return SetParametersResult(
                    successful=False, reason=f'{parameter.name} is read from the '
                    'crazyflies.yaml at start-up; only firmware parameters (<name>.params.*, '
                    'all.params.*) can be set')
            if parameter.name.endswith('.params.' + GROUP_MASK):
                try:
                    _group_mask(parameter.value, parameter.name)
                except ValueError as error:
                    return SetParametersResult(successful=False, reason=str(error))
        for parameter in parameters:
            self.get_logger().info(f'firmware parameter {parameter.name} := {parameter.value}')
            owner, _, name = parameter.name.partition('.params.')
            if name == GROUP_MASK:
                names = list(self.robots) if owner == BROADCAST else [owner]
                for vehicle in names:
                    self.swarm.vehicles[vehicle].commander.group_mask = int(parameter.value)
        return SetParametersResult(successful=True)

    # --- services and subscriptions -----------------------------------------------------

    def _serve(self, prefix: str, names: list) -> None:
        handlers = ((Empty, 'emergency', self._emergency), (Takeoff, 'takeoff', self._takeoff),
                    (Land, 'land', self._land), (GoTo, 'go_to', self._go_to),
                    (UploadTrajectory, 'upload_trajectory', self._upload),
                    (StartTrajectory, 'start_trajectory', self._start_trajectory),
                    (NotifySetpointsStop, 'notify_setpoints_stop', self._notify_stop),
                    (Arm, 'arm', self._arm))
        for service_type, service, handler in handlers:
            self.create_service(service_type, f'{prefix}/{service}',
                                functools.partial(self._call, handler, names, service))
        self.create_subscription(FullState, f'{prefix}/cmd_full_state', functools.partial(
            self._stream, conversions.full_state_point, names, 'cmd_full_state'), 10)
        self.create_subscription(Position, f'{prefix}/cmd_position', functools.partial(
            self._stream, conversions.position_point, names, 'cmd_position'), 10)

    def _call(self, handler, names, service, request, response):
        """Run a command on each addressed vehicle; a refused one is logged, never raised (the
        firmware answers an error code; these services have no field to carry it)."""
        self.get_logger().info(f'{service} for {", ".join(names)}')
        self._catch_up()
        for name in names:
            vehicle = self.swarm.vehicles[name]
            try:
                handler(vehicle, request)
                self.commands.append((vehicle.time_s, name, service, request))
            except (CommandRefused, TrajectoryMemoryError, ValueError) as error:
                self._refuse(name, f'{service}: {error}')
            vehicle.refresh()
        return response

    def _refuse(self, name: str, text: str) -> None:
        self.refused.append((name, text))
        self.get_logger().warning(f'[{name}] {text}')

    def _emergency(self, vehicle, request) -> None:
        vehicle.emergency()

    def _takeoff(self, vehicle, request) -> None:
        vehicle.commander.takeoff(request.height, conversions.seconds(request.duration),
                                  vehicle.time_s, group_mask=request.group_mask)

    def _land(self, vehicle, request) -> None:
        vehicle.commander.land(request.height, conversions.seconds(request.duration),
                               vehicle.time_s, group_mask=request.group_mask)

    def _go_to(self, vehicle, request) -> None:
        goal = request.goal
        vehicle.commander.go_to((goal.x, goal.y, goal.z), request.yaw,
                                conversions.seconds(request.duration), vehicle.time_s,
                                relative=request.relative, group_mask=request.group_mask)

    def _upload(self, vehicle, request) -> None:
        vehicle.commander.upload_trajectory(request.trajectory_id, request.piece_offset,
                                            conversions.pieces_of(request.pieces))

    def _start_trajectory(self, vehicle, request) -> None:
        vehicle.commander.start_trajectory(
            request.trajectory_id, vehicle.time_s, timescale=request.timescale,
            reversed=request.reversed, relative=request.relative,
            group_mask=request.group_mask)

    def _notify_stop(self, vehicle, request) -> None:
        vehicle.commander.notify_setpoints_stop(vehicle.estimate())

    def _arm(self, vehicle, request) -> None:
        vehicle.armed = bool(request.arm)

    def _stream(self, convert, names, topic, msg) -> None:
        try:
            point = convert(msg)
        except (CommandRefused, ValueError) as error:
            for name in names:
                self._refuse(name, f'{topic}: {error}')
            return
        self._catch_up()
        for name in names:
            self.swarm.vehicles[name].commander.stream(point)
            self.swarm.vehicles[name].refresh()

    # --- stepping and publishing --------------------------------------------------------

    def _wall_time_s(self) -> float:
        """[s] where the swarm's clock should be: the wall clock since the start, scaled."""
        return (time.monotonic() - self._start) * self.realtime_factor

    def _catch_up(self) -> None:
        """Step the swarm to the wall clock before a command, so that it takes effect when it
        came even when the stepping lags (a loaded machine)."""
        self.swarm.advance_to(self._wall_time_s())

    def _tick(self) -> None:
        target = self._wall_time_s()
        now = self.swarm.time_s
        if target - now > LAG_WARNING_S and not self._lag_warned:
            self._lag_warned = True
            self.get_logger().warning(
                f'the simulation is {target - now:.2f} s behind the wall clock: this machine '
                'runs it slower than real time (a command makes it catch up first)')
        self.swarm.advance_to(min(target, now + MAX_CATCH_UP_S))
        self._publish()

    def _publish(self) -> None:
        now = self.swarm.time_s
        stamp = self.get_clock().now().to_msg()
        if self.config.pose_rate_hz > 0 and now >= self._next_pose_s:
            self._next_pose_s = now + 1.0 / self.config.pose_rate_hz
            transforms = []
            for name, vehicle in self.swarm.vehicles.items():
                state, frame = vehicle.state(), self.robots[name].frame
                self._poses[name].publish(conversions.pose_message(frame, stamp, state))
                transforms.append(conversions.transform_message(frame, name, stamp, state))
            self._tf.publish(TFMessage(transforms=transforms))
        if self.config.status_rate_hz > 0 and now >= self._next_status_s:
            self._next_status_s = now + 1.0 / self.config.status_rate_hz
            for name, vehicle in self.swarm.vehicles.items():
                self._statuses[name].publish(conversions.status_message(
                    name, stamp, vehicle.armed, vehicle.flying, vehicle.locked))

    def close(self) -> None:
        """Finish the recording (run_node calls this on shutdown)."""
        if self.recorder is not None:
            self.recorder.close()
            counts = self.recorder.counts()
            self.get_logger().info(f'closed the bag {self.recorder.path}: '
                                   f'{sum(counts.values())} messages on {len(counts)} topics')
            self.recorder = None
