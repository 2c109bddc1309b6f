"""tf2_msgs, built by `make setup` like quad_msgs, is Jazzy's: its RIHS01 type hash (as rosidl
generated it, and as the middleware announces it for a publisher) equals the one rosbags' Jazzy
typestore computes from the official definition, so that tf tools, RViz, Foxglove and rosbag2
accept /tf and /tf_static."""
import json
import os

import pytest
from geometry_msgs.msg import TransformStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore
from tf2_msgs.msg import TFMessage

from quad_tools import bagtypes
from tests.ros_helpers import spin_until

TYPE_NAME = 'tf2_msgs/msg/TFMessage'


def jazzy_hash() -> str:
    return get_typestore(Stores.ROS2_JAZZY).hash_rihs01(TYPE_NAME)


def test_the_generated_type_hash_is_jazzys():
    description = json.loads(bagtypes.interface_file('tf2_msgs', 'TFMessage', '.json')
                             .read_text())
    generated = {h['type_name']: h['hash_string'] for h in description['type_hashes']}
    assert generated[TYPE_NAME] == jazzy_hash()
    assert bagtypes.type_hash(TYPE_NAME) == jazzy_hash()


def test_a_transform_round_trips_through_cdr():
    transform = TransformStamped()
    transform.header.frame_id, transform.child_frame_id = 'map', 'base_link'
    transform.header.stamp.sec, transform.header.stamp.nanosec = 12, 345
    transform.transform.translation.x = 1.5
    transform.transform.rotation.w = 1.0
    back = deserialize_message(serialize_message(TFMessage(transforms=[transform])), TFMessage)
    assert back.transforms == [transform]


@pytest.mark.ros
def test_the_middleware_announces_jazzys_hash(ros_context, ros_executor):
    import rclpy
    node = rclpy.create_node('tf_hash_probe', context=ros_context)
    ros_executor.add_node(node)
    topic = f'/tf_hash_probe_{os.getpid()}'
    node.create_publisher(TFMessage, topic, 10)
    assert spin_until(ros_executor, lambda: node.get_publishers_info_by_topic(topic), 10.0)
    assert str(node.get_publishers_info_by_topic(topic)[0].topic_type_hash) == jazzy_hash()
