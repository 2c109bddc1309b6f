"""Every message conversion of quad_sim: odometry, rotor speeds, clock and sim status.

nav_msgs/Odometry convention (its message comment): the pose is in header.frame_id (`map`), the
twist in child_frame_id (`base_link`), so the linear velocity is the body-frame R^T v and the
angular velocity the body rates. Quaternions are x, y, z, w, body to world, as in
quad_common.rotations.

The `fill_*` functions write into a message the caller keeps and republishes: the simulator node
sends one odometry per control period and rebuilding it would cost more than the physics.
"""
from __future__ import annotations

import math

import numpy as np
from nav_msgs.msg import Odometry
from quad_msgs.msg import RotorSpeeds, SimStatus
from rosgraph_msgs.msg import Clock

from quad_common.names import BASE_FRAME, MAP_FRAME
from quad_common.stamps import NANOSECONDS_PER_SECOND
from quad_sim.state import VehicleState


class MessageError(ValueError):
    """A received message the simulator cannot use (wrong size, not finite)."""


# -- odometry ----------------------------------------------------------------------------------

def odometry_from_state(state: VehicleState, stamp, frame_id: str = MAP_FRAME,
                        child_frame_id: str = BASE_FRAME) -> Odometry:
    """A new Odometry of `state` at `stamp` (builtin_interfaces/Time), twist in the body frame."""
    msg = Odometry()
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.header.stamp = stamp
    values = tuple(float(v) for v in np.concatenate(
        [state.position, state.velocity, state.orientation, state.angular_velocity]))
    _fill_motion(msg, values)
    return msg


def fill_odometry(msg: Odometry, rigid_body, stamp_ns: int) -> None:
    """Write 13 floats (position, world velocity, quaternion x y z w, body rates) into `msg`.

    The header frame ids are left as the caller set them; the stamp is `stamp_ns` [ns].
    """
    stamp = msg.header.stamp
    stamp.sec, stamp.nanosec = divmod(stamp_ns, NANOSECONDS_PER_SECOND)
    _fill_motion(msg, rigid_body)


def _fill_motion(msg: Odometry, values) -> None:
    px, py, pz, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz = values
    pose = msg.pose.pose
    position, orientation = pose.position, pose.orientation
    position.x, position.y, position.z = px, py, pz
    orientation.x, orientation.y, orientation.z, orientation.w = qx, qy, qz, qw
    # Body-frame velocity R^T v: row i of R^T is column i of R(q).
    linear, angular = msg.twist.twist.linear, msg.twist.twist.angular
    linear.x = ((1.0 - 2.0 * (qy * qy + qz * qz)) * vx + 2.0 * (qx * qy + qz * qw) * vy
                + 2.0 * (qx * qz - qy * qw) * vz)
    linear.y = (2.0 * (qx * qy - qz * qw) * vx + (1.0 - 2.0 * (qx * qx + qz * qz)) * vy
                + 2.0 * (qy * qz + qx * qw) * vz)
    linear.z = (2.0 * (qx * qz + qy * qw) * vx + 2.0 * (qy * qz - qx * qw) * vy
                + (1.0 - 2.0 * (qx * qx + qy * qy)) * vz)
    angular.x, angular.y, angular.z = wx, wy, wz


def state_from_odometry(msg: Odometry) -> VehicleState:
    """The VehicleState of an Odometry (inverse of odometry_from_state).

    The velocity is rotated back into the world frame. Odometry carries no rotor speeds: they are
    zero in the result. MessageError for a non-finite value or a zero quaternion.
    """
    pose, twist = msg.pose.pose, msg.twist.twist
    o = pose.orientation
    norm = math.sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w)
    if not math.isfinite(norm) or norm < 1e-9:
        raise MessageError(f'odometry orientation is not a usable quaternion: '
                           f'({o.x}, {o.y}, {o.z}, {o.w})')
    qx, qy, qz, qw = o.x / norm, o.y / norm, o.z / norm, o.w / norm
    # World velocity R v_body, with R(q) written out (quad_common.rotations layout).
    bx, by, bz = twist.linear.x, twist.linear.y, twist.linear.z
    velocity = (
        (1.0 - 2.0 * (qy * qy + qz * qz)) * bx + 2.0 * (qx * qy - qz * qw) * by
        + 2.0 * (qx * qz + qy * qw) * bz,
        2.0 * (qx * qy + qz * qw) * bx + (1.0 - 2.0 * (qx * qx + qz * qz)) * by
        + 2.0 * (qy * qz - qx * qw) * bz,
        2.0 * (qx * qz - qy * qw) * bx + 2.0 * (qy * qz + qx * qw) * by
        + (1.0 - 2.0 * (qx * qx + qy * qy)) * bz)
    try:
        return VehicleState(
            position=(pose.position.x, pose.position.y, pose.position.z),
            velocity=velocity, orientation=(qx, qy, qz, qw),
            angular_velocity=(twist.angular.x, twist.angular.y, twist.angular.z))
    except ValueError as error:
        raise MessageError(f'odometry: {error}') from None


# -- rotor speeds ------------------------------------------------------------------------------

def rotor_speeds_from_msg(msg: RotorSpeeds) -> np.ndarray:
    """[rad/s] (4,) copy of the speeds; MessageError if any is not finite."""
    speeds = np.array(msg.rotor_speeds, dtype=np.float64)
    if speeds.shape != (4,) or not np.all(np.isfinite(speeds)):
        raise MessageError(f'rotor speeds must be 4 finite numbers, got {speeds}')
    return speeds


def rotor_speeds_to_msg(speeds, stamp, frame_id: str = BASE_FRAME) -> RotorSpeeds:
    """A RotorSpeeds of 4 speeds [rad/s] at `stamp` (builtin_interfaces/Time)."""
    values = np.asarray(speeds, dtype=np.float64).reshape(-1)
    if values.shape != (4,):
        raise ValueError(f'rotor speeds must have 4 entries, got {values.size}')
    msg = RotorSpeeds()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.rotor_speeds = values
    return msg


# -- clock and status ---------------------------------------------------------------------------

def fill_clock(msg: Clock, time_ns: int) -> None:
    """Set a Clock message to `time_ns` [ns]."""
    msg.clock.sec, msg.clock.nanosec = divmod(time_ns, NANOSECONDS_PER_SECOND)


def clock_msg(time_ns: int) -> Clock:
    msg = Clock()
    fill_clock(msg, time_ns)
    return msg


def sim_status_msg(report, frame_id: str = MAP_FRAME) -> SimStatus:
    """SimStatus of a quad_sim.loop.SimReport, stamped with its sim time."""
    msg = SimStatus()
    msg.header.frame_id = frame_id
    stamp = msg.header.stamp
    stamp.sec, stamp.nanosec = divmod(report.time_ns, NANOSECONDS_PER_SECOND)
    msg.state = _PHASES[report.phase]
    msg.mode = _MODES[report.mode]
    msg.on_ground = report.on_ground
    msg.message = report.message
    msg.sim_time_s = report.time_ns / NANOSECONDS_PER_SECOND
    msg.steps = report.steps
    msg.command_timeouts = report.command_timeouts
    msg.real_time_factor = report.real_time_factor
    return msg


_PHASES = {'idle': SimStatus.IDLE, 'running': SimStatus.RUNNING, 'crashed': SimStatus.CRASHED}
_MODES = {'lock_step': SimStatus.MODE_LOCK_STEP, 'real_time': SimStatus.MODE_REAL_TIME}
