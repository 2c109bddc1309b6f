"""Every message conversion of quad_planner: goals in (odometry through quad_common.odometry);
Path, MarkerArray and PlannerStatus out.

Paths hold one PoseStamped per waypoint, all with the path's header (frame, node-clock stamp)
and the identity orientation (quaternion x, y, z, w = 0, 0, 0, 1): the planner says where to go,
not how to face. Incoming poses must be in the map frame; an empty frame_id is taken as the map
frame (what `ros2 topic pub` and `ros2 service call` send by default).
"""
import math
import typing

import numpy as np
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
from quad_msgs.msg import PlannerStatus
from visualization_msgs.msg import Marker, MarkerArray

from quad_common.names import MAP_FRAME
from quad_common.stamps import set_stamp
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.live import LivePlan, PlanRequest
from quad_world.world import World

BLOCK_NAMESPACE = 'blocks'
BOUNDS_NAMESPACE = 'bounds'
BOUNDS_LINE_WIDTH_M = 0.02
"""[m] width of the bounds' wireframe lines in RViz."""
BOUNDS_COLOR = (0.7, 0.7, 0.7, 1.0)
BLOCK_ALPHA = 1.0
MIN_MARKER_SCALE_M = 1e-3
"""[m] a zero-thickness block is drawn this thin (RViz does not draw a zero scale)."""


# -- in: positions --------------------------------------------------------------------------------

def _finite_point(point, name: str) -> np.ndarray:
    values = np.array([point.x, point.y, point.z], dtype=np.float64)
    if not np.all(np.isfinite(values)):
        raise PlanningError(PlanningErrorCode.INVALID_GOAL,
                            f'{name} ({values[0]:g}, {values[1]:g}, {values[2]:g}) is not a '
                            'finite point')
    return values


def _check_frame(frame_id: str, expected: str, name: str) -> None:
    if frame_id not in ('', expected):
        raise PlanningError(PlanningErrorCode.INVALID_GOAL,
                            f"{name} is in frame '{frame_id}', the planner plans in '{expected}'")


def position_from_pose(msg: PoseStamped, frame_id: str = MAP_FRAME,
                       name: str = 'goal') -> np.ndarray:
    """(3,) [m] the position of a goal (or GetPlan start) pose; PlanningError INVALID_GOAL for
    a frame other than `frame_id` or a non-finite coordinate."""
    _check_frame(msg.header.frame_id, frame_id, name)
    return _finite_point(msg.pose.position, name)


# -- out: path ------------------------------------------------------------------------------------

def path_to_msg(waypoints, stamp, frame_id: str = MAP_FRAME) -> Path:
    """nav_msgs/Path through `waypoints` (n, 3) [m], every pose stamped `stamp` in `frame_id`."""
    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    for x, y, z in np.asarray(waypoints, dtype=np.float64).reshape(-1, 3):
        pose = PoseStamped()
        pose.header.stamp = stamp
        pose.header.frame_id = frame_id
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (
            float(x), float(y), float(z))
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def path_from_msg(msg: Path) -> np.ndarray:
    """(n, 3) [m] the positions of a Path's poses (the inverse of path_to_msg)."""
    return np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                     for p in msg.poses], dtype=np.float64).reshape(-1, 3)


# -- out: markers ---------------------------------------------------------------------------------

def _block_marker(index: int, block, stamp, frame_id: str) -> Marker:
    marker = Marker()
    marker.header.stamp = stamp
    marker.header.frame_id = frame_id
    marker.ns = BLOCK_NAMESPACE
    marker.id = index
    marker.type = Marker.CUBE
    marker.action = Marker.ADD
    centre = 0.5 * (block.low + block.high)
    size = np.maximum(block.high - block.low, MIN_MARKER_SCALE_M)
    marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = map(float, centre)
    marker.pose.orientation.w = 1.0
    marker.scale.x, marker.scale.y, marker.scale.z = map(float, size)
    marker.color.r, marker.color.g, marker.color.b = map(float, block.color)
    marker.color.a = BLOCK_ALPHA
    return marker


def _bounds_marker(world: World, stamp, frame_id: str) -> Marker:
    """The 12 edges of the bounds box as a LINE_LIST."""
    marker = Marker()
    marker.header.stamp = stamp
    marker.header.frame_id = frame_id
    marker.ns = BOUNDS_NAMESPACE
    marker.id = 0
    marker.type = Marker.LINE_LIST
    marker.action = Marker.ADD
    marker.pose.orientation.w = 1.0
    marker.scale.x = BOUNDS_LINE_WIDTH_M
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = BOUNDS_COLOR
    low, high = world.low, world.high
    corners = [np.where([i & 1, i & 2, i & 4], high, low) for i in range(8)]
    for a in range(8):
        for bit in (1, 2, 4):
            if not a & bit:
                for corner in (corners[a], corners[a | bit]):
                    marker.points.append(Point(x=float(corner[0]), y=float(corner[1]),
                                               z=float(corner[2])))
    return marker


