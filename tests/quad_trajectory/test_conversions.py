"""Message conversions of quad_trajectory: PolynomialTrajectory layout, stamps, frames, errors."""
import array

import numpy as np
import pytest
from builtin_interfaces.msg import Time

from quad_msgs.msg import PolynomialTrajectory
from quad_trajectory.conversions import (TrajectoryMessageError, trajectory_from_msg,
                                         trajectory_to_msg)
from quad_trajectory.polynomial import PiecewisePolynomial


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
    np.testing.assert_array_equal(msg.segment_durations, trajectory.durations)


def test_round_trip_keeps_stamp_frame_and_values():
    trajectory = four_axis_trajectory(5)
    msg = trajectory_to_msg(trajectory, Time(sec=7, nanosec=999_999_999), frame_id='map')
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 999_999_999)
    assert msg.header.frame_id == 'map'
    back = trajectory_from_msg(msg)
    np.testing.assert_array_equal(back.durations, trajectory.durations)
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
