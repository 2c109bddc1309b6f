"""quad_control.conversions: /reference, /tracking_error, /control/status out."""
# Tolerances: a quaternion from a rotation matrix and a rotated velocity, each a few products of
# unit-size values against scipy's independent formulas: ~10 eps, checked at 1e-12.
import numpy as np
import pytest
from quad_msgs.msg import ControlStatus
from scipy.spatial.transform import Rotation

from quad_control.controller import SE3Controller
from quad_control.conversions import control_status_msg, reference_odometry, tracking_error_msg
from quad_control.reference import ControlMode
from quad_control.status import ControlStatusReport
from quad_model.flat_outputs import FlatOutputs
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle

MEAM620 = load_vehicle('meam620')

STAMP_NS = 12_345_678_901
STATE = VehicleState(position=[1.0, -2.0, 3.0], velocity=[0.5, 0.2, -0.1],
                     orientation=np.array([0.1, -0.2, 0.3, 0.9]) / np.linalg.norm(
                         [0.1, -0.2, 0.3, 0.9]),
                     angular_velocity=[0.3, -0.4, 0.5])
REFERENCE = FlatOutputs(position=(1.1, -2.0, 3.2), velocity=(1.0, 0.5, 0.0),
                        acceleration=(0.3, 0.0, 0.1), jerk=(0.2, -0.1, 0.0), yaw=0.7,
                        yaw_rate=0.2)


@pytest.fixture(scope='module')
def output():
    return SE3Controller(MEAM620).compute(STATE, REFERENCE)


def test_reference_odometry_is_the_desired_state(output):
    msg = reference_odometry(REFERENCE, output, STAMP_NS, 'map', 'base_link')
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345_678_901)
    assert msg.header.frame_id == 'map' and msg.child_frame_id == 'base_link'
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    assert (p.x, p.y, p.z) == REFERENCE.position
    rotation = np.array(output.desired_rotation).T
    # Quaternion in ROS order x, y, z, w, of R_d (scipy: an independent implementation).
    np.testing.assert_allclose([o.x, o.y, o.z, o.w],
                               Rotation.from_matrix(rotation).as_quat(canonical=True), atol=1e-12)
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
                                 trajectory_stamp_ns=1_000_000_001,
                                 trajectory_start_s=1.0, trajectory_end_s=2.0,
                                 position_error_norm=0.001, position_error_rms=0.002,
                                 position_error_max=0.003, commands=1250, saturated_commands=3,
                                 dropped_trajectories=2, last_dropped_stamp_ns=7_000_000_002)
    msg = control_status_msg(report)
    assert msg.state == ControlStatus.HOLDING and msg.message == 'done'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (2, 500_000_000)
    assert msg.header.frame_id == 'map'
    assert (msg.trajectory_start_s, msg.trajectory_end_s) == (1.0, 2.0)
    assert (msg.position_error_norm, msg.position_error_rms, msg.position_error_max) == (
        0.001, 0.002, 0.003)
    assert (msg.commands, msg.saturated_commands) == (1250, 3)
    assert (msg.trajectory_stamp.sec, msg.trajectory_stamp.nanosec) == (1, 1)
    assert msg.dropped_trajectories == 2 and msg.last_dropped_stamp.nanosec == 2