def world_to_markers(world: World, stamp, frame_id: str = MAP_FRAME) -> MarkerArray:
    """The world for RViz/Foxglove: a DELETEALL (so a latched array replaces an older world),
    one CUBE per block (namespace 'blocks', id = block index, the file's colour) and the bounds
    as a wireframe (namespace 'bounds')."""
    clear = Marker()
    clear.header.stamp = stamp
    clear.header.frame_id = frame_id
    clear.action = Marker.DELETEALL
    markers = [clear] + [_block_marker(i, b, stamp, frame_id) for i, b in enumerate(world.blocks)]
    markers.append(_bounds_marker(world, stamp, frame_id))
    return MarkerArray(markers=markers)


# -- out: status ----------------------------------------------------------------------------------

def _point(values) -> Point:
    x, y, z = (float(v) for v in np.asarray(values, dtype=np.float64).reshape(3))
    return Point(x=x, y=y, z=z)


def _point_or_nan(values) -> Point:
    if values is None:
        return Point(x=math.nan, y=math.nan, z=math.nan)
    return _point(values)


def _status(state: int, stamp, frame_id: str, message: str, map_time_s: float,
            request: typing.Optional[PlanRequest], world_version: int) -> PlannerStatus:
    msg = PlannerStatus()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.state = state
    msg.error_code = PlannerStatus.ERROR_NONE
    msg.message = message
    msg.map_time_s = float(map_time_s)
    msg.world_version = int(world_version)
    if request is not None:
        msg.trigger = int(request.trigger)
        set_stamp(msg.switch_time, request.switch_time_ns)
        msg.goal = _point(request.goal)
    return msg


def idle_status(map_time_s: float, stamp, frame_id: str = MAP_FRAME,
                message: str = 'map ready', world_version: int = 0) -> PlannerStatus:
    """IDLE: the map is built (or changed by a world update) and no goal is being flown."""
    return _status(PlannerStatus.IDLE, stamp, frame_id, message, map_time_s, None,
                   world_version)


def updated_status(message: str, map_time_s: float, stamp, frame_id: str = MAP_FRAME,
                   world_version: int = 0,
                   request: typing.Optional[PlanRequest] = None) -> PlannerStatus:
    """UPDATED: a world update was applied and needs no plan; `request` is the goal in flight
    (None: none)."""
    msg = _status(PlannerStatus.UPDATED, stamp, frame_id, message, map_time_s, request,
                  world_version)
    msg.trigger = PlannerStatus.TRIGGER_MAP
    if request is None:
        msg.goal = _point_or_nan(None)
    return msg


def planning_status(start, request: PlanRequest, map_time_s: float, stamp,
                    frame_id: str = MAP_FRAME, world_version: int = 0) -> PlannerStatus:
    """PLANNING: `request` from `start` [m] is being searched."""
    msg = _status(PlannerStatus.PLANNING, stamp, frame_id, 'planning', map_time_s, request,
                  world_version)
    msg.start = _point(start)
    return msg


def status_from_result(plan: LivePlan, request: PlanRequest, stamp, frame_id: str = MAP_FRAME,
                       world_version: int = 0) -> PlannerStatus:
    """SUCCEEDED with the timings, lengths and counts of `plan`, for `request`."""
    result = plan.result
    message = (f'{result.num_waypoints} waypoints, {result.waypoints_length_m:.3f} m '
               f'({result.algorithm}, {result.pruning}, {result.expanded_nodes} nodes expanded, '
               f'{1e3 * result.planning_time_s:.1f} ms)')
    if plan.start_adjusted:
        message += (f'; the start lay inside the margin: searched from the free voxel '
                    f'{plan.start_adjustment_m:.3f} m away')
    msg = _status(PlannerStatus.SUCCEEDED, stamp, frame_id, message, result.map_time_s, request,
                  world_version)
    msg.start = _point(result.start)
    msg.search_time_s = float(result.search_time_s)
    msg.pruning_time_s = float(result.pruning_time_s)
    msg.path_length_m = float(result.path_length_m)
    msg.waypoints_length_m = float(result.waypoints_length_m)
    msg.expanded_nodes = int(result.expanded_nodes)
    msg.num_path_cells = result.num_path_cells
    msg.num_waypoints = result.num_waypoints
    msg.start_adjusted = plan.start_adjusted
    msg.start_adjustment_m = float(plan.start_adjustment_m)
    return msg


def status_from_error(code: PlanningErrorCode, message: str, start, goal, map_time_s: float,
                      stamp, frame_id: str = MAP_FRAME,
                      request: typing.Optional[PlanRequest] = None, world_version: int = 0,
                      blocked: bool = False) -> PlannerStatus:
    """FAILED (or BLOCKED: no path remains to the goal in flight, which the vehicle brakes
    short of) with `code` and `message`; start/goal [m] (3,) or None (sent as NaN: unknown)."""
    state = PlannerStatus.BLOCKED if blocked else PlannerStatus.FAILED
    msg = _status(state, stamp, frame_id, message, map_time_s, request, world_version)
    msg.error_code = int(code)
    msg.start = _point_or_nan(start)
    if request is None:
        msg.goal = _point_or_nan(goal)
    if code == PlanningErrorCode.INVALID_UPDATE:
        msg.trigger = PlannerStatus.TRIGGER_MAP
    return msg
