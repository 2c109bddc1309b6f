"""Message conversions of quad_trajectory: PolynomialTrajectory layout, stamps, frames, errors."""
import array

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from quad_msgs.msg import PolynomialTrajectory, TrajectoryStatus

from quad_common.trajectories import TrajectoryMessageError, trajectory_from_msg, trajectory_to_msg
from quad_model.polynomial import PiecewisePolynomial
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.conversions import (Kind, building_status, idle_status, path_from_trajectory,
                                         path_kind, status_from_error, status_from_result,
                                         waypoints_from_path)
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode


def four_axis_trajectory(num_segments: int = 3, order: int = 7) -> PiecewisePolynomial:
    rng = np.random.default_rng(11)
    return PiecewisePolynomial(rng.uniform(0.5, 2.0, num_segments),
                               rng.normal(size=(num_segments, 4, order + 1)))


def test_coefficient_layout_is_segment_major_lowest_order_first():
    trajectory = four_axis_trajectory()
    msg = trajectory_to_msg(trajectory, Time(sec=3, nanosec=25))
    assert msg.order == 7
    for axis_index, axis in enumerate(('x', 'y', 'z', 'yaw')):
        values = np.asarray(getattr(msg, axis))
        for i in range(trajectory.num_segments):
            for k in range(8):
                assert values[i * 8 + k] == trajectory.coefficients[i, axis_index, k]
    np.testing.assert_array_equal(msg.segment_durations, trajectory.segment_durations)


def test_round_trip_keeps_stamp_frame_and_values():
    trajectory = four_axis_trajectory(5)
    msg = trajectory_to_msg(trajectory, Time(sec=7, nanosec=999_999_999), frame_id='map')
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 999_999_999)
    assert msg.header.frame_id == 'map'
    back = trajectory_from_msg(msg)
    np.testing.assert_array_equal(back.segment_durations, trajectory.segment_durations)
    np.testing.assert_array_equal(back.coefficients, trajectory.coefficients)


def test_missing_yaw_is_sent_as_zeros_and_extra_axes_dropped():
    rng = np.random.default_rng(2)
    xyz = PiecewisePolynomial([1.0, 2.0], rng.normal(size=(2, 3, 8)))
    back = trajectory_from_msg(trajectory_to_msg(xyz, Time()))
    assert back.num_axes == 4
    np.testing.assert_array_equal(back.coefficients[:, :3], xyz.coefficients)
    np.testing.assert_array_equal(back.coefficients[:, 3], 0.0)
    five = PiecewisePolynomial([1.0], rng.normal(size=(1, 5, 8)))
    sent = trajectory_from_msg(trajectory_to_msg(five, Time()))
    np.testing.assert_array_equal(sent.coefficients, five.coefficients[:, :4])


def test_two_axes_cannot_be_sent():
    with pytest.raises(ValueError, match='x, y and z'):
        trajectory_to_msg(PiecewisePolynomial([1.0], np.zeros((1, 2, 8))), Time())


def valid_msg() -> PolynomialTrajectory:
    return trajectory_to_msg(four_axis_trajectory(2), Time(sec=1))


def test_message_without_segments_is_rejected():
    msg = PolynomialTrajectory()
    with pytest.raises(TrajectoryMessageError, match='no segments'):
        trajectory_from_msg(msg)


def test_message_with_wrong_coefficient_count_names_the_axis():
    msg = valid_msg()
    msg.z = array.array('d', [0.0] * 15)
    with pytest.raises(TrajectoryMessageError, match=r'\.z has 15 coefficients'):
        trajectory_from_msg(msg)


def test_message_with_wrong_order_is_rejected():
    msg = valid_msg()
    msg.order = 5
    with pytest.raises(TrajectoryMessageError):
        trajectory_from_msg(msg)


@pytest.mark.parametrize('bad', [0.0, -1.0, float('nan'), float('inf')])
def test_message_with_bad_durations_is_rejected(bad):
    msg = valid_msg()
    msg.segment_durations = array.array('d', [1.0, bad])
    with pytest.raises(TrajectoryMessageError, match='duration'):
        trajectory_from_msg(msg)


def test_message_with_non_finite_coefficients_is_rejected():
    msg = valid_msg()
    values = list(msg.y)
    values[3] = float('nan')
    msg.y = array.array('d', values)
    with pytest.raises(TrajectoryMessageError, match='finite'):
        trajectory_from_msg(msg)


# -- the planner's path, the dense path, the status -----------------------------------------------

def planner_path(points, frame_id='map', pose_frame='map'):
    msg = Path()
    msg.header.frame_id = frame_id
    for x, y, z in points:
        pose = PoseStamped()
        pose.header.frame_id = pose_frame
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = x, y, z
        msg.poses.append(pose)
    return msg


