"""Conversions between the trajectory core types and ROS messages (the one module of
quad_trajectory that knows them).

nav_msgs/Path (the planner's waypoints) -> waypoints; PiecewisePolynomial -> nav_msgs/Path of
dense samples for RViz; TrajectoryResult / TrajectoryError -> quad_msgs/TrajectoryStatus. The
PolynomialTrajectory message itself is converted by quad_common.trajectories, which the
controller and the tools share.
"""
import enum

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from quad_msgs.msg import TrajectoryStatus

from quad_common.arrays import as_double_array
from quad_common.names import MAP_FRAME, PLANNED_PATH
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.stamps import NANOSECONDS_PER_SECOND, set_stamp, stamp_to_nanoseconds
from quad_model.polynomial import PiecewisePolynomial
from quad_model.rotations import quaternion_from_yaw
from quad_trajectory.builder import TrajectoryResult
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode


# -- in: the planner's path -----------------------------------------------------------------------

def waypoints_from_path(msg: Path, frame_id: str = MAP_FRAME) -> np.ndarray:
    """(n, 3) [m] the pose positions of a /planned_path message, or TrajectoryError
    (INVALID_PATH) when it is not in `frame_id` (the poses may leave their frame empty).
    Counts, NaN and duplicates are checked by the builder."""
    if msg.header.frame_id != frame_id:
        raise TrajectoryError(TrajectoryErrorCode.INVALID_PATH,
                              f"path in frame '{msg.header.frame_id}', expected '{frame_id}'")
    for index, pose in enumerate(msg.poses):
        if pose.header.frame_id not in ('', frame_id):
            raise TrajectoryError(TrajectoryErrorCode.INVALID_PATH,
                                  f"path pose {index} in frame '{pose.header.frame_id}', "
                                  f"expected '{frame_id}'")
    return np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                     for p in msg.poses], dtype=np.float64).reshape(-1, 3)


# -- out: the dense path for RViz -----------------------------------------------------------------

def path_from_trajectory(trajectory: PiecewisePolynomial, start: Time, time_step: float,
                         frame_id: str = MAP_FRAME) -> Path:
    """nav_msgs/Path of samples every `time_step` [s] (both ends included), each pose stamped
    with its time on the trajectory's clock (start + t) and oriented by the yaw axis."""
    times, positions = trajectory.sample(time_step)
    yaws = positions[:, 3] if trajectory.num_axes > 3 else np.zeros(times.size)
    start_ns = stamp_to_nanoseconds(start)
    msg = Path()
    msg.header.stamp = start
    msg.header.frame_id = frame_id
    for t, position, yaw in zip(times, positions, yaws):
        pose = PoseStamped()
        pose.header.stamp = nanoseconds_to_stamp(start_ns + round(t * NANOSECONDS_PER_SECOND))
        pose.header.frame_id = frame_id
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (
            float(position[0]), float(position[1]), float(position[2]))
        q = quaternion_from_yaw(float(yaw))
        orientation = pose.pose.orientation
        orientation.x, orientation.y, orientation.z, orientation.w = (float(v) for v in q)
        msg.poses.append(pose)
    return msg


# -- out: status ----------------------------------------------------------------------------------

class Kind(enum.IntEnum):
    """What a build is; the values are TrajectoryStatus's KIND_*."""

    PLAN = 0   # through the planner's waypoints
    HOLD = 1   # to one point, held (a goal at the current position)
    STOP = 2   # a stop along the trajectory in force (an empty path: no path remains)


def path_kind(waypoints: np.ndarray, merge_distance: float) -> Kind:
    """STOP for no waypoints, HOLD when they all lie within `merge_distance` of the first."""
    if waypoints.shape[0] == 0:
        return Kind.STOP
    spread = np.linalg.norm(waypoints - waypoints[0], axis=1).max()
    return Kind.HOLD if spread < merge_distance else Kind.PLAN


def _status(state: int, stamp: Time, frame_id: str, message: str, switch_time_ns: int = 0,
            kind: Kind = Kind.PLAN) -> TrajectoryStatus:
    msg = TrajectoryStatus()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.state = state
    msg.message = message
    msg.kind = int(kind)
    set_stamp(msg.switch_time, switch_time_ns)
    return msg


