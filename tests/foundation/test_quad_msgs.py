"""Every quad_msgs type imports, round-trips through CDR serialization and crosses processes."""
import os
import pathlib
import signal
import subprocess
import sys

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from quad_common.qos import LATCHED
from tests.foundation.msg_samples import MESSAGE_TYPES, sample
from tests.ros_helpers import spin_until

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]


def fields_equal(a, b) -> bool:
    """Deep equality of two messages, comparing array fields element-wise."""
    if type(a) is not type(b):
        return False
    if not hasattr(a, 'get_fields_and_field_types'):
        if isinstance(a, (np.ndarray, list, tuple)) or hasattr(a, 'typecode'):
            return np.array_equal(np.asarray(a), np.asarray(b))
        return a == b
    return all(fields_equal(getattr(a, f), getattr(b, f)) for f in a.get_fields_and_field_types())


@pytest.mark.parametrize('type_name', MESSAGE_TYPES)
def test_round_trip_through_serialization(type_name):
    msg = sample(type_name)
    data = serialize_message(msg)
    back = deserialize_message(data, type(msg))
    assert fields_equal(msg, back)
    assert not fields_equal(type(msg)(), back), 'the sample must differ from the default'


def test_coefficient_layout_is_documented_in_the_msg():
    text = (REPOSITORY / 'src/quad_msgs/msg/PolynomialTrajectory.msg').read_text()
    assert 'i * (order + 1) + k' in text and 'lowest order first' in text


@pytest.mark.ros
def test_every_type_crosses_processes(ros_context, ros_executor):
    import rclpy
    prefix = f'/quad_msgs_test_{os.getpid()}'
    node = rclpy.create_node('sample_listener', context=ros_context)
    ros_executor.add_node(node)
    received = {}
    for name in MESSAGE_TYPES:
        node.create_subscription(type(sample(name)), f'{prefix}/{name}',
                                 lambda msg, name=name: received.setdefault(name, msg), LATCHED)
    child = subprocess.Popen([sys.executable, '-m', 'tests.foundation.publish_samples', prefix],
                             cwd=REPOSITORY)
    try:
        assert spin_until(ros_executor, lambda: len(received) == len(MESSAGE_TYPES), 30.0), (
            f'never received: {sorted(set(MESSAGE_TYPES) - set(received))}')
    finally:
        child.send_signal(signal.SIGINT)
        child.wait(timeout=10)
    for name in MESSAGE_TYPES:
        assert fields_equal(received[name], sample(name)), name
