"""quad-bag and quad-topic against live nodes on the private domain."""
import pathlib
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock
from rosbags.rosbag2 import StoragePlugin, Writer
from std_msgs.msg import String

from quad_common.qos import LATCHED, STREAM
from quad_common.stamps import stamp_to_nanoseconds
from quad_tools import bagtypes
from quad_tools.bag import BagError, format_summary, play, summarize
from quad_tools.graph import to_bag_qos
from quad_tools.topic import rate_statistics
from tests.ros_helpers import spin_until

BIN = pathlib.Path(sys.prefix) / 'bin'
pytestmark = pytest.mark.ros


def run_tool(*args, timeout=60):
    return subprocess.run([str(BIN / args[0]), *args[1:]], capture_output=True, text=True,
                          timeout=timeout)


def write_bag(path, period_ns=50_000_000, count=10):
    """A bag with a latched status and a 20 Hz stream of strings."""
    from rclpy.serialization import serialize_message
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {}
        for topic, qos in (('/tools_test/latched', LATCHED), ('/tools_test/chatter', STREAM)):
            connections[topic] = writer.add_connection(
                topic, 'std_msgs/msg/String', msgdef=bagtypes.message_definition(
                    'std_msgs/msg/String'), rihs01=bagtypes.type_hash('std_msgs/msg/String'),
                offered_qos_profiles=[to_bag_qos(qos)])
        writer.write(connections['/tools_test/latched'], 1_000,
                     serialize_message(String(data='latched')))
        for i in range(count):
            writer.write(connections['/tools_test/chatter'], 2_000 + i * period_ns,
                         serialize_message(String(data=f'chatter {i}')))


def test_info_reports_topics_counts_and_duration(tmp_path):
    write_bag(tmp_path / 'bag')
    summary = summarize(tmp_path / 'bag')
    assert {t.name: t.count for t in summary.topics} == {
        '/tools_test/chatter': 10, '/tools_test/latched': 1}
    assert summary.storage == 'mcap' and summary.duration_ns == 9 * 50_000_000 + 1_000
    result = run_tool('quad-bag', 'info', str(tmp_path / 'bag'))
    assert result.returncode == 0, result.stderr
    assert result.stdout == format_summary(summary) + '\n'
    assert 'Topic: /tools_test/chatter' in result.stdout and 'Count: 10' in result.stdout


def test_bag_errors_are_one_line(tmp_path):
    result = run_tool('quad-bag', 'info', str(tmp_path / 'missing'))
    assert result.returncode == 2 and 'no metadata.yaml' in result.stderr
    assert 'Traceback' not in result.stderr
    write_bag(tmp_path / 'bag')
    with pytest.raises(BagError, match='no topic'):
        play(tmp_path / 'bag', topics=['/nope'], wait_s=0.0)
    with pytest.raises(BagError, match='rate'):
        play(tmp_path / 'bag', rate=0.0)


