"""decode_odometry, the one Odometry decoder of the graph: the CDR fast path against rclpy's own
deserialisation on random messages, the world velocity against scipy's rotations, and the
errors for what it refuses."""
# Tolerances: decoding rotates a velocity by a unit quaternion (a few products of unit terms: ~10
# eps of the velocity) and normalises the quaternion (an ulp: atol 1e-15, 4.5 eps), against
# scipy's and numpy's formulas.
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from scipy.spatial.transform import Rotation

from quad_common.odometry import OdometryError, decode_odometry

finite = st.floats(-1e3, 1e3, allow_nan=False, width=64)
unit_part = st.floats(-1.0, 1.0, allow_nan=False, width=64)


def odometry(values, stamp=(3, 250), frame='map') -> Odometry:
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = frame, 'base_link'
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z, w.x, w.y, w.z = values
    msg.pose.covariance[3] = msg.twist.covariance[30] = -2.5  # never read
    return msg


@settings(derandomize=True, max_examples=200, deadline=None)
@given(st.lists(finite, min_size=3, max_size=3), st.lists(unit_part, min_size=4, max_size=4),
       st.lists(finite, min_size=6, max_size=6), st.integers(0, 2 ** 31 - 1),
       st.integers(0, 999_999_999))
def test_decoding_equals_rclpys_deserialisation(position, quaternion, twist, sec, nanosec):
    if np.linalg.norm(quaternion) < 1e-3:
        quaternion = [0.0, 0.0, 0.0, 1.0]
    data = serialize_message(odometry(position + quaternion + twist, (sec, nanosec)))
    reference = deserialize_message(data, Odometry)
    motion = decode_odometry(data)
    assert motion.stamp_ns == reference.header.stamp.sec * 10 ** 9 + reference.header.stamp.nanosec
    p, o = reference.pose.pose.position, reference.pose.pose.orientation
    assert motion.position == (p.x, p.y, p.z)
    q = np.array([o.x, o.y, o.z, o.w])
    np.testing.assert_allclose(motion.orientation, q / np.linalg.norm(q), rtol=0, atol=1e-15)
    w = reference.twist.twist.angular
    assert motion.angular_velocity == (w.x, w.y, w.z)
    # The twist is in the body frame: the world velocity is R(q) v (scipy is x, y, z, w too).
    linear = reference.twist.twist.linear
    expected = Rotation.from_quat(q).apply([linear.x, linear.y, linear.z])
    np.testing.assert_allclose(motion.velocity, expected, rtol=1e-12, atol=1e-12)


def test_refuses_another_frame_bad_bytes_non_finite_values_and_a_zero_quaternion():
    values = [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0]
    with pytest.raises(OdometryError, match="'odom' is not 'map'"):
        decode_odometry(serialize_message(odometry(values, frame='odom')))
    assert decode_odometry(serialize_message(odometry(values, frame='odom')), 'odom')
    with pytest.raises(OdometryError, match='not a serialized nav_msgs/Odometry'):
        decode_odometry(b'\x00\x01\x00\x00\x01')
    for index, bad in ((1, math.nan), (12, math.inf)):
        broken = list(values)
        broken[index] = bad
        with pytest.raises(OdometryError, match='non-finite'):
            decode_odometry(serialize_message(odometry(broken)))
    zero = values[:3] + [0.0] * 4 + values[7:]
    with pytest.raises(OdometryError, match='zero quaternion'):
        decode_odometry(serialize_message(odometry(zero)))
