"""The quad_control node: the SE3 controller on the ROS graph (console script
quad-controller-node).

Subscribes /trajectory (quad_msgs/PolynomialTrajectory, LATCHED) and /odom (STREAM). For every
odometry message, at its stamp t (sim time):

1. the reference at t (quad_control.reference: hover at the first position seen until a
   trajectory starts at its header stamp, its switch time; then the trajectory at t - start,
   then its end point; a newer trajectory takes over at its own switch time);
2. the control law; /cmd_rotor_speeds stamped t is published *first*, because in lock-step the
   simulator waits for exactly that stamp and steps while this node finishes;
3. /reference (nav_msgs/Odometry of the desired state) and /tracking_error, both stamped t,
   while anyone subscribes to them (a recorder, a viewer: nobody's are not even converted);
4. /reference_marker (quad_common.scene), the reference position for viewers, decimated to
   reference_marker_rate_hz of sim time, and the copies of /cmd_rotor_speeds, /reference and
   /tracking_error for viewers (quad_common.view_copies: /_view/..., view_rate_hz);
5. /control/status (LATCHED): WAITING at start-up, then on every state change, on every received
   or rejected trajectory, and every status_period_s of sim time, with the RMS and maximum of
   the position error over the current trajectory from its start to its end (before any
   trajectory: over the hover; while holding the end: the figures of the finished trajectory).

A trajectory that comes after its switch time while the vehicle is moving, or that does not
start where the reference is at its switch time (switch_tolerance_m, switch_tolerance_mps), is
dropped: counted in the status with its stamp, and the one in force goes on (at rest, a late one
starts on arrival, unless the vehicle is on it already within the switch tolerances: a controller
restarted mid-flight that commanded before the latched trajectory in force came joins it where
the vehicle flies it). A malformed trajectory is rejected with a warning in the status and the
previous one is kept; a malformed odometry message gets no command (the simulator's timeout
then reports it) and a warning in the status. Per-message work reuses prebuilt messages and logs
nothing.

A swarm: with `vehicles` (cf1, cf2, ...) the node serves each namespace with a law of its own
(one VehicleControl each, the same compiled law): /cf1/odom in, /cf1/cmd_rotor_speeds,
/cf1/reference, /cf1/tracking_error and /cf1/control/status out, /cf1/trajectory and
/cf1/vehicle_description checked per vehicle, the body frame named as the vehicle ('cf1'). Each
odometry is answered on arrival, as for one vehicle, so the lock-step simulator gets every
command as soon as it is computed. /reference_marker is the one vehicle's only.

The vehicle: the rotors are commanded only once /vehicle_description (the simulator's vehicle,
latched) has come and equals this node's `vehicle`; on a mismatch the node commands nothing,
its status is FAULT and names every field that differs.
"""
from __future__ import annotations

import math

from nav_msgs.msg import Odometry
from quad_msgs.msg import ControlStatus, PolynomialTrajectory, RotorSpeeds, TrackingError
from rclpy.node import Node
from std_msgs.msg import String

from quad_common import names
from quad_common.node_main import run_node
from quad_common.odometry import OdometryError, decode_odometry
from quad_common.parameters import declare_parameters
from quad_common.qos import LATCHED, STREAM
from quad_common.scene import ReferenceMarkerPublisher
from quad_common.stamps import set_stamp, stamp_to_nanoseconds
from quad_common.trajectories import TrajectoryMessageError, trajectory_from_msg
from quad_common.view_copies import ViewCopies
from quad_common.vehicle_description import VehicleCheck
from quad_control.config import ControllerGains, ControllerNodeConfig
from quad_control.controller import SE3Controller
from quad_control.conversions import (control_status_msg, fill_reference_odometry,
                                      fill_tracking_error)
from quad_control.reference import ControlMode, ReferenceSchedule
from quad_control.status import ControlStatusReport, TrackingStatistics
from quad_model.vector3 import norm
from quad_model.vehicle import load_vehicle

_MODE_TEXT = {
    ControlMode.WAITING: 'waiting for odometry',
    ControlMode.HOVERING: 'no trajectory: hovering at the first position seen',
    ControlMode.TRACKING: 'tracking the trajectory',
    ControlMode.HOLDING: 'trajectory ended: holding its final point',
}
_AWAITING_VEHICLE = ('waiting for {} (the simulated vehicle) before commanding the rotors')


