"""Stamps are exact to the nanosecond; the ROS environment defaults keep user choices."""
import sys

import pytest
from builtin_interfaces.msg import Time
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_common.arrays import as_double_array
from quad_common.ros_env import configure_ros_environment
from quad_common.stamp_messages import nanoseconds_to_stamp, seconds_to_stamp
from quad_common.stamps import stamp_to_nanoseconds, stamp_to_seconds


@settings(derandomize=True, max_examples=200)
@given(st.integers(min_value=0, max_value=2 ** 62))
def test_nanoseconds_round_trip(nanoseconds):
    stamp = nanoseconds_to_stamp(nanoseconds)
    assert 0 <= stamp.nanosec < 1_000_000_000
    assert stamp_to_nanoseconds(stamp) == nanoseconds


def test_seconds_conversion_rounds_to_the_nearest_nanosecond():
    assert seconds_to_stamp(1.5) == Time(sec=1, nanosec=500_000_000)
    assert seconds_to_stamp(0.002) == Time(sec=0, nanosec=2_000_000)
    assert stamp_to_seconds(Time(sec=3, nanosec=250_000_000)) == 3.25


def test_negative_stamps_are_refused():
    with pytest.raises(ValueError, match='negative'):
        seconds_to_stamp(-0.1)


def test_environment_defaults_keep_user_values():
    env = configure_ros_environment({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'})
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'
    assert sys.prefix in env['AMENT_PREFIX_PATH'].split(':')
    env = configure_ros_environment({'AMENT_PREFIX_PATH': '/opt/ros/jazzy'})
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert env['AMENT_PREFIX_PATH'].split(':') == ['/opt/ros/jazzy', sys.prefix]
    assert configure_ros_environment(dict(env)) == env, 'idempotent'


def test_double_array_is_flat_and_exact():
    values = as_double_array([[1.0, 2.5], [3.0, 1e-300]])
    assert values.typecode == 'd' and list(values) == [1.0, 2.5, 3.0, 1e-300]