def idle_status(stamp: Time, frame_id: str = MAP_FRAME) -> TrajectoryStatus:
    return _status(TrajectoryStatus.IDLE, stamp, frame_id, f'waiting for {PLANNED_PATH}')


def building_status(num_waypoints: int, stamp: Time, switch_time_ns: int, kind: Kind,
                    frame_id: str = MAP_FRAME) -> TrajectoryStatus:
    what = {Kind.PLAN: f'smoothing a path of {num_waypoints} waypoints',
            Kind.HOLD: 'holding a point', Kind.STOP: 'stopping along the trajectory in force'}
    msg = _status(TrajectoryStatus.BUILDING, stamp, frame_id, what[kind], switch_time_ns, kind)
    msg.num_waypoints = num_waypoints
    return msg


def status_from_result(result: TrajectoryResult, stamp: Time, switch_time_ns: int = 0,
                       kind: Kind = Kind.PLAN, frame_id: str = MAP_FRAME,
                       note: str = '') -> TrajectoryStatus:
    """SUCCEEDED with every figure of the build (costs of the final, stretched trajectory)."""
    msg = _status(TrajectoryStatus.SUCCEEDED, stamp, frame_id,
                  f'{kind.name.lower()}: {result.num_waypoints} waypoints, '
                  f'{result.total_time_s:.2f} s, built in {1e3 * result.solve_time_s:.1f} ms'
                  + (f'; {note}' if note else ''), switch_time_ns, kind)
    msg.error_code = TrajectoryStatus.ERROR_NONE
    msg.num_waypoints = result.num_waypoints
    msg.total_time_s = result.total_time_s
    msg.segment_times_s = as_double_array(result.segment_durations)
    msg.cost_x, msg.cost_y, msg.cost_z = (float(c) for c in result.costs[:3])
    msg.cost_mean = result.cost_mean
    msg.iterations = result.iterations
    msg.min_snap_time_s = result.min_snap_time_s
    msg.time_optimization_time_s = result.time_optimization_time_s
    msg.feasibility_time_s = result.feasibility_time_s
    msg.repair_time_s = result.repair_time_s
    msg.repair_rounds = result.repair_rounds
    msg.time_scale = result.time_scale
    msg.binding_limit = result.binding_limit
    msg.max_speed_mps = result.max_speed_mps
    msg.max_acceleration_mps2 = result.max_acceleration_mps2
    return msg


def deconflicted_status(trajectory, stamp: Time, switch_time_ns: int, kind: Kind, note: str,
                        frame_id: str = MAP_FRAME) -> TrajectoryStatus:
    """SUCCEEDED for a swarm's deconflicted trajectory (PiecewisePolynomial; None for a hold
    that keeps the reference in force): its segments and duration, the plan's figures in the
    message (the build stages' times are the deconfliction's, not reported)."""
    segments = 0 if trajectory is None else trajectory.num_segments
    msg = _status(TrajectoryStatus.SUCCEEDED, stamp, frame_id,
                  f'{kind.name.lower()}: {segments + 1} waypoints, '
                  + ('' if trajectory is None else f'{trajectory.duration:.2f} s, ') + note,
                  switch_time_ns, kind)
    msg.error_code = TrajectoryStatus.ERROR_NONE
    msg.num_waypoints = segments + 1
    if trajectory is not None:
        msg.total_time_s = float(trajectory.duration)
        msg.segment_times_s = as_double_array(trajectory.segment_durations)
    msg.time_scale = 1.0
    return msg


def status_from_error(code: TrajectoryErrorCode, message: str, num_waypoints: int,
                      stamp: Time, switch_time_ns: int = 0, kind: Kind = Kind.PLAN,
                      frame_id: str = MAP_FRAME) -> TrajectoryStatus:
    """FAILED with the error code and message; nothing was published on /trajectory."""
    msg = _status(TrajectoryStatus.FAILED, stamp, frame_id, message, switch_time_ns, kind)
    msg.error_code = int(code)
    msg.num_waypoints = num_waypoints
    return msg
