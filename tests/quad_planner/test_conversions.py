"""quad_planner.conversions on their own: error codes equal the message's, frames, stamps,
quaternion order, markers and status fields."""
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from quad_msgs.msg import PlannerStatus
from visualization_msgs.msg import Marker

from quad_planner import conversions
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.live import LivePlan, PlanRequest, Trigger
from quad_planner.planner import Planner
from quad_world.world import Block, World

STAMP = Time(sec=12, nanosec=345)


def test_error_codes_equal_the_planner_status_constants():
    for code in PlanningErrorCode:
        assert getattr(PlannerStatus, f'ERROR_{code.name}') == code.value
    constants = {name for name in dir(PlannerStatus) if name.startswith('ERROR_')}
    assert constants == {f'ERROR_{code.name}' for code in PlanningErrorCode}
    triggers = {name for name in dir(PlannerStatus) if name.startswith('TRIGGER_')}
    assert triggers == {f'TRIGGER_{t.name}' for t in Trigger}
    assert all(getattr(PlannerStatus, f'TRIGGER_{t.name}') == t.value for t in Trigger)


def pose(x, y, z, frame='map'):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    return msg


def test_position_from_pose_checks_frame_and_finiteness():
    assert conversions.position_from_pose(pose(1, 2, 3)).tolist() == [1, 2, 3]
    assert conversions.position_from_pose(pose(1, 2, 3, '')).tolist() == [1, 2, 3]
    for bad, words in [(pose(1, 2, 3, 'base_link'), "frame 'base_link'"),
                       (pose(math.nan, 2, 3), 'not a finite'), (pose(1, math.inf, 3), 'finite')]:
        with pytest.raises(PlanningError, match=words) as error:
            conversions.position_from_pose(bad)
        assert error.value.code == PlanningErrorCode.INVALID_GOAL
    with pytest.raises(PlanningError, match='^start'):
        conversions.position_from_pose(pose(1, 2, 3, 'odom'), 'map', 'start')


def test_path_round_trip_with_frame_stamp_and_identity_orientation():
    waypoints = np.array([[0.1, 0.2, 0.3], [1.0, 2.0, 3.0], [4.5, 4.5, 2.5]])
    msg = conversions.path_to_msg(waypoints, STAMP, 'world')
    assert msg.header.frame_id == 'world' and msg.header.stamp == STAMP
    assert len(msg.poses) == 3
    for p in msg.poses:
        assert p.header.frame_id == 'world' and p.header.stamp == STAMP
        q = p.pose.orientation
        assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
    np.testing.assert_array_equal(conversions.path_from_msg(msg), waypoints)
    assert conversions.path_from_msg(conversions.path_to_msg(np.zeros((0, 3)), STAMP)).shape \
        == (0, 3)


def test_world_markers():
    world = World(bounds=[0, 4, 0, 3, 0, 2],
                  blocks=(Block([1, 2, 1, 1.5, 0, 2], color=[0.2, 0.4, 0.6]),
                          Block([3, 3, 0, 1, 0, 1])))
    markers = conversions.world_to_markers(world, STAMP, 'map').markers
    assert markers[0].action == Marker.DELETEALL
    cubes = [m for m in markers if m.ns == conversions.BLOCK_NAMESPACE]
    assert [m.id for m in cubes] == [0, 1]
    first = cubes[0]
    assert first.type == Marker.CUBE and first.header.frame_id == 'map'
    assert first.header.stamp == STAMP
    position, scale = first.pose.position, first.scale
    assert (position.x, position.y, position.z) == (1.5, 1.25, 1.0)
    assert (scale.x, scale.y, scale.z) == (1.0, 0.5, 2.0)
    assert first.pose.orientation.w == 1.0
    assert (first.color.r, first.color.g, first.color.b, first.color.a) == pytest.approx(
        (0.2, 0.4, 0.6, 1.0))
    assert cubes[1].scale.x == conversions.MIN_MARKER_SCALE_M  # zero thickness still drawn
    bounds = [m for m in markers if m.ns == conversions.BOUNDS_NAMESPACE]
    assert len(bounds) == 1 and bounds[0].type == Marker.LINE_LIST
    ends = np.array([[p.x, p.y, p.z] for p in bounds[0].points])
    assert len(ends) == 24  # 12 edges
    edge_lengths = np.linalg.norm(ends[1::2] - ends[0::2], axis=1)
    assert sorted(edge_lengths) == [2.0] * 4 + [3.0] * 4 + [4.0] * 4


