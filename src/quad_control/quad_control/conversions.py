"""Every message conversion of quad_control: /odom in, /reference, /tracking_error and
/control/status out.

/reference is a nav_msgs/Odometry of the desired state, laid out like /odom (quad_sim
conversions): pose in header.frame_id (`map`), twist in child_frame_id (`base_link`), here the
*desired* body frame R_d: linear = R_d^T v_d, angular = the feed-forward body rates w_d.
Quaternions are x, y, z, w. The `fill_*` functions write into a message the node keeps and
republishes every control period (building a new message costs more than the control law).
"""
from __future__ import annotations

import math
import typing

from nav_msgs.msg import Odometry
from quad_msgs.msg import ControlStatus, TrackingError

from quad_common.cdr import CdrError, odometry_fields
from quad_common.names import BASE_FRAME, MAP_FRAME
from quad_common.stamps import NANOSECONDS_PER_SECOND, nanoseconds_to_stamp
from quad_control.controller import ControlOutput
from quad_control.flat_outputs import FlatOutputs
from quad_control.reference import ControlMode
from quad_control.status import ControlStatusReport
from quad_control.vector3 import (norm, quaternion_from_rotation, rotate, rotate_inverse,
                                  rotation_from_quaternion)
from quad_sim.conversions import MessageError

_STATES = {
    ControlMode.WAITING: ControlStatus.WAITING,
    ControlMode.HOVERING: ControlStatus.HOVERING,
    ControlMode.TRACKING: ControlStatus.TRACKING,
    ControlMode.HOLDING: ControlStatus.HOLDING,
}


def set_stamp(header, stamp_ns: int) -> None:
    """header.stamp = `stamp_ns` [ns], in place (no new Time message)."""
    header.stamp.sec, header.stamp.nanosec = divmod(stamp_ns, NANOSECONDS_PER_SECOND)


# -- /odom ------------------------------------------------------------------------------------

class OdometryMotion(typing.NamedTuple):
    """The controller's view of one /odom message, as tuples of floats."""

    stamp_ns: int                  # [ns] header.stamp
    position: tuple                # [m] (3,) world frame
    velocity: tuple                # [m/s] (3,) world frame (rotated out of the body frame)
    orientation: tuple             # (4,) unit quaternion x, y, z, w, body to world
    angular_velocity: tuple        # [rad/s] (3,) body rates


def motion_from_odometry(msg: Odometry) -> OdometryMotion:
    """The state in an Odometry laid out as quad_sim publishes it (twist in the body frame).

    The same numbers as quad_sim.conversions.state_from_odometry without building numpy arrays
    (~2 us instead of ~30 us per message). MessageError for non-finite values or a zero
    quaternion.
    """
    pose, twist = msg.pose.pose, msg.twist.twist
    p, o = pose.position, pose.orientation
    linear, angular = twist.linear, twist.angular
    stamp = msg.header.stamp
    return _motion(stamp.sec * NANOSECONDS_PER_SECOND + stamp.nanosec, (p.x, p.y, p.z),
                   (o.x, o.y, o.z, o.w), (linear.x, linear.y, linear.z),
                   (angular.x, angular.y, angular.z))


def motion_from_odometry_data(data: bytes, frame_id: str = MAP_FRAME) -> OdometryMotion:
    """motion_from_odometry of a serialized Odometry, read without deserializing it (2 us
    instead of 37 us: quad_common.cdr); MessageError also for a frame other than `frame_id`."""
    try:
        fields = odometry_fields(data)
    except CdrError as error:
        raise MessageError(str(error)) from None
    if fields.frame_id != frame_id:
        raise MessageError(f'odometry frame {fields.frame_id!r} is not {frame_id!r}')
    return _motion(fields.stamp_ns, fields.position, fields.orientation, fields.linear,
                   fields.angular)


def _motion(stamp_ns: int, position, orientation, linear, angular) -> OdometryMotion:
    values = position + orientation + linear + angular
    if not all(map(math.isfinite, values)):
        raise MessageError(f'odometry has non-finite values: {values}')
    x, y, z, w = orientation
    quaternion_norm = math.sqrt(x * x + y * y + z * z + w * w)
    if quaternion_norm < 1e-9:
        raise MessageError('odometry orientation is a zero quaternion')
    scale = 1.0 / quaternion_norm
    unit = (x * scale, y * scale, z * scale, w * scale)
    velocity = rotate(rotation_from_quaternion(unit), tuple(linear))
    return OdometryMotion(stamp_ns, tuple(position), velocity, unit, tuple(angular))


# -- /reference --------------------------------------------------------------------------------

def fill_reference_odometry(msg: Odometry, reference: FlatOutputs, output: ControlOutput,
                            stamp_ns: int) -> None:
    """Write the desired state (reference position and velocity, the controller's R_d and w_d)
    into `msg` at `stamp_ns` [ns]; the frame ids are left as the caller set them."""
    set_stamp(msg.header, stamp_ns)
    pose = msg.pose.pose
    position, orientation = pose.position, pose.orientation
    position.x, position.y, position.z = reference.position
    orientation.x, orientation.y, orientation.z, orientation.w = quaternion_from_rotation(
        output.desired_rotation)
    linear, angular = msg.twist.twist.linear, msg.twist.twist.angular
    linear.x, linear.y, linear.z = rotate_inverse(output.desired_rotation, reference.velocity)
    angular.x, angular.y, angular.z = output.desired_angular_velocity


def reference_odometry(reference: FlatOutputs, output: ControlOutput, stamp_ns: int,
                       frame_id: str = MAP_FRAME, child_frame_id: str = BASE_FRAME) -> Odometry:
    """A new /reference message (see fill_reference_odometry)."""
    msg = Odometry()
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    fill_reference_odometry(msg, reference, output, stamp_ns)
    return msg


# -- /tracking_error ---------------------------------------------------------------------------

def fill_tracking_error(msg: TrackingError, output: ControlOutput, stamp_ns: int) -> None:
    """Write the errors of one control step (actual minus desired) into `msg` at `stamp_ns`."""
    set_stamp(msg.header, stamp_ns)
    for field, value in ((msg.position_error, output.position_error),
                         (msg.velocity_error, output.velocity_error),
                         (msg.attitude_error, output.attitude_error),
                         (msg.angular_velocity_error, output.angular_velocity_error)):
        field.x, field.y, field.z = value
    msg.position_error_norm = norm(output.position_error)


def tracking_error_msg(output: ControlOutput, stamp_ns: int,
                       frame_id: str = MAP_FRAME) -> TrackingError:
    """A new /tracking_error message (see fill_tracking_error)."""
    msg = TrackingError()
    msg.header.frame_id = frame_id
    fill_tracking_error(msg, output, stamp_ns)
    return msg


# -- /control/status ---------------------------------------------------------------------------

def control_status_msg(report: ControlStatusReport, frame_id: str = MAP_FRAME) -> ControlStatus:
    """The ControlStatus of a report, stamped with its sim time."""
    msg = ControlStatus()
    msg.header.frame_id = frame_id
    msg.header.stamp = nanoseconds_to_stamp(max(round(report.time * NANOSECONDS_PER_SECOND), 0))
    msg.state = _STATES[report.mode]
    msg.message = report.message
    for name in ('trajectory_start_s', 'trajectory_end_s', 'position_error_norm',
                 'position_error_rms', 'position_error_max'):
        value = float(getattr(report, name))
        setattr(msg, name, value if math.isfinite(value) else 0.0)
    msg.commands = report.commands
    msg.saturated_commands = report.saturated_commands
    return msg