class ControllerNode(Node):
    """quad_control: see the module docstring. One VehicleControl per vehicle it serves: the
    one vehicle of global topics (`vehicles` empty), or each namespace of `vehicles`."""

    def __init__(self, **node_kwargs):
        super().__init__(names.CONTROLLER_NODE, **node_kwargs)
        self.gains = declare_parameters(self, ControllerGains)
        self.config = declare_parameters(self, ControllerNodeConfig)
        self.vehicles = [VehicleControl(self, name, load_vehicle(spec))
                         for name, spec in self.config.served_vehicles()]

    def __getattr__(self, name):
        # A one-vehicle node reads as that vehicle's controller (its counters, schedule, law).
        vehicles = self.__dict__.get('vehicles')
        if vehicles is not None and len(vehicles) == 1:
            return getattr(vehicles[0], name)
        raise AttributeError(name)


class VehicleControl:
    """One vehicle's controller on the node: its law, reference schedule, topics and status."""

    def __init__(self, node: Node, vehicle, params):
        self.node = node
        self.vehicle = vehicle
        self.config = node.config
        self.controller = SE3Controller(params, node.gains)
        # The vehicle's body frame: base_link for the one vehicle, its name in a swarm.
        self.body_frame = (self.config.base_frame if vehicle is None
                           else names.vehicle_frame(vehicle))
        self.vehicle_check = VehicleCheck(self.controller.params)
        self.schedule = ReferenceSchedule()
        self.statistics = TrackingStatistics()
        self.commands = 0
        self.saturated_commands = 0
        self.late_trajectories = 0  # received after their start stamp, at rest
        self.dropped_trajectories = 0  # late while moving, or not starting at the reference
        self._last_dropped_ns = 0
        self._accepted = None  # the ScheduledTrajectory last accepted
        self._time_ns = 0
        self._motion = None  # the last odometry commanded for
        self._generation = 0
        self._mode = ControlMode.WAITING
        self._message = _MODE_TEXT[ControlMode.WAITING]
        self._odometry_error = ''
        self._latest_error = 0.0
        self._status_due_ns = 0
        self._status_period_ns = round(self.config.status_period_s * 1e9)
        self._build_messages()
        topic = self.topic
        self._command_pub = node.create_publisher(RotorSpeeds, topic(names.CMD_ROTOR_SPEEDS),
                                                  STREAM)
        self._reference_pub = node.create_publisher(Odometry, topic(names.REFERENCE), STREAM)
        self._error_pub = node.create_publisher(TrackingError, topic(names.TRACKING_ERROR),
                                                STREAM)
        self._status_pub = node.create_publisher(ControlStatus, topic(names.CONTROL_STATUS),
                                                 LATCHED)
        # What viewers draw of the reference: the one vehicle's (a swarm's viewer draws each
        # vehicle's /cfN/reference).
        self._reference_marker = ReferenceMarkerPublisher(
            node, self.controller.params,
            self.config.reference_marker_rate_hz if vehicle is None else 0.0,
            self.config.map_frame)
        self._view = ViewCopies(node, self.config.view_rate_hz, {
            topic(names.CMD_ROTOR_SPEEDS): RotorSpeeds, topic(names.REFERENCE): Odometry,
            topic(names.TRACKING_ERROR): TrackingError})
        node.create_subscription(PolynomialTrajectory, topic(names.TRAJECTORY),
                                 self._on_trajectory, LATCHED)
        node.create_subscription(String, topic(names.VEHICLE_DESCRIPTION), self._on_vehicle,
                                 LATCHED)
        # Raw: the fields are read from the bytes (quad_common.odometry, 2 us) instead of
        # deserializing a whole Odometry (37 us) on the critical path of every step.
        node.create_subscription(Odometry, topic(names.ODOM), self._on_odometry, STREAM,
                                 raw=True)
        self._publish_status()

    def topic(self, topic: str) -> str:
        """`topic` of this vehicle: under its namespace, global for the one vehicle (None)."""
        return names.vehicle_topic(self.vehicle, topic)

    def _build_messages(self) -> None:
        """The per-step messages, built once and refilled (frame ids never change)."""
        self._command_msg = RotorSpeeds()
        self._command_msg.header.frame_id = self.body_frame
        self._reference_msg = Odometry()
        self._reference_msg.header.frame_id = self.config.map_frame
        self._reference_msg.child_frame_id = self.body_frame
        self._error_msg = TrackingError()
        self._error_msg.header.frame_id = self.config.map_frame

    # -- callbacks ------------------------------------------------------------------------------

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        frame = msg.header.frame_id
        try:
            if frame not in ('', self.config.map_frame):
                raise TrajectoryMessageError(
                    f'trajectory frame {frame!r} is not the map frame {self.config.map_frame!r}')
            trajectory = trajectory_from_msg(msg)
        except TrajectoryMessageError as error:
            self._message = f'rejected a trajectory, keeping the previous one: {error}'
            self.node.get_logger().warning(self._message)
        else:
            self._schedule_trajectory(trajectory, stamp_to_nanoseconds(msg.header.stamp))
        self._publish_status()

    def _schedule_trajectory(self, trajectory, stamp_ns: int) -> None:
        """Schedule from its stamp, the switch time; drop one that comes after it while the
        vehicle is moving, or that does not start where the reference is then."""
        start = stamp_ns * 1e-9
        late = self._time_ns * 1e-9 - start
        moving = self.schedule.mode == ControlMode.TRACKING
        if self.commands and late > 0.0 and moving:
            self._drop(stamp_ns, f'it came {late:.3f} s after its switch time')
            return
        problem = self._discontinuity(trajectory, start)
        if problem:
            self._drop(stamp_ns, problem)
            return
        joined = self.commands and late > 0.0 and self._on_it_now(trajectory, start)
        if self.commands and late > 0.0 and not joined:
            # At rest, a late trajectory starts from its beginning on arrival: joining it
            # part-way would make the reference jump to where it is by now.
            start = self._time_ns * 1e-9
        scheduled = self._accepted = self.schedule.submit(trajectory, start, stamp_ns)
        self._message = (f'trajectory received: {trajectory.num_segments} segments, '
                         f'{trajectory.duration:.3f} s from t = {scheduled.start_time:.3f} s')
        if joined:
            self._message += ' (joined in flight: the vehicle is on it)'
        elif self.commands and late > 0.0:
            self.late_trajectories += 1
            self._message += f' ({late:.3f} s late: started on arrival)'
            self.node.get_logger().warning(self._message)

    def _on_it_now(self, trajectory, start: float) -> bool:
        """Whether the vehicle is on `trajectory` (from `start` [s]) now, within the switch
        tolerances: a controller started mid-flight (quad-fly restarts one that died) may
        command a hover before the latched trajectory in force reaches it; it then joins that
        trajectory where the vehicle flies it, instead of starting it again."""
        if self._motion is None:
            return False
        t = min(max(self._time_ns * 1e-9 - start, 0.0), trajectory.duration)
        position, velocity = trajectory.evaluate(t, 0)[:3], trajectory.evaluate(t, 1)[:3]
        return (math.dist(position, self._motion.position) <= self.config.switch_tolerance_m
                and math.dist(velocity, self._motion.velocity) <= self.config.switch_tolerance_mps)

    def _discontinuity(self, trajectory, start: float) -> str:
        """Why a trajectory does not take over smoothly at `start` [s] ('' when it does)."""
        reference = self.schedule.trajectories.reference_at(start)
        if reference is None:
            return ''  # from the hover: it starts where the planner saw the vehicle
        state = trajectory.evaluate(0.0, 0)[:3], trajectory.evaluate(0.0, 1)[:3]
        position = math.dist(state[0], reference.position)
        speed = math.dist(state[1], reference.velocity)
        if (position <= self.config.switch_tolerance_m
                and speed <= self.config.switch_tolerance_mps):
            return ''
        return (f'it starts {position:.3f} m and {speed:.3f} m/s from the reference at its '
                f'switch time {start:.3f} s')

    def _drop(self, stamp_ns: int, why: str) -> None:
        self.dropped_trajectories += 1
        self._last_dropped_ns = stamp_ns
        self._message = f'dropped the trajectory of switch time {stamp_ns * 1e-9:.3f} s: {why}; ' \
            'the one in force goes on'
        self.node.get_logger().warning(self._message)

    def _on_vehicle(self, msg: String) -> None:
        problem = self.vehicle_check.update(msg.data)
        if problem:
            self.node.get_logger().error(f'refusing to fly: {problem}')
            self._hold_off(ControlMode.FAULT, f'refusing to fly: {problem}')

    def _cleared_to_fly(self) -> bool:
        """Whether the rotors may be commanded: the simulated vehicle is this one."""
        check = self.vehicle_check
        if check.problem:
            return False
        if not check.received and self.config.require_vehicle_description:
            self._hold_off(ControlMode.WAITING,
                           _AWAITING_VEHICLE.format(self.topic(names.VEHICLE_DESCRIPTION)))
            return False
        return True

    def _hold_off(self, mode: ControlMode, message: str) -> None:
        """Command nothing and say why (a status when the reason changes)."""
        if (mode, message) != (self._mode, self._message):
            self._mode, self._message = mode, message
            self._publish_status()

    def _on_odometry(self, data: bytes) -> None:
        try:
            self._control(data)
        except Exception:
            # SIGINT/SIGTERM can shut the context down in the middle of this callback; its next
            # publish then fails, which is the shutdown, not an error worth a traceback.
            if self.node.context.ok():
                raise

    def _control(self, data: bytes) -> None:
        if not self._cleared_to_fly():
            return
        try:
            motion = decode_odometry(data, self.config.map_frame)
        except OdometryError as error:
            self._reject_odometry(str(error))
            return
        stamp_ns = motion.stamp_ns
        self._motion = motion
        reference = self.schedule.reference_at(stamp_ns * 1e-9, motion.position,
                                               motion.orientation)
        # The stateful step (integral action) at the odometry's time.
        output = self.controller.compute_motion(motion.position, motion.velocity,
                                                motion.orientation, motion.angular_velocity,
                                                reference, stamp_ns * 1e-9)
        command = self._command_msg
        set_stamp(command.header.stamp, stamp_ns)
        command.rotor_speeds = output.rotor_speeds
        self._command_pub.publish(command)
        # The simulator can step now; the rest only reports, and only to whoever listens: with
        # nobody subscribed (no recorder, no viewer) a volatile stream's message is dropped by
        # the middleware anyway, after its conversion and a publish (~25-45 us each); a
        # subscriber count costs ~2 us (as for quad_common.view_copies).
        view = self._view.due(stamp_ns)
        if view or self._reference_pub.get_subscription_count():
            fill_reference_odometry(self._reference_msg, reference, output, stamp_ns)
            self._reference_pub.publish(self._reference_msg)
        if view or self._error_pub.get_subscription_count():
            fill_tracking_error(self._error_msg, output, stamp_ns)
            self._error_pub.publish(self._error_msg)
        self._reference_marker.update(stamp_ns, reference.position)
        if view:
            self._view.publish(self.topic(names.CMD_ROTOR_SPEEDS), command)
            self._view.publish(self.topic(names.REFERENCE), self._reference_msg)
            self._view.publish(self.topic(names.TRACKING_ERROR), self._error_msg)
        self._account(stamp_ns, output.saturated, norm(output.position_error))

    # -- status ---------------------------------------------------------------------------------

    def _account(self, stamp_ns: int, saturated: bool, error_norm: float) -> None:
        """Counters and statistics of one command; status on a change or when due."""
        self._time_ns = stamp_ns
        self.commands += 1
        self.saturated_commands += saturated
        changed = False
        if self.schedule.generation != self._generation:
            self._generation = self.schedule.generation
            self.statistics.reset()
            changed = True
        self._latest_error = error_norm
        if self.schedule.mode != ControlMode.HOLDING:
            # After the end the figures stay those of the trajectory itself.
            self.statistics.add(error_norm)
        if self.schedule.mode != self._mode:
            self._mode = self.schedule.mode
            self._message = _MODE_TEXT[self._mode]
            changed = True
        if changed or stamp_ns >= self._status_due_ns:
            self._publish_status()

    def _reject_odometry(self, error: str) -> None:
        """Warn (log and status) when the reason changes, not for every bad message."""
        if error != self._odometry_error:
            self._odometry_error = error
            self._message = f'no command for an odometry message: {error}'
            self.node.get_logger().warning(self._message)
            self._publish_status()

    def status_report(self) -> ControlStatusReport:
        active = self.schedule.active
        return ControlStatusReport(
            time=self._time_ns * 1e-9, mode=self._mode, message=self._message,
            trajectory_stamp_ns=active.stamp_ns if active else 0,
            trajectory_start_s=active.start_time if active else 0.0,
            trajectory_end_s=active.end_time if active else 0.0,
            position_error_norm=self._latest_error,
            position_error_rms=self.statistics.rms, position_error_max=self.statistics.maximum,
            commands=self.commands, saturated_commands=self.saturated_commands,
            dropped_trajectories=self.dropped_trajectories,
            last_dropped_stamp_ns=self._last_dropped_ns,
            accepted_stamp_ns=self._accepted.stamp_ns if self._accepted else 0,
            accepted_start_s=self._accepted.start_time if self._accepted else 0.0)

    def _publish_status(self) -> None:
        self._status_pub.publish(control_status_msg(self.status_report(), self.config.map_frame))
        self._status_due_ns = self._time_ns + self._status_period_ns


def main(args=None) -> int:
    return run_node(ControllerNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