def test_status_from_result_and_error():
    world = World(bounds=[0, 2, 0, 1, 0, 1], blocks=(Block([0.9, 1.1, 0, 0.6, 0, 1]),))
    result = Planner(world, 0.1, 0.1).plan([0.2, 0.2, 0.5], [1.8, 0.2, 0.5])
    request = PlanRequest(np.array([1.8, 0.2, 0.5]), Trigger.MAP, 3_000_000_007, attempt=2)
    msg = conversions.status_from_result(LivePlan(result), request, STAMP, 'map',
                                         world_version=4)
    assert msg.state == PlannerStatus.SUCCEEDED and msg.error_code == PlannerStatus.ERROR_NONE
    assert (msg.trigger, msg.world_version) == (PlannerStatus.TRIGGER_MAP, 4)
    assert (msg.switch_time.sec, msg.switch_time.nanosec) == (3, 7)
    assert not msg.start_adjusted and msg.start_adjustment_m == 0.0
    assert msg.header.frame_id == 'map' and msg.header.stamp == STAMP
    assert (msg.start.x, msg.goal.x) == (0.2, 1.8)
    assert msg.path_length_m == pytest.approx(result.path_length_m)
    assert msg.waypoints_length_m == pytest.approx(result.waypoints_length_m)
    assert msg.waypoints_length_m <= msg.path_length_m
    assert msg.num_waypoints == len(result.waypoints) >= 3
    assert msg.num_path_cells == len(result.cells)
    assert msg.expanded_nodes == result.expanded_nodes > 0
    assert (msg.map_time_s, msg.search_time_s, msg.pruning_time_s) == pytest.approx(
        (result.map_time_s, result.search_time_s, result.pruning_time_s))
    assert 'waypoints' in msg.message and 'margin' not in msg.message
    adjusted = conversions.status_from_result(LivePlan(result, 0.125), request, STAMP)
    assert adjusted.start_adjusted and adjusted.start_adjustment_m == 0.125
    assert 'inside the margin' in adjusted.message

    failed = conversions.status_from_error(PlanningErrorCode.GOAL_OCCUPIED, 'goal is inside',
                                           [0, 0, 1], [1, 0.5, 0.5], 0.25, STAMP)
    assert failed.state == PlannerStatus.FAILED
    assert failed.error_code == PlannerStatus.ERROR_GOAL_OCCUPIED
    assert failed.message == 'goal is inside' and failed.map_time_s == 0.25
    assert (failed.goal.x, failed.goal.y, failed.goal.z) == (1.0, 0.5, 0.5)
    unknown = conversions.status_from_error(PlanningErrorCode.NO_ODOMETRY, 'no odom', None,
                                            [1, 1, 1], 0.0, STAMP)
    assert math.isnan(unknown.start.x)
    blocked = conversions.status_from_error(PlanningErrorCode.UNREACHABLE, 'no path', None,
                                            None, 0.0, STAMP, request=request, blocked=True)
    assert blocked.state == PlannerStatus.BLOCKED and blocked.goal.x == 1.8

    idle = conversions.idle_status(0.5, STAMP)
    assert idle.state == PlannerStatus.IDLE and idle.map_time_s == 0.5
    planning = conversions.planning_status(
        [1, 2, 3], PlanRequest(np.array([4, 5, 6]), Trigger.GOAL, 0), 0.5, STAMP)
    assert planning.state == PlannerStatus.PLANNING and planning.goal.z == 6.0
    assert planning.trigger == PlannerStatus.TRIGGER_GOAL
