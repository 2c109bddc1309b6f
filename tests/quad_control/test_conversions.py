"""quad_control.conversions: odometry in; /reference, /tracking_error, /control/status out."""
import math

import numpy as np
import pytest
from quad_msgs.msg import ControlStatus

from quad_common.rotations import matrix_to_quaternion, quaternion_to_matrix
from quad_common.stamps import seconds_to_stamp
from quad_control.controller import SE3Controller
from quad_control.conversions import (control_status_msg, motion_from_odometry,
                                      motion_from_odometry_data,
                                      reference_odometry, tracking_error_msg)
from quad_control.flat_outputs import FlatOutputs
from quad_control.reference import ControlMode
from quad_control.status import ControlStatusReport
from quad_sim.conversions import MessageError, odometry_from_state, state_from_odometry
from quad_sim.params import CrazyflieParams
from quad_sim.state import VehicleState

STAMP_NS = 12_345_678_901
STATE = VehicleState(position=[1.0, -2.0, 3.0], velocity=[0.5, 0.2, -0.1],
                     orientation=np.array([0.1, -0.2, 0.3, 0.9]) / np.linalg.norm(
                         [0.1, -0.2, 0.3, 0.9]),
                     angular_velocity=[0.3, -0.4, 0.5])
REFERENCE = FlatOutputs(position=(1.1, -2.0, 3.2), velocity=(1.0, 0.5, 0.0),
                        acceleration=(0.3, 0.0, 0.1), jerk=(0.2, -0.1, 0.0), yaw=0.7,
                        yaw_rate=0.2)


def odometry():
    return odometry_from_state(STATE, seconds_to_stamp(STAMP_NS * 1e-9))


def test_motion_from_odometry_matches_the_sims_state_from_odometry():
    msg = odometry()
    motion = motion_from_odometry(msg)
    state = state_from_odometry(msg)
    assert motion.stamp_ns == STAMP_NS
    np.testing.assert_allclose(motion.position, state.position, atol=1e-15)
    np.testing.assert_allclose(motion.velocity, state.velocity, atol=1e-14)
    np.testing.assert_allclose(motion.velocity, STATE.velocity, atol=1e-14)  # world frame
    np.testing.assert_allclose(motion.orientation, state.orientation, atol=1e-15)
    np.testing.assert_allclose(motion.angular_velocity, state.angular_velocity)
    assert all(isinstance(v, float) for v in motion.position + motion.velocity)


def test_motion_from_odometry_normalises_and_rejects():
    msg = odometry()
    msg.pose.pose.orientation.w *= 2.0
    assert np.linalg.norm(motion_from_odometry(msg).orientation) == pytest.approx(1.0)
    msg.twist.twist.linear.y = math.nan
    with pytest.raises(MessageError, match='non-finite'):
        motion_from_odometry(msg)
    msg = odometry()
    o = msg.pose.pose.orientation
    o.x = o.y = o.z = o.w = 0.0
    with pytest.raises(MessageError, match='zero quaternion'):
        motion_from_odometry(msg)


def test_motion_from_serialized_odometry_is_the_same():
    from rclpy.serialization import serialize_message
    msg = odometry()
    assert motion_from_odometry_data(serialize_message(msg)) == motion_from_odometry(msg)
    msg.header.frame_id = 'odom'
    with pytest.raises(MessageError, match="'odom' is not 'map'"):
        motion_from_odometry_data(serialize_message(msg))
    with pytest.raises(MessageError, match='not a serialized nav_msgs/Odometry'):
        motion_from_odometry_data(b'\x00\x01\x00\x00\x01')
    msg = odometry()
    msg.twist.twist.angular.z = math.inf
    with pytest.raises(MessageError, match='non-finite'):
        motion_from_odometry_data(serialize_message(msg))


@pytest.fixture(scope='module')
def output():
    return SE3Controller(CrazyflieParams()).compute(STATE, REFERENCE)


def test_reference_odometry_is_the_desired_state(output):
    msg = reference_odometry(REFERENCE, output, STAMP_NS, 'map', 'base_link')
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345_678_901)
    assert msg.header.frame_id == 'map' and msg.child_frame_id == 'base_link'
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    assert (p.x, p.y, p.z) == REFERENCE.position
    rotation = np.array(output.desired_rotation).T
    # Quaternion in ROS order x, y, z, w, of R_d.
    np.testing.assert_allclose([o.x, o.y, o.z, o.w], matrix_to_quaternion(rotation), atol=1e-12)
    np.testing.assert_allclose(quaternion_to_matrix([o.x, o.y, o.z, o.w]), rotation, atol=1e-12)
    # Twist in the (desired) body frame, like /odom.
    t = msg.twist.twist
    np.testing.assert_allclose([t.linear.x, t.linear.y, t.linear.z],
                               rotation.T @ REFERENCE.velocity, atol=1e-12)
    assert (t.angular.x, t.angular.y, t.angular.z) == output.desired_angular_velocity


def test_tracking_error_message(output):
    msg = tracking_error_msg(output, STAMP_NS)
    assert msg.header.frame_id == 'map' and msg.header.stamp.nanosec == 345_678_901
    e = msg.position_error
    np.testing.assert_allclose([e.x, e.y, e.z], STATE.position - REFERENCE.position)
    v = msg.velocity_error
    np.testing.assert_allclose([v.x, v.y, v.z], STATE.velocity - REFERENCE.velocity)
    a, w = msg.attitude_error, msg.angular_velocity_error
    assert (a.x, a.y, a.z) == output.attitude_error
    assert (w.x, w.y, w.z) == output.angular_velocity_error
    assert msg.position_error_norm == pytest.approx(np.linalg.norm(STATE.position
                                                                   - REFERENCE.position))


def test_control_modes_are_the_message_constants():
    for mode in ControlMode:
        assert getattr(ControlStatus, mode.name) == mode.value


def test_control_status_message():
    report = ControlStatusReport(time=2.5, mode=ControlMode.HOLDING, message='done',
                                 trajectory_start_s=1.0, trajectory_end_s=2.0,
                                 position_error_norm=0.001, position_error_rms=0.002,
                                 position_error_max=0.003, commands=1250, saturated_commands=3)
    msg = control_status_msg(report)
    assert msg.state == ControlStatus.HOLDING and msg.message == 'done'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (2, 500_000_000)
    assert msg.header.frame_id == 'map'
    assert (msg.trajectory_start_s, msg.trajectory_end_s) == (1.0, 2.0)
    assert (msg.position_error_norm, msg.position_error_rms, msg.position_error_max) == (
        0.001, 0.002, 0.003)
    assert (msg.commands, msg.saturated_commands) == (1250, 3)
