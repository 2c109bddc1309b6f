"""Every message conversion of quad_sim: odometry, rotor speeds, clock, sim status, and a
swarm's poses and transforms.

nav_msgs/Odometry convention (its message comment): the pose is in header.frame_id (`map`), the
twist in child_frame_id (`base_link`), so the linear velocity is the body-frame R^T v and the
angular velocity the body rates. Quaternions are x, y, z, w, body to world, as in
quad_model.rotations. Every subscriber decodes /odom with quad_common.odometry.

The `fill_*` functions write into a message the caller keeps and republishes: the simulator node
sends one odometry per control period and rebuilding it would cost more than the physics.
"""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import Odometry
from quad_msgs.msg import RotorSpeeds, SimStatus
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage

from quad_common.names import BASE_FRAME, MAP_FRAME
from quad_common.stamps import NANOSECONDS_PER_SECOND, set_stamp
from quad_model.rotations import world_to_body
from quad_model.state import VehicleState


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
    set_stamp(msg.header.stamp, stamp_ns)
    _fill_motion(msg, rigid_body)


def _fill_motion(msg: Odometry, values) -> None:
    px, py, pz, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz = values
    pose = msg.pose.pose
    position, orientation = pose.position, pose.orientation
    position.x, position.y, position.z = px, py, pz
    orientation.x, orientation.y, orientation.z, orientation.w = qx, qy, qz, qw
    linear, angular = msg.twist.twist.linear, msg.twist.twist.angular
    linear.x, linear.y, linear.z = world_to_body((qx, qy, qz, qw), (vx, vy, vz))
    angular.x, angular.y, angular.z = wx, wy, wz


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
    set_stamp(msg.clock, time_ns)


def clock_msg(time_ns: int) -> Clock:
    msg = Clock()
    fill_clock(msg, time_ns)
    return msg


def sim_status_msg(report, frame_id: str = MAP_FRAME) -> SimStatus:
    """SimStatus of a quad_sim.loop.SimReport, stamped with its sim time."""
    msg = SimStatus()
    msg.header.frame_id = frame_id
    set_stamp(msg.header.stamp, report.time_ns)
    msg.state = _PHASES[report.phase]
    msg.mode = _MODES[report.mode]
    msg.on_ground = report.on_ground
    msg.message = report.message
    msg.sim_time_s = report.time_ns / NANOSECONDS_PER_SECOND
    msg.steps = report.steps
    msg.command_timeouts = report.command_timeouts
    msg.real_time_factor = report.real_time_factor
    msg.failsafe = _FAILSAFE[report.failsafe]
    msg.command_age_s = report.command_age_s
    msg.failsafe_activations = report.failsafe_activations
    return msg


_PHASES = {'idle': SimStatus.IDLE, 'running': SimStatus.RUNNING, 'crashed': SimStatus.CRASHED}
_MODES = {'lock_step': SimStatus.MODE_LOCK_STEP, 'real_time': SimStatus.MODE_REAL_TIME}
_FAILSAFE = {'off': SimStatus.FAILSAFE_OFF, 'levelling': SimStatus.FAILSAFE_LEVELLING,
             'motors_stopped': SimStatus.FAILSAFE_MOTORS_STOPPED}


# -- a swarm's pose and transforms ---------------------------------------------------------------

def fill_pose(msg: PoseStamped, rigid_body, stamp_ns: int) -> None:
    """Write the position and orientation of 13 rigid-body floats into a PoseStamped (its
    frame_id left as the caller set it: map), as Crazyswarm2 publishes a vehicle's pose."""
    set_stamp(msg.header.stamp, stamp_ns)
    position, orientation = msg.pose.position, msg.pose.orientation
    position.x, position.y, position.z = rigid_body[0], rigid_body[1], rigid_body[2]
    orientation.x, orientation.y = rigid_body[6], rigid_body[7]
    orientation.z, orientation.w = rigid_body[8], rigid_body[9]


def swarm_transforms(frames) -> TFMessage:
    """One TFMessage of map -> frame for each of `frames` (the vehicles' frames, 'cf1', ...)."""
    transforms = []
    for frame in frames:
        transform = TransformStamped()
        transform.header.frame_id = MAP_FRAME
        transform.child_frame_id = frame
        transform.transform.rotation.w = 1.0
        transforms.append(transform)
    return TFMessage(transforms=transforms)


def fill_swarm_transforms(msg: TFMessage, rigid_bodies, stamp_ns: int) -> None:
    """Every transform of `msg` (swarm_transforms) to its vehicle's pose at `stamp_ns`."""
    for transform, body in zip(msg.transforms, rigid_bodies):
        set_stamp(transform.header.stamp, stamp_ns)
        translation, rotation = transform.transform.translation, transform.transform.rotation
        translation.x, translation.y, translation.z = body[0], body[1], body[2]
        rotation.x, rotation.y, rotation.z, rotation.w = body[6], body[7], body[8], body[9]