def test_play_republishes_with_timing_and_latching(ros_context, ros_executor, tmp_path):
    write_bag(tmp_path / 'bag')
    listener = rclpy.create_node('listener', context=ros_context)
    ros_executor.add_node(listener)
    chatter, clock = [], []
    listener.create_subscription(String, '/tools_test/chatter',
                                 lambda m: chatter.append((time.monotonic(), m.data)), STREAM)
    listener.create_subscription(Clock, '/clock',
                                 lambda m: clock.append(stamp_to_nanoseconds(m.clock)), STREAM)
    result = {}
    player = threading.Thread(target=lambda: result.setdefault(
        'count', play(tmp_path / 'bag', rate=2.0, wait_s=1.0, context=ros_context)))
    player.start()
    assert spin_until(ros_executor, lambda: len(chatter) == 10, 30.0), chatter
    player.join(timeout=30)
    assert result['count'] == 11
    assert [data for _, data in chatter] == [f'chatter {i}' for i in range(10)]
    # At rate 2 the 0.45 s of recorded chatter take at least 0.225 s (sleeping is never early).
    assert chatter[-1][0] - chatter[0][0] >= 0.45 / 2 - 0.01
    # /clock from the bag's timeline, from its first message to its last, at most one per
    # 10 ms (100 Hz) of bag time and ticking while the player waits between messages.
    spin_until(ros_executor, lambda: False, 0.2)
    assert clock[0] == 1_000 and 450_000_000 <= clock[-1] <= 450_002_000
    assert clock == sorted(clock) and len({c // 10_000_000 for c in clock}) == len(clock)
    # Between two messages the player sleeps in steps of one tick: the ticks it sends then are
    # at times no message has. How many depends on how late the machine wakes it (under load a
    # sleep of 5 ms took over 20), so the test asks for one, not for a rate.
    message_stamps = {1_000, *(2_000 + i * 50_000_000 for i in range(10))}
    assert set(clock) - message_stamps, 'the clock ticks between the 20 Hz messages too'


def test_rate_statistics():
    rate, low, high, deviation = rate_statistics([0.0, 0.1, 0.2, 0.4])
    assert rate == pytest.approx(1 / (0.4 / 3))
    assert (low, high) == (pytest.approx(0.1), pytest.approx(0.2))
    assert deviation == pytest.approx(0.04714045)


class Spinner:
    """Spin an executor in a thread while a tool runs in a subprocess."""

    def __init__(self, context):
        self.executor = SingleThreadedExecutor(context=context)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run)

    def _run(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.02)

    def __enter__(self):
        self._thread.start()
        return self.executor

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        self.executor.shutdown()


def test_pub_once_reaches_a_subscriber_that_matches_after_the_first(ros_context):
    # quad-fly's recorder and the planner subscribe /goal_pose from different processes, which
    # discovery matches one after the other: --once must not publish to the first one only.
    first = rclpy.create_node('first_listener', context=ros_context)
    received = {'first': [], 'second': []}
    first.create_subscription(PoseStamped, '/tools_test/two_goals', received['first'].append,
                              STREAM)
    late_context = rclpy.Context()
    rclpy.init(context=late_context)
    try:
        with Spinner(ros_context) as executor, Spinner(late_context) as late_executor:
            executor.add_node(first)
            tool = subprocess.Popen(
                [str(BIN / 'quad-topic'), 'pub', '--once', '/tools_test/two_goals',
                 'geometry_msgs/msg/PoseStamped', '{pose: {position: {x: 1.0}}}'],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            deadline = time.monotonic() + 30
            while not first.count_publishers('/tools_test/two_goals'):
                assert time.monotonic() < deadline, 'quad-topic never matched the first'
                time.sleep(0.01)
            second = rclpy.create_node('second_listener', context=late_context)
            second.create_subscription(PoseStamped, '/tools_test/two_goals',
                                       received['second'].append, STREAM)
            late_executor.add_node(second)
            _, errors = tool.communicate(timeout=60)
            deadline = time.monotonic() + 5
            while not all(received.values()) and time.monotonic() < deadline:
                time.sleep(0.05)
            second.destroy_node()
    finally:
        first.destroy_node()
        rclpy.shutdown(context=late_context)
    assert tool.returncode == 0, errors
    assert [len(messages) for messages in received.values()] == [1, 1]


def test_pub_once_delivers_the_readme_goal(ros_context):
    node = rclpy.create_node('goal_listener', context=ros_context)
    goals = []
    node.create_subscription(PoseStamped, '/tools_test/goal_pose', goals.append, STREAM)
    with Spinner(ros_context) as executor:
        executor.add_node(node)
        result = run_tool('quad-topic', 'pub', '--once', '/tools_test/goal_pose',
                          'geometry_msgs/msg/PoseStamped',
                          '{header: {frame_id: map}, pose: {position: {x: 4.0, y: 4.0, z: 2.0}}}')
        deadline = time.monotonic() + 5
        while not goals and time.monotonic() < deadline:
            time.sleep(0.05)
    node.destroy_node()
    assert result.returncode == 0, result.stderr
    assert len(goals) == 1
    assert goals[0].header.frame_id == 'map' and goals[0].pose.position.z == 2.0


def test_echo_list_and_hz_see_a_live_graph(ros_context):
    node = rclpy.create_node('talker', context=ros_context)
    node.create_publisher(String, '/tools_test/latched', LATCHED).publish(String(data='hello'))
    stream = node.create_publisher(String, '/tools_test/stream', STREAM)
    node.create_timer(0.02, lambda: stream.publish(String(data='tick')))
    with Spinner(ros_context) as executor:
        executor.add_node(node)
        echo = run_tool('quad-topic', 'echo', '--once', '/tools_test/latched')
        listing = run_tool('quad-topic', 'list', '-t')
        hz = run_tool('quad-topic', 'hz', '/tools_test/stream', '--duration', '2.5')
    node.destroy_node()
    assert echo.returncode == 0, echo.stderr
    assert echo.stdout == 'data: hello\n---\n'
    assert '/tools_test/latched [std_msgs/msg/String]' in listing.stdout.splitlines()
    assert hz.returncode == 0 and 'average rate:' in hz.stdout, hz.stdout + hz.stderr
    rate = float(hz.stdout.split('average rate:')[-1].split()[0])
    assert 10.0 < rate < 100.0, 'a 50 Hz timer on a loaded machine'


@pytest.mark.parametrize('args, words', [
    (['pub', '--once', '/x', 'std_msgs/msg/Nope', '{}'], ['Nope']),
    (['pub', '--once', '/x', 'std_msgs/msg/String', '{dat: 1}'], ["no field 'dat'"]),
    (['pub', '--once', '/x', 'std_msgs/msg/String', '{}', '--timeout', '0.5'],
     ['matching subscription']),
    (['echo', '--once', '/tools_test/silent', 'std_msgs/msg/String', '--timeout', '0.5'],
     ['no message']),
    (['echo', '/tools_test/silent', '--timeout', '0.5'], ['no publisher']),
])
def test_topic_errors_are_one_line_with_exit_code_2(args, words):
    result = run_tool('quad-topic', *args)
    assert result.returncode == 2, result.stdout + result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and 'Traceback' not in result.stderr
    for word in words:
        assert word in result.stderr


def test_play_into_a_taken_foxglove_port_is_a_one_line_error(tmp_path):
    import socket
    write_bag(tmp_path / 'bag')
    with socket.socket() as taken:
        taken.bind(('127.0.0.1', 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = run_tool('quad-bag', 'play', str(tmp_path / 'bag'), '--foxglove', str(port))
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith(f'quad-bag: cannot serve Foxglove on 127.0.0.1:{port}')
    assert len(result.stderr.strip().splitlines()) == 1
