"""Messages of the crazyflie_server (crazyflie_interfaces, geometry_msgs, tf2_msgs) to and from
the cores' types: the one module of the package that knows the message layouts."""
from __future__ import annotations

import math

import numpy as np
from crazyflie_interfaces.msg import Status
from geometry_msgs.msg import PoseStamped, TransformStamped

from quad_crazyflie.commander import streaming_point
from quad_crazyflie.memory import POLY4D_COEFFICIENTS, Poly4dPieces, TrajectoryMemoryError
from quad_crazyflie.pptraj import TrajectoryPoint
from quad_model.rotations import heading_of

# [V] the battery voltage reported: the simulator has no battery, so a charged one (4.2 V, a
# LiPo cell's full charge, above Crazyswarm2's warning level of 3.8 V).
BATTERY_VOLTAGE_V = 4.2


def seconds(duration) -> float:
    """[s] of a builtin_interfaces/Duration."""
    return duration.sec + duration.nanosec * 1e-9


def _axis(values, name: str, index: int) -> list:
    values = list(values)
    if len(values) > POLY4D_COEFFICIENTS:
        raise TrajectoryMemoryError(f'piece {index}: {name} has {len(values)} coefficients, a '
                                    f'poly4d piece at most {POLY4D_COEFFICIENTS}')
    return values + [0.0] * (POLY4D_COEFFICIENTS - len(values))


def pieces_of(messages) -> Poly4dPieces:
    """The poly4d pieces of UploadTrajectory's TrajectoryPolynomialPiece list (each axis's
    coefficients lowest order first, padded with zeros to 8)."""
    if not messages:
        raise TrajectoryMemoryError('an upload needs at least one piece')
    coefficients = [[_axis(getattr(piece, f'poly_{axis}'), f'poly_{axis}', index)
                     for axis in ('x', 'y', 'z', 'yaw')] for index, piece in enumerate(messages)]
    return Poly4dPieces([seconds(piece.duration) for piece in messages], coefficients)


def _quaternion_yaw(q) -> float:
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if not (math.isfinite(norm) and norm > 0.5):
        raise ValueError(f'orientation is not a unit quaternion (norm {norm})')
    return heading_of((q.x / norm, q.y / norm, q.z / norm, q.w / norm))


def full_state_point(msg) -> TrajectoryPoint:
    """cmd_full_state: position, velocity, acceleration, yaw (of the orientation) and body
    rates (twist.angular)."""
    p, v, a, w = msg.pose.position, msg.twist.linear, msg.acc, msg.twist.angular
    return streaming_point((p.x, p.y, p.z), (v.x, v.y, v.z), (a.x, a.y, a.z),
                           _quaternion_yaw(msg.pose.orientation), (w.x, w.y, w.z))


def position_point(msg) -> TrajectoryPoint:
    """cmd_position: position and yaw [rad], at rest."""
    return streaming_point((msg.x, msg.y, msg.z), yaw=msg.yaw)


def pose_message(frame: str, stamp, state) -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id, msg.header.stamp = frame, stamp
    _fill_pose(msg.pose.position, msg.pose.orientation, state)
    return msg


def transform_message(frame: str, child: str, stamp, state) -> TransformStamped:
    msg = TransformStamped()
    msg.header.frame_id, msg.header.stamp, msg.child_frame_id = frame, stamp, child
    _fill_pose(msg.transform.translation, msg.transform.rotation, state)
    return msg


def _fill_pose(position, orientation, state) -> None:
    position.x, position.y, position.z = (float(v) for v in state.position)
    orientation.x, orientation.y, orientation.z, orientation.w = (
        float(v) for v in np.asarray(state.orientation))


def status_message(name: str, stamp, armed: bool, flying: bool, locked: bool) -> Status:
    """The status of a simulated vehicle: the supervisor's bits, a charged battery, no radio
    traffic (there is no radio)."""
    msg = Status()
    msg.header.frame_id, msg.header.stamp = name, stamp
    bits = Status.SUPERVISOR_INFO_CAN_BE_ARMED | Status.SUPERVISOR_INFO_AUTO_ARM
    if locked:
        bits |= Status.SUPERVISOR_INFO_IS_LOCKED
    else:
        bits |= Status.SUPERVISOR_INFO_CAN_FLY
    if armed:
        bits |= Status.SUPERVISOR_INFO_IS_ARMED
    if flying:
        bits |= Status.SUPERVISOR_INFO_IS_FLYING
    msg.supervisor_info = bits
    msg.battery_voltage = BATTERY_VOLTAGE_V
    msg.pm_state = Status.PM_STATE_BATTERY
    return msg