def test_error_codes_equal_the_status_constants():
    for code in TrajectoryErrorCode:
        assert getattr(TrajectoryStatus, f'ERROR_{code.name}') == code.value
    constants = {name for name in dir(TrajectoryStatus) if name.startswith('ERROR_')}
    assert constants == {f'ERROR_{code.name}' for code in TrajectoryErrorCode}


def test_waypoints_from_path():
    points = [(0.0, 1.0, 2.0), (3.0, 4.0, 5.0)]
    np.testing.assert_array_equal(waypoints_from_path(planner_path(points)), points)
    np.testing.assert_array_equal(waypoints_from_path(planner_path(points, pose_frame='')),
                                  points)
    assert waypoints_from_path(planner_path([])).shape == (0, 3)


@pytest.mark.parametrize('frame_id, pose_frame, message', [
    ('odom', 'map', "path in frame 'odom'"),
    ('', 'map', "path in frame ''"),
    ('map', 'base_link', "pose 0 in frame 'base_link'"),
])
def test_a_path_in_another_frame_is_invalid(frame_id, pose_frame, message):
    with pytest.raises(TrajectoryError, match=message) as error:
        waypoints_from_path(planner_path([(0.0, 0.0, 1.0)], frame_id, pose_frame))
    assert error.value.code == TrajectoryErrorCode.INVALID_PATH


def test_dense_path_samples_stamps_and_yaw():
    rng = np.random.default_rng(5)
    trajectory = PiecewisePolynomial([0.4, 0.6], rng.normal(size=(2, 4, 8)) * 0.1)
    start = Time(sec=10, nanosec=900_000_000)
    msg = path_from_trajectory(trajectory, start, 0.1)
    assert msg.header.frame_id == 'map' and len(msg.poses) == 11
    last = msg.poses[-1]
    assert (last.header.stamp.sec, last.header.stamp.nanosec) == (11, 900_000_000)
    assert last.header.frame_id == 'map'
    end = trajectory.evaluate(trajectory.duration)
    assert last.pose.position.x == pytest.approx(end[0])
    q = last.pose.orientation
    assert 2 * np.arctan2(q.z, q.w) == pytest.approx(end[3])
    assert (q.x, q.y) == (0.0, 0.0)


def built_result():
    waypoints = [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.5]]
    return build_trajectory(waypoints, TrajectoryConfig(time_budget_s=1e9))


def test_status_from_result_carries_every_figure():
    result = built_result()
    msg = status_from_result(result, Time(sec=4))
    assert (msg.state, msg.error_code) == (TrajectoryStatus.SUCCEEDED,
                                           TrajectoryStatus.ERROR_NONE)
    assert msg.header.frame_id == 'map' and msg.header.stamp.sec == 4
    assert msg.num_waypoints == 3 and msg.total_time_s == result.total_time_s
    np.testing.assert_array_equal(msg.segment_times_s, result.segment_durations)
    assert [msg.cost_x, msg.cost_y, msg.cost_z] == result.costs.tolist()
    assert msg.cost_mean == result.cost_mean
    assert msg.iterations == result.iterations
    assert (msg.time_scale, msg.binding_limit) == (result.time_scale, result.binding_limit)
    assert msg.max_speed_mps == result.max_speed_mps
    assert msg.min_snap_time_s == result.min_snap_time_s
    assert msg.time_optimization_time_s == result.time_optimization_time_s
    assert msg.feasibility_time_s == result.feasibility_time_s
    assert msg.repair_time_s == result.repair_time_s
    assert msg.repair_rounds == result.repair_rounds


def test_idle_building_and_failed_statuses():
    idle = idle_status(Time(sec=1))
    assert idle.state == TrajectoryStatus.IDLE and '/planned_path' in idle.message
    building = building_status(7, Time(sec=2), 2_500_000_000, Kind.PLAN)
    assert (building.state, building.num_waypoints) == (TrajectoryStatus.BUILDING, 7)
    assert (building.switch_time.sec, building.switch_time.nanosec) == (2, 500_000_000)
    failed = status_from_error(TrajectoryErrorCode.COLLISION, 'still colliding', 5, Time(sec=3),
                               4_000_000_000, Kind.STOP)
    assert (failed.state, failed.error_code) == (TrajectoryStatus.FAILED,
                                                 TrajectoryStatus.ERROR_COLLISION)
    assert (failed.message, failed.num_waypoints) == ('still colliding', 5)
    assert failed.kind == TrajectoryStatus.KIND_STOP and failed.switch_time.sec == 4


def test_kinds_are_the_message_constants_and_follow_the_waypoints():
    for kind in Kind:
        assert getattr(TrajectoryStatus, f'KIND_{kind.name}') == kind.value
    assert path_kind(np.zeros((0, 3)), 0.005) is Kind.STOP
    assert path_kind(np.array([[1, 1, 1], [1.001, 1, 1]]), 0.005) is Kind.HOLD
    assert path_kind(np.array([[1, 1, 1], [1.1, 1, 1]]), 0.005) is Kind.PLAN
