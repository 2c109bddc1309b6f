"""The server's message conversions: uploads padded to poly4d pieces (more than 8 coefficients
refused), streaming setpoints with the yaw of their orientation, the status bits."""
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from crazyflie_interfaces.msg import FullState, Position, Status, TrajectoryPolynomialPiece

from quad_crazyflie.memory import TrajectoryMemoryError
from quad_crazyswarm import conversions


def test_an_upload_is_padded_to_eight_coefficients_and_rounded_to_float32():
    piece = TrajectoryPolynomialPiece(poly_x=[1.0, 0.1], poly_y=[], poly_z=[0.5] * 8,
                                      poly_yaw=[0.0], duration=Duration(sec=1, nanosec=500000000))
    pieces = conversions.pieces_of([piece])
    assert pieces.durations.tolist() == [1.5]
    np.testing.assert_array_equal(pieces.coefficients[0, 0], np.float32([1.0, 0.1] + [0] * 6))
    assert not pieces.coefficients[0, 1].any() and (pieces.coefficients[0, 2] == 0.5).all()


def test_an_upload_of_a_higher_order_or_of_nothing_is_refused():
    with pytest.raises(TrajectoryMemoryError, match='poly_x has 9 coefficients'):
        conversions.pieces_of([TrajectoryPolynomialPiece(poly_x=[0.0] * 9,
                                                         duration=Duration(sec=1))])
    with pytest.raises(TrajectoryMemoryError, match='at least one piece'):
        conversions.pieces_of([])


def test_streaming_setpoints_take_the_yaw_of_their_orientation():
    msg = FullState()
    msg.pose.position.x, msg.twist.linear.y, msg.acc.z = 1.0, 2.0, 3.0
    half = math.pi / 8  # a yaw of pi/4
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(half), math.cos(half)
    msg.twist.angular.z = 0.5
    point = conversions.full_state_point(msg)
    assert point.yaw == pytest.approx(math.pi / 4, abs=1e-6)
    assert point.position.tolist() == [1.0, 0.0, 0.0] and point.velocity.tolist() == [0, 2, 0]
    assert point.acceleration.tolist() == [0, 0, 3] and point.omega.tolist() == [0, 0, 0.5]
    position = conversions.position_point(Position(x=0.5, y=0.25, z=1.0, yaw=0.3))
    assert position.position.tolist() == [0.5, 0.25, 1.0]
    assert position.yaw == pytest.approx(0.3)


def test_the_status_bits():
    flying = conversions.status_message('cf1', Status().header.stamp, armed=True,
                                        flying=True, locked=False)
    assert flying.supervisor_info & Status.SUPERVISOR_INFO_IS_FLYING
    assert flying.supervisor_info & Status.SUPERVISOR_INFO_CAN_FLY
    locked = conversions.status_message('cf1', Status().header.stamp, armed=False,
                                        flying=False, locked=True)
    assert locked.supervisor_info & Status.SUPERVISOR_INFO_IS_LOCKED
    assert not locked.supervisor_info & Status.SUPERVISOR_INFO_CAN_FLY
    assert locked.battery_voltage == pytest.approx(conversions.BATTERY_VOLTAGE_V)
