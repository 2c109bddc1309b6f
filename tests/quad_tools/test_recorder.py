"""The recorder writes a real rosbag2 bag: MCAP, metadata version 9, the bytes that went over DDS,
offered QoS, type hashes and definitions; latched topics published before it started included."""
import json
import pathlib
import sys

import pytest
import rclpy
import yaml
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader

from quad_common.qos import LATCHED, STREAM
from quad_tools import bagtypes
from quad_tools.recorder import BagRecorder, RecorderError, lost_messages
from tests.foundation.msg_samples import sample
from tests.ros_helpers import spin_until

pytestmark = pytest.mark.ros


def installed_hash(type_name: str) -> str:
    package, _, name = type_name.split('/')
    description = json.loads(bagtypes.interface_file(package, name, '.json').read_text())
    return next(h['hash_string'] for h in description['type_hashes']
                if h['type_name'] == type_name)


@pytest.mark.parametrize('type_name', ['quad_msgs/msg/PolynomialTrajectory',
                                       'quad_msgs/msg/RotorSpeeds', 'nav_msgs/msg/Odometry',
                                       'visualization_msgs/msg/MarkerArray',
                                       'rosgraph_msgs/msg/Clock'])
def test_type_hashes_equal_the_installed_type_descriptions(type_name):
    assert bagtypes.type_hash(type_name) == installed_hash(type_name)
    assert bagtypes.message_definition(type_name).strip()


def record_graph(context, executor, path, prefix):
    talker = rclpy.create_node('talker', context=context)
    recorder_node = rclpy.create_node('recorder', context=context)
    executor.add_node(talker)
    executor.add_node(recorder_node)
    status = sample('PlannerStatus')
    latched = talker.create_publisher(type(status), f'{prefix}/status', LATCHED)
    latched.publish(status)  # before the recorder exists: must still be recorded
    stream = talker.create_publisher(Odometry, f'{prefix}/odom', STREAM)
    recorder = BagRecorder(recorder_node, path, topics=[f'{prefix}/status', f'{prefix}/odom'])
    assert spin_until(executor, lambda: len(recorder.topics) == 2, 20.0), recorder.topics
    # Reliable streams reach a matched subscription; wait for the match before sending.
    assert spin_until(executor, lambda: stream.get_subscription_count() > 0, 10.0)
    sent = []
    for i in range(50):
        msg = Odometry()
        msg.header.frame_id = 'map'
        msg.pose.pose.position.x = float(i)
        stream.publish(msg)
        sent.append(msg)
        executor.spin_once(timeout_sec=0.001)
    # The latched status arrives by its own (transient-local) path: wait for it too.
    assert spin_until(executor, lambda: recorder.counts() == {f'{prefix}/odom': 50,
                                                              f'{prefix}/status': 1}, 20.0), \
        recorder.counts()
    recorder.close()
    assert lost_messages(path) == {}
    return status, sent


def test_bag_holds_what_was_sent(ros_context, ros_executor, tmp_path):
    prefix = '/recorder_test'
    path = tmp_path / 'bag'
    status, sent = record_graph(ros_context, ros_executor, path, prefix)

    metadata = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert metadata['version'] == 9 and metadata['storage_identifier'] == 'mcap'
    assert metadata['ros_distro'] == 'jazzy'
    assert all(pathlib.Path(path / f).suffix == '.mcap' for f in metadata['relative_file_paths'])
    topics = {t['topic_metadata']['name']: t for t in metadata['topics_with_message_count']}
    odom = topics[f'{prefix}/odom']['topic_metadata']
    assert odom['type_description_hash'] == installed_hash('nav_msgs/msg/Odometry')
    assert odom['offered_qos_profiles'][0]['durability'] == 'volatile'
    latched = topics[f'{prefix}/status']['topic_metadata']
    assert latched['offered_qos_profiles'][0]['durability'] == 'transient_local'
    assert latched['offered_qos_profiles'][0]['reliability'] == 'reliable'

    with Reader(path) as reader:
        by_topic = {}
        for connection, _, data in reader.messages():
            by_topic.setdefault(connection.topic, []).append((connection, data))
    # Compared as messages: CDR alignment padding is not specified, so two serializations of
    # one message may differ in those bytes.
    got = [deserialize_message(data, Odometry) for _, data in by_topic[f'{prefix}/odom']]
    assert [m.pose.pose.position.x for m in got] == [m.pose.pose.position.x for m in sent]
    assert all(m.header.frame_id == 'map' for m in got)
    connection, data = by_topic[f'{prefix}/status'][0]
    assert deserialize_message(data, type(status)).message == status.message
    definition = connection.msgdef.data
    assert 'uint8 ERROR_GOAL_OCCUPIED=6' in definition and 'std_msgs/Header header' in definition
    assert 'MSG: geometry_msgs/Point' in definition, 'dependencies are included'
    independent = bagtypes.typestore().deserialize_cdr(data, connection.msgtype)
    assert independent.error_code == status.error_code


def test_lost_messages_are_kept_with_the_bag(ros_context, ros_executor, tmp_path):
    """What the middleware reports lost (message_lost events) ends up in custom_data."""
    import types
    node = rclpy.create_node('recorder', context=ros_context)
    talker = rclpy.create_node('talker', context=ros_context)
    ros_executor.add_node(talker)
    ros_executor.add_node(node)
    talker.create_publisher(Odometry, '/lost_test/odom', STREAM)
    recorder = BagRecorder(node, tmp_path / 'bag', topics=['/lost_test/odom'])
    assert spin_until(ros_executor, lambda: recorder.topics, 10.0)
    topic = recorder.topics['/lost_test/odom']
    recorder._lost(topic, types.SimpleNamespace(total_count=7, total_count_change=7))
    assert recorder.lost() == {'/lost_test/odom': 7}
    recorder.close()
    assert lost_messages(tmp_path / 'bag') == {'/lost_test/odom': 7}


def test_existing_bag_is_never_overwritten(ros_context, tmp_path):
    node = rclpy.create_node('recorder', context=ros_context)
    try:
        (tmp_path / 'bag').mkdir()
        with pytest.raises(RecorderError, match='already exists'):
            BagRecorder(node, tmp_path / 'bag')
    finally:
        node.destroy_node()


def test_record_cli_rejects_an_existing_bag(tmp_path):
    import subprocess
    (tmp_path / 'bag').mkdir()
    result = subprocess.run([str(pathlib.Path(sys.prefix) / 'bin' / 'quad-record'), '-o',
                             str(tmp_path / 'bag')], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert 'already exists' in result.stderr and 'Traceback' not in result.stderr
