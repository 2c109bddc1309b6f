"""quad_sim.conversions on their own: frames, stamps, quaternion order, body-frame twist."""
# Tolerances: a state through an Odometry message and back is float64 all the way, with the
# twist rotated into the body frame and back (a few products of unit terms): 1e-12 absolute on
# values of a few units.
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from quad_msgs.msg import RotorSpeeds, SimStatus
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from scipy.spatial.transform import Rotation

from quad_common.odometry import decode_odometry
from quad_model.state import VehicleState
from quad_sim.conversions import (clock_msg, fill_clock, fill_odometry, odometry_from_state,
                                  rotor_speeds_to_msg, sim_status_msg)
from quad_sim.loop import SimMode, SimPhase, SimReport


def random_state(seed):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=4)
    return VehicleState(rng.normal(size=3), rng.normal(size=3), q / np.linalg.norm(q),
                        rng.normal(size=3))


def test_odometry_frames_stamp_and_quaternion_order():
    yaw_90 = VehicleState(position=[1, 2, 3], orientation=[0, 0, math.sin(math.pi / 4),
                                                           math.cos(math.pi / 4)])
    msg = odometry_from_state(yaw_90, Time(sec=7, nanosec=250))
    assert msg.header.frame_id == 'map' and msg.child_frame_id == 'base_link'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 250)
    o = msg.pose.pose.orientation
    assert (o.x, o.y, o.z, o.w) == pytest.approx((0, 0, 0.7071067811865476, 0.7071067811865476))
    p = msg.pose.pose.position
    assert (p.x, p.y, p.z) == (1, 2, 3)
    custom = odometry_from_state(yaw_90, Time(), frame_id='world', child_frame_id='cf')
    assert (custom.header.frame_id, custom.child_frame_id) == ('world', 'cf')


def test_twist_is_in_the_body_frame():
    # Heading +y (yaw 90 deg) and flying along world +y: forward (+x) in the body frame.
    state = VehicleState(velocity=[0, 2, 0], angular_velocity=[0.1, 0.2, 0.3],
                         orientation=[0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)])
    twist = odometry_from_state(state, Time()).twist.twist
    assert (twist.linear.x, twist.linear.y, twist.linear.z) == pytest.approx((2, 0, 0))
    assert (twist.angular.x, twist.angular.y, twist.angular.z) == (0.1, 0.2, 0.3)
    general = random_state(3)
    twist = odometry_from_state(general, Time()).twist.twist
    expected = Rotation.from_quat(general.orientation).inv().apply(general.velocity)
    assert [twist.linear.x, twist.linear.y, twist.linear.z] == pytest.approx(expected)


@pytest.mark.parametrize('seed', range(5))
def test_the_graphs_odometry_decoder_reads_back_the_state(seed):
    state = random_state(seed)
    back = decode_odometry(serialize_message(odometry_from_state(state, Time())))
    for name in ('position', 'velocity', 'orientation', 'angular_velocity'):
        assert getattr(back, name) == pytest.approx(getattr(state, name), abs=1e-12)


def test_fill_odometry_reuses_the_message_and_sets_the_stamp():
    state = random_state(9)
    reference = odometry_from_state(state, Time(sec=12, nanosec=345678901))
    msg = odometry_from_state(VehicleState(), Time())
    values = np.concatenate([state.position, state.velocity, state.orientation,
                             state.angular_velocity]).tolist()
    fill_odometry(msg, values, 12_345_678_901)
    assert msg == reference


def test_rotor_speeds_message():
    msg = rotor_speeds_to_msg([1.0, 2.0, 3.0, 4.0], Time(sec=1, nanosec=2))
    assert isinstance(msg, RotorSpeeds) and msg.header.frame_id == 'base_link'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1, 2)
    assert msg.rotor_speeds.tolist() == [1.0, 2.0, 3.0, 4.0]
    with pytest.raises(ValueError, match='4 entries'):
        rotor_speeds_to_msg([1.0, 2.0], Time())


def test_clock():
    msg = clock_msg(3_000_000_007)
    assert isinstance(msg, Clock) and (msg.clock.sec, msg.clock.nanosec) == (3, 7)
    fill_clock(msg, 2_000_000)
    assert (msg.clock.sec, msg.clock.nanosec) == (0, 2_000_000)


def test_sim_status():
    report = SimReport(SimPhase.CRASHED, SimMode.REAL_TIME, True, 'crashed at ...',
                       1_500_000_000, 750, 3, 4.5)
    msg = sim_status_msg(report)
    assert msg.state == SimStatus.CRASHED and msg.mode == SimStatus.MODE_REAL_TIME
    assert msg.header.frame_id == 'map'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1, 500_000_000)
    assert (msg.sim_time_s, msg.steps, msg.command_timeouts) == (1.5, 750, 3)
    assert msg.on_ground and msg.message == 'crashed at ...' and msg.real_time_factor == 4.5
    idle = sim_status_msg(SimReport(SimPhase.IDLE, SimMode.LOCK_STEP, False, '', 0, 0, 0, 0.0))
    assert idle.state == SimStatus.IDLE and idle.mode == SimStatus.MODE_LOCK_STEP
