"""Graph introspection shared by the recorder and the topic tools: which topics exist, with which
types, and the subscription QoS that matches what their publishers offer (as ros2cli and rosbag2
adapt it, so latched topics are received even when published before the subscriber existed)."""
import time

from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)

from quad_common.stamps import NANOSECONDS_PER_SECOND

# The ROS graph's clock topic (rosgraph_msgs/Clock), which use_sim_time nodes follow.
CLOCK_TOPIC = '/clock'
# A latched topic carries its last message; a few are kept in case several publishers offer one.
LATCHED_SUBSCRIPTION_DEPTH = 10
# A player's queue for a stream.
STREAM_PUBLISHER_DEPTH = 1000


def is_hidden(topic: str) -> bool:
    """Whether a topic is hidden by the ROS convention: one of its tokens starts with '_'."""
    return any(token.startswith('_') for token in topic.split('/'))


def subscription_qos(publisher_profiles) -> QoSProfile:
    """The QoS that receives from every offered profile: transient-local only when all publishers
    are (then their last messages arrive late too), reliable only when all are reliable. Streams
    are kept whole (KEEP_ALL): a recorder that falls behind for a moment queues, not drops."""
    profiles = list(publisher_profiles)
    latched = bool(profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST if latched else HistoryPolicy.KEEP_ALL,
        depth=LATCHED_SUBSCRIPTION_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def publisher_qos(bag_profiles) -> QoSProfile:
    """The QoS a player offers for a recorded topic: what the recorded publishers offered."""
    profiles = list(bag_profiles)
    latched = bool(profiles) and all(
        p.durability == QosDurability.TRANSIENT_LOCAL for p in profiles)
    reliable = all(p.reliability != QosReliability.BEST_EFFORT for p in profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1 if latched else STREAM_PUBLISHER_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _bag_time(duration: Duration) -> QosTime:
    seconds, nanoseconds = divmod(duration.nanoseconds, NANOSECONDS_PER_SECOND)
    return QosTime(seconds, nanoseconds)


def to_bag_qos(profile: QoSProfile) -> Qos:
    """An rclpy QoS profile in the form rosbag2 stores in metadata.yaml (rmw enum values)."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=profile.depth,
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_bag_time(profile.deadline),
        lifespan=_bag_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_bag_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


def from_bag_qos(qos: Qos) -> QoSProfile:
    """Inverse of to_bag_qos (unknown history becomes KEEP_LAST)."""
    history = HistoryPolicy(qos.history.value)
    if history not in (HistoryPolicy.KEEP_LAST, HistoryPolicy.KEEP_ALL):
        history = HistoryPolicy.KEEP_LAST
    return QoSProfile(
        history=history, depth=max(qos.depth, 1),
        reliability=ReliabilityPolicy(qos.reliability.value),
        durability=DurabilityPolicy(qos.durability.value),
        liveliness=LivelinessPolicy(qos.liveliness.value),
    )


def topic_types(node) -> dict:
    """Topic name -> its single type name, for every topic the node currently sees."""
    return {name: types[0] for name, types in node.get_topic_names_and_types() if types}


def wait_for_publishers(node, executor, topic: str, timeout_s: float):
    """The publisher endpoint infos of `topic` once at least one exists, or [] at timeout."""
    deadline = time.monotonic() + timeout_s
    while True:
        infos = node.get_publishers_info_by_topic(topic)
        if infos or time.monotonic() >= deadline:
            return infos
        executor.spin_once(timeout_sec=0.05)
