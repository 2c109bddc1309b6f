"""Every message conversion of quad_control: /reference, /tracking_error and /control/status out
(/odom comes in through quad_common.odometry, /trajectory through quad_common.trajectories).

/reference is a nav_msgs/Odometry of the desired state, laid out like /odom (quad_sim
conversions): pose in header.frame_id (`map`), twist in child_frame_id (`base_link`), here the
*desired* body frame R_d: linear = R_d^T v_d, angular = the feed-forward body rates w_d.
Quaternions are x, y, z, w. The `fill_*` functions write into a message the node keeps and
republishes every control period (building a new message costs more than the control law).
"""
from __future__ import annotations

import math

from nav_msgs.msg import Odometry
from quad_msgs.msg import ControlStatus, TrackingError

from quad_common.names import BASE_FRAME, MAP_FRAME
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.stamps import NANOSECONDS_PER_SECOND, set_stamp
from quad_control.controller import ControlOutput
from quad_control.reference import ControlMode
from quad_control.status import ControlStatusReport
from quad_model.flat_outputs import FlatOutputs
from quad_model.rotations import quaternion_from_rotation
from quad_model.vector3 import norm, rotate_inverse

_STATES = {
    ControlMode.WAITING: ControlStatus.WAITING,
    ControlMode.HOVERING: ControlStatus.HOVERING,
    ControlMode.TRACKING: ControlStatus.TRACKING,
    ControlMode.HOLDING: ControlStatus.HOLDING,
    ControlMode.FAULT: ControlStatus.FAULT,
}


# -- /reference --------------------------------------------------------------------------------

def fill_reference_odometry(msg: Odometry, reference: FlatOutputs, output: ControlOutput,
                            stamp_ns: int) -> None:
    """Write the desired state (reference position and velocity, the controller's R_d and w_d)
    into `msg` at `stamp_ns` [ns]; the frame ids are left as the caller set them."""
    set_stamp(msg.header.stamp, stamp_ns)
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
    set_stamp(msg.header.stamp, stamp_ns)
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
                 'position_error_rms', 'position_error_max', 'accepted_start_s'):
        value = float(getattr(report, name))
        setattr(msg, name, value if math.isfinite(value) else 0.0)
    msg.commands = report.commands
    msg.saturated_commands = report.saturated_commands
    set_stamp(msg.trajectory_stamp, report.trajectory_stamp_ns)
    msg.dropped_trajectories = report.dropped_trajectories
    set_stamp(msg.last_dropped_stamp, report.last_dropped_stamp_ns)
    set_stamp(msg.accepted_stamp, report.accepted_stamp_ns)
    return msg
