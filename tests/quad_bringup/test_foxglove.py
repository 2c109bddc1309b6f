"""The Foxglove bridge on its own, spoken to by the tests' protocol client: every topic advertised
with its ros2msg schema and CDR encoding, raw bytes forwarded, latched messages sent to late
subscribers, one subscription per watched stream whatever the number of clients and none while
nobody watches, streams decimated on the sim-time grid, times from /clock, client messages
republished; a stream with a copy for viewers (/_view/...) is read from the copy, never from the
full-rate stream, and from the stream again once the copy is gone."""
import time

import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock

from quad_bringup.view.foxglove_bridge import BRIDGE_NODE, FoxgloveBridge, ros_arguments
from quad_common.names import view_topic
from quad_common.qos import LATCHED, STREAM, VIEW
from quad_common.stamps import set_stamp, stamp_to_nanoseconds
from quad_tools import bagtypes
from tests.foundation.msg_samples import sample
from tests.foxglove_client import FoxgloveClient

pytestmark = pytest.mark.ros
PREFIX = '/foxglove_test'
STATUS, ODOM, GOAL = f'{PREFIX}/status', f'{PREFIX}/odom', f'{PREFIX}/goal'
ODOM_PERIOD_NS = 10_000_000   # 100 Hz of sim time, decimated to the bridge's 50 Hz


def spin_and_poll(executor, clients, predicate, timeout_s=20.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.005)
        for client in clients:
            client.poll(0.0)
    return True


def bridge_subscriptions(node, topic) -> int:
    infos = node.get_subscriptions_info_by_topic(topic)
    return sum(info.node_name.startswith(BRIDGE_NODE) for info in infos)


@pytest.fixture
def graph(ros_context, ros_executor):
    import rclpy
    bridge = FoxgloveBridge(context=ros_context, cli_args=ros_arguments(0, stream_rate_hz=50.0))
    talker = rclpy.create_node('foxglove_talker', context=ros_context)
    for node in (bridge, talker):
        ros_executor.add_node(node)
    yield bridge, talker
    bridge.close()


def test_the_bridge_speaks_foxglove_to_every_client(graph, ros_executor):
    bridge, talker = graph
    status = sample('PlannerStatus')
    talker.create_publisher(type(status), STATUS, LATCHED).publish(status)
    odom_pub = talker.create_publisher(Odometry, ODOM, STREAM)
    clock_pub = talker.create_publisher(Clock, '/clock', STREAM)
    clock_pub.publish(Clock())
    assert spin_and_poll(ros_executor, [], lambda: {STATUS, ODOM, '/clock'} <= set(
        bridge.view.topics))
    url = f'ws://127.0.0.1:{bridge.view.port}'
    first, second = FoxgloveClient(url), FoxgloveClient(url)
    clients = [first, second]
    assert spin_and_poll(ros_executor, clients, lambda: all(
        {STATUS, ODOM} <= set(c.topics) for c in clients))
    assert set(first.server_info['capabilities']) >= {'time', 'clientPublish'}
    assert 'cdr' in first.server_info['supportedEncodings']
    for topic, type_name in ((STATUS, 'quad_msgs/msg/PlannerStatus'),
                             (ODOM, 'nav_msgs/msg/Odometry')):
        channel = first.topics[topic]
        assert (channel['encoding'], channel['schemaEncoding']) == ('cdr', 'ros2msg')
        assert channel['schemaName'] == type_name
        assert channel['schema'] == bagtypes.message_definition(type_name)
    # Nobody watches the stream yet: the bridge has not subscribed to it.
    assert ODOM not in bridge.subscriptions_by_topic and bridge_subscriptions(talker, ODOM) == 0

    for client in clients:
        client.subscribe([STATUS, ODOM, '/clock'])
    assert spin_and_poll(ros_executor, clients, lambda: all(
        c.messages.get(STATUS) for c in clients) and bridge_subscriptions(talker, ODOM) == 1
        and odom_pub.get_subscription_count() == 1)
    # Compared decoded: CDR leaves its alignment padding unspecified (rmw's serializer does not
    # zero it), so equal messages need not have equal bytes.
    assert [deserialize_message(c.messages[STATUS][0][1], type(status)) for c in clients] == \
        [status] * 2

    sent = []
    for step in range(100):  # 1 s of sim time: every odometry after the clock of its stamp
        stamp_ns = step * ODOM_PERIOD_NS
        clock = Clock()
        set_stamp(clock.clock, stamp_ns)
        clock_pub.publish(clock)
        assert spin_and_poll(ros_executor, clients,
                             lambda: bridge.now_ns() == stamp_ns, 5.0), step
        msg = Odometry()
        set_stamp(msg.header.stamp, stamp_ns)
        msg.pose.pose.position.x = float(step)
        odom_pub.publish(msg)
        sent.append(msg)
        assert spin_and_poll(ros_executor, clients,
                             lambda: bridge.view.topics[ODOM].offered == step + 1, 5.0), step
    assert spin_and_poll(ros_executor, clients,
                         lambda: all(len(c.messages.get(ODOM, ())) >= 50 for c in clients))
    spin_and_poll(ros_executor, clients, lambda: False, 0.3)  # nothing more may come
    for client in clients:
        received = client.messages[ODOM]
        decoded = [deserialize_message(payload, Odometry) for _, payload in received]
        assert [stamp_to_nanoseconds(m.header.stamp) for m in decoded] == \
            [log_time for log_time, _ in received] == list(range(0, 10 ** 9, 20_000_000))
        assert decoded == sent[::2]
        # The server's time: the bridge's clock when it sampled, at most one per 20 ms.
        assert client.times == sorted(client.times) and client.times[-1] >= 98 * ODOM_PERIOD_NS
        assert set(client.times) <= set(range(0, 10 ** 9, ODOM_PERIOD_NS))

    goals = []
    talker.create_subscription(PoseStamped, GOAL, goals.append, STREAM)
    goal = PoseStamped()
    goal.header.frame_id = 'map'
    goal.pose.position.x, goal.pose.position.z = 4.0, 2.0
    channel = first.advertise(GOAL, 'geometry_msgs/msg/PoseStamped')
    assert spin_and_poll(ros_executor, clients, lambda: talker.get_publishers_info_by_topic(GOAL))
    spin_and_poll(ros_executor, clients, lambda: False, 0.5)  # let the subscription match
    first.publish(channel, serialize_message(goal))
    assert spin_and_poll(ros_executor, clients, lambda: goals)
    assert goals == [goal]

    for client in clients:
        client.close()
    assert spin_and_poll(ros_executor, [], lambda: ODOM not in bridge.subscriptions_by_topic
                         and bridge_subscriptions(talker, ODOM) == 0)
    assert STATUS in bridge.subscriptions_by_topic, 'latched topics stay subscribed'


