"""quad_tools on a ROS 2 graph that has nothing of a quadrotor: std_msgs and geometry_msgs only,
with every quadflight package but quad_tools and its helpers made unimportable in the tools'
processes. Publish, list, echo, hz, record to a bag, bag info and play, as a user would."""
import signal
import subprocess
import sys
import time

import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import String

from quad_common.qos import LATCHED, STREAM
from tests.quad_tools.test_tools import Spinner

pytestmark = pytest.mark.ros

# Runs a quad_tools command (module, then its arguments) with the quadrotor packages, their
# messages and the bring-up unimportable: the tools must not need them.
WITHOUT_QUADROTOR = '''
import importlib, importlib.abc, sys
FORBIDDEN = {'quad_msgs', 'quad_model', 'quad_world', 'quad_planner', 'quad_trajectory',
             'quad_control', 'quad_sim', 'quad_bringup', 'quad_harness'}
class NoQuadrotor(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split('.')[0] in FORBIDDEN:
            raise ImportError(f'{name} is unimportable in this test')
        return None
sys.meta_path.insert(0, NoQuadrotor())
module = importlib.import_module(f'quad_tools.{sys.argv[1]}')
sys.exit(module.main(sys.argv[2:]))
'''
CHATTER = '/generic/chatter'   # std_msgs/String from quad-topic pub at 20 Hz
TWIST = '/generic/twist'       # geometry_msgs/Twist from quad-topic pub at 10 Hz
POSE = '/generic/pose'         # geometry_msgs/PoseStamped, latched, from this test's node
TIMEOUT_S = 60


def tool_command(module: str, *args) -> list:
    return [sys.executable, '-c', WITHOUT_QUADROTOR, module, *map(str, args)]


def run(module: str, *args) -> subprocess.CompletedProcess:
    done = subprocess.run(tool_command(module, *args), capture_output=True, text=True,
                          timeout=TIMEOUT_S)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'Traceback' not in done.stderr, done.stderr
    return done


def start(module: str, *args) -> subprocess.Popen:
    return subprocess.Popen(tool_command(module, *args), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def stop(process: subprocess.Popen) -> tuple:
    """SIGINT (Ctrl-C), then its output; a tool that ignores it is killed and fails the test."""
    process.send_signal(signal.SIGINT)
    try:
        output, errors = process.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        process.kill()
        raise
    return process.returncode, output, errors


def wait_for(predicate, what: str, timeout_s: float = TIMEOUT_S) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        time.sleep(0.05)


def test_the_tools_publish_list_echo_hz_record_and_replay_a_graph_of_standard_messages(
        ros_context, tmp_path):
    node = rclpy.create_node('generic_graph', context=ros_context)
    pose = PoseStamped()
    pose.header.frame_id = 'world'
    pose.pose.position.x = 2.5
    node.create_publisher(PoseStamped, POSE, LATCHED).publish(pose)
    publishers = [start('topic', 'pub', CHATTER, 'std_msgs/msg/String', '{data: hello}',
                        '--rate', 20),
                  start('topic', 'pub', TWIST, 'geometry_msgs/msg/Twist', '{linear: {x: 1.5}}',
                        '--rate', 10)]
    bag = tmp_path / 'bag'
    with Spinner(ros_context) as executor:
        executor.add_node(node)
        try:
            wait_for(lambda: node.count_publishers(CHATTER) and node.count_publishers(TWIST),
                     'the publishers of quad-topic pub')
            recorder = start('record', '-o', bag)
            wait_for(lambda: all(node.count_subscribers(t) for t in (CHATTER, TWIST, POSE)),
                     'quad-record to subscribe to every topic')
            listing = run('topic', 'list', '-t').stdout.splitlines()
            echoed = run('topic', 'echo', TWIST, '--once').stdout
            hz = run('topic', 'hz', CHATTER, '--duration', 2).stdout
            recorded, _, record_errors = stop(recorder)
        finally:
            for process in publishers:
                stop(process)
    assert f'{CHATTER} [std_msgs/msg/String]' in listing
    assert f'{TWIST} [geometry_msgs/msg/Twist]' in listing
    assert f'{POSE} [geometry_msgs/msg/PoseStamped]' in listing
    assert echoed.startswith('linear:\n  x: 1.5\n'), echoed
    rate = float(hz.split('average rate:')[-1].split()[0])
    assert 5.0 < rate < 80.0, f'a 20 Hz publisher on a loaded machine: {hz}'
    assert recorded == 0 and f'closed {bag}' in record_errors, record_errors

    info = run('bag', 'info', bag).stdout
    rows = [[field.split()[-1] for field in line.split('|')[:3]]
            for line in info.splitlines() if line.strip().startswith('Topic:')]
    counts = {topic: (type_name, int(count)) for topic, type_name, count in rows}
    assert counts[POSE] == ('geometry_msgs/msg/PoseStamped', 1)
    assert counts[CHATTER][0] == 'std_msgs/msg/String' and counts[CHATTER][1] >= 10
    assert counts[TWIST][0] == 'geometry_msgs/msg/Twist' and counts[TWIST][1] >= 5
    assert not [t for t, (type_name, _) in counts.items() if type_name.startswith('quad_')]

    listener = rclpy.create_node('generic_listener', context=ros_context)
    chatter, poses = [], []
    listener.create_subscription(String, CHATTER, chatter.append, STREAM)
    listener.create_subscription(PoseStamped, POSE, poses.append, LATCHED)
    with Spinner(ros_context) as executor:
        executor.add_node(listener)
        played = run('bag', 'play', bag, '--topics', CHATTER, POSE, '--rate', 4)
        # A volatile reader gets only what is published after it has matched the player's writer,
        # and the player starts publishing at once: the first samples can go before discovery
        # ends (as with ros2 bag play). The latched pose always comes; of the stream, what came.
        wait_for(lambda: chatter and poses, 'the replay')
        time.sleep(1.0)  # the rest of the stream, at 4x the recorded rate
    listener.destroy_node()
    node.destroy_node()
    assert f'published {counts[CHATTER][1] + 1} messages' in played.stderr
    assert {m.data for m in chatter} == {'hello'} and len(chatter) <= counts[CHATTER][1]
    assert poses[0].header.frame_id == 'world' and poses[0].pose.position.x == 2.5
