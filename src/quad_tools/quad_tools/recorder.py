"""Record the node graph into a rosbag2 bag (MCAP storage, metadata version 9), as
`ros2 bag record` would: raw (serialized) subscriptions so the bytes are exactly what went over
DDS, subscription QoS adapted to the publishers (latched topics arrive even when published before
the recorder started), and per topic the offered QoS, type hash and message definition.

The bag only exists once closed (metadata.yaml is written by close()), so every user of
BagRecorder closes it in a finally block or on SIGINT/SIGTERM.
"""
import dataclasses
import os
import pathlib

import yaml
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy
from rosbags.rosbag2 import StoragePlugin, Writer

from quad_tools import bagtypes
from quad_tools.graph import is_hidden, subscription_qos, to_bag_qos, topic_types
from quad_tools.messages import MessageTypeError, message_class

# How often the recorder looks for new topics [s] (ros2 bag record polls every 100 ms).
DEFAULT_DISCOVERY_PERIOD_S = 0.1
# What Jazzy's rosbag2 writes as ros_distro (rosbags writes its own name).
ROS_DISTRO = os.environ.get('ROS_DISTRO', 'jazzy')
# custom_data key of the per-topic counts of messages lost before they were recorded.
LOST_MESSAGES_KEY = 'quadflight.lost_messages'


class RecorderError(RuntimeError):
    """The bag cannot be created or written."""


@dataclasses.dataclass
class RecordedTopic:
    """One topic in the bag: its type, connection and message count."""

    name: str
    type_name: str
    connection: object
    subscription: object
    count: int = 0
    lost: int = 0
    """messages the middleware reports lost before the recorder took them (message_lost)"""


class BagRecorder:
    """Records every topic a node sees (or the listed ones) into `path` until close().

    node      the rclpy node to subscribe with; its clock stamps the messages (sim time when the
              node uses sim time, as `ros2 bag record --use-sim-time`)
    path      the bag directory; must not exist yet
    topics    topic names to record, or None for every topic of the graph except the hidden ones
              (a token starting with '_', as rosbag2; quadflight's decimated copies for viewers,
              /_view/..., which the full-rate streams already hold); named, they are recorded
    """

    def __init__(self, node, path, topics=None, exclude=(),
                 discovery_period_s: float = DEFAULT_DISCOVERY_PERIOD_S):
        self._node = node
        self.path = pathlib.Path(path)
        if self.path.exists():
            raise RecorderError(f'{self.path} already exists: a bag is never overwritten')
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._wanted = None if topics is None else set(topics)
        self._exclude = set(exclude)
        self.topics = {}
        self.skipped = {}
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._closed = False
        self._timer = node.create_timer(discovery_period_s, self.discover)
        self.discover()

    def discover(self) -> None:
        """Subscribe to every wanted topic that has publishers and is not recorded yet."""
        if self._closed:
            return
        for name, type_name in topic_types(self._node).items():
            if name in self.topics or name in self.skipped or not self._is_wanted(name):
                continue
            publishers = self._node.get_publishers_info_by_topic(name)
            if publishers:
                self._record(name, type_name, publishers)

    def _is_wanted(self, name: str) -> bool:
        if name in self._exclude:
            return False
        if self._wanted is not None:
            return name in self._wanted
        return not is_hidden(name)  # as ros2 bag record: e.g. ros2cli's own, a node's internals

    def _record(self, name: str, type_name: str, publishers) -> None:
        try:
            cls = message_class(type_name)
            definition = bagtypes.message_definition(type_name)
        except (MessageTypeError, KeyError) as error:
            self.skipped[name] = f'type {type_name} unknown here: {error}'
            self._node.get_logger().warning(f'not recording {name}: {self.skipped[name]}')
            return
        offered = [info.qos_profile for info in publishers]
        graph_hash = str(publishers[0].topic_type_hash)
        connection = self._writer.add_connection(
            name, type_name, msgdef=definition,
            rihs01=graph_hash if graph_hash.startswith('RIHS01_') else bagtypes.type_hash(
                type_name),
            offered_qos_profiles=[to_bag_qos(profile) for profile in offered])
        topic = RecordedTopic(name, type_name, connection, None)
        qos = subscription_qos(offered)
        # On a latched topic (depth 1) a newer message replacing one not yet delivered is the
        # topic's meaning, not a loss; on a stream it is a hole in the recording.
        events = None if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else \
            SubscriptionEventCallbacks(
                message_lost=lambda info, topic=topic: self._lost(topic, info))
        topic.subscription = self._node.create_subscription(
            cls, name, lambda data, topic=topic: self._write(topic, data), qos, raw=True,
            event_callbacks=events)
        self.topics[name] = topic

    def _write(self, topic: RecordedTopic, data: bytes) -> None:
        if self._closed:
            return
        self._writer.write(topic.connection, self._node.get_clock().now().nanoseconds, data)
        topic.count += 1

    def _lost(self, topic: RecordedTopic, info) -> None:
        topic.lost = info.total_count
        self._node.get_logger().warning(
            f'{topic.name}: {info.total_count_change} message(s) lost before they could be '
            f'recorded ({info.total_count} in all): the recorder is starved of CPU')

    def lost(self) -> dict:
        """Topic name -> messages lost so far, for the topics that lost any."""
        return {name: topic.lost for name, topic in self.topics.items() if topic.lost}

    def counts(self) -> dict:
        """Topic name -> messages recorded so far."""
        return {name: topic.count for name, topic in self.topics.items()}

    def close(self) -> None:
        """Stop recording and finish the bag (writes metadata.yaml). Safe to call twice."""
        if self._closed:
            return
        self._closed = True
        self._node.destroy_timer(self._timer)
        for topic in self.topics.values():
            self._node.destroy_subscription(topic.subscription)
        lost = self.lost()
        if lost:
            # rosbag2's custom_data: a string map kept with the bag, so the gap is never silent.
            self._writer.set_custom_data(LOST_MESSAGES_KEY, ', '.join(
                f'{name}: {count}' for name, count in sorted(lost.items())))
        self._writer.close()
        _set_ros_distro(self.path / 'metadata.yaml', ROS_DISTRO)


def lost_messages(bag_path) -> dict:
    """Topic -> messages the recorder of a closed bag reported lost ({} when none)."""
    metadata = yaml.safe_load((pathlib.Path(bag_path) / 'metadata.yaml').read_text())
    text = (metadata['rosbag2_bagfile_information'].get('custom_data') or {}).get(
        LOST_MESSAGES_KEY, '')
    return {name: int(count) for name, count in
            (item.rsplit(': ', 1) for item in text.split(', ') if item)}


def _set_ros_distro(metadata_path: pathlib.Path, distro: str) -> None:
    """Write the distro into metadata.yaml as rosbag2 does; the rest stays as rosbags wrote it."""
    metadata = yaml.safe_load(metadata_path.read_text())
    metadata['rosbag2_bagfile_information']['ros_distro'] = distro
    metadata_path.write_text(yaml.safe_dump(metadata, sort_keys=False))
