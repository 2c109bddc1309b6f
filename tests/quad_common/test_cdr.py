"""odometry_fields reads what rclpy serialized, for any frame names and values."""
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message

from quad_common.cdr import CdrError, odometry_fields

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
names = st.text(alphabet=st.characters(codec='utf-8', exclude_characters='\x00'), max_size=12)


@settings(derandomize=True, max_examples=200, deadline=None)
@given(names, names, st.lists(finite, min_size=13, max_size=13),
       st.integers(0, 2 ** 31 - 1), st.integers(0, 999_999_999))
def test_fields_equal_what_was_serialized(frame, child, values, seconds, nanoseconds):
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = frame, child
    msg.header.stamp.sec, msg.header.stamp.nanosec = seconds, nanoseconds
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z, w.x, w.y, w.z = values
    msg.pose.covariance[7] = msg.twist.covariance[35] = 1.5  # never read as a field
    fields = odometry_fields(serialize_message(msg))
    assert fields.stamp_ns == seconds * 1_000_000_000 + nanoseconds
    assert (fields.frame_id, fields.child_frame_id) == (frame, child)
    assert fields.position + fields.orientation + fields.linear + fields.angular == \
        tuple(values)


@pytest.mark.parametrize('data', [b'', b'\x00\x01\x00\x00', b'\x00\x01\x00\x00' + b'\x00' * 20,
                                  serialize_message(Odometry())[:-8]])
def test_truncated_bytes_are_refused(data):
    with pytest.raises(CdrError):
        odometry_fields(data)


def test_header_stamp_of_any_stamped_message():
    from quad_msgs.msg import RotorSpeeds

    from quad_common.cdr import header_stamp_ns
    msg = RotorSpeeds()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 250
    assert header_stamp_ns(serialize_message(msg)) == 7_000_000_250
    with pytest.raises(CdrError):
        header_stamp_ns(b'\x00\x01')