def test_a_stream_with_a_copy_for_viewers_is_read_from_the_copy(graph, ros_executor):
    bridge, talker = graph
    copy = view_topic(ODOM)
    odom_pub = talker.create_publisher(Odometry, ODOM, STREAM)
    copy_pub = talker.create_publisher(Odometry, copy, VIEW)
    assert spin_and_poll(ros_executor, [], lambda: ODOM in bridge.view.topics
                         and bridge.copies.get(ODOM, ('',))[0] == copy)
    client = FoxgloveClient(f'ws://127.0.0.1:{bridge.view.port}')
    assert spin_and_poll(ros_executor, [client], lambda: ODOM in client.topics)
    assert copy not in bridge.view.topics and copy not in client.topics, 'hidden: not advertised'
    client.subscribe([ODOM])
    assert spin_and_poll(ros_executor, [client], lambda: copy_pub.get_subscription_count() == 1)
    assert bridge_subscriptions(talker, copy) == 1 and bridge.sources[ODOM] == copy
    assert bridge_subscriptions(talker, ODOM) == 0 and odom_pub.get_subscription_count() == 0, \
        'no reader of the view on the full-rate stream'

    for step in range(10):  # the full-rate stream (x < 0) reaches the view only by its copy
        full, decimated = Odometry(), Odometry()
        set_stamp(full.header.stamp, step * ODOM_PERIOD_NS)
        full.pose.pose.position.x = -1.0
        odom_pub.publish(full)
        if step % 2 == 0:
            set_stamp(decimated.header.stamp, step * ODOM_PERIOD_NS)
            decimated.pose.pose.position.x = float(step)
            copy_pub.publish(decimated)
            assert spin_and_poll(ros_executor, [client], lambda: bridge.view.topics[
                ODOM].offered == step // 2 + 1, 5.0), step
    assert spin_and_poll(ros_executor, [client], lambda: len(client.messages.get(ODOM, ())) >= 5)
    received = [deserialize_message(p, Odometry) for _, p in client.messages[ODOM]]
    assert [m.pose.pose.position.x for m in received] == [0.0, 2.0, 4.0, 6.0, 8.0]

    talker.destroy_publisher(copy_pub)  # e.g. a node with view_rate_hz 0: the stream itself
    assert spin_and_poll(ros_executor, [client], lambda: bridge.sources.get(ODOM) == ODOM
                         and odom_pub.get_subscription_count() == 1)
    assert bridge_subscriptions(talker, copy) == 0
    client.close()


def test_a_late_client_gets_the_latched_messages(graph, ros_executor):
    bridge, talker = graph
    status = sample('PlannerStatus')
    talker.create_publisher(type(status), STATUS, LATCHED).publish(status)
    assert spin_and_poll(ros_executor, [], lambda: bridge.view.topics.get(STATUS)
                         and bridge.view.topics[STATUS].last is not None)
    late = FoxgloveClient(f'ws://127.0.0.1:{bridge.view.port}')
    assert spin_and_poll(ros_executor, [late], lambda: STATUS in late.topics)
    late.subscribe([STATUS])
    assert spin_and_poll(ros_executor, [late], lambda: late.messages.get(STATUS))
    assert deserialize_message(late.messages[STATUS][0][1], type(status)) == status
    late.close()


def test_a_taken_port_is_a_one_line_start_up_error(graph, ros_context):
    from quad_tools.foxglove_view import FoxgloveViewError
    bridge, _ = graph
    with pytest.raises(FoxgloveViewError, match=f'cannot serve Foxglove on 127.0.0.1:'
                       f'{bridge.view.port}'):
        FoxgloveBridge(context=ros_context, cli_args=ros_arguments(bridge.view.port))
