"""Helpers of the whole-graph tests: run quad-fly, read its report and bag."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import threading

import numpy as np
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader

from quad_tools.messages import message_class

QUAD_FLY = pathlib.Path(sys.prefix) / 'bin' / 'quad-fly'
# Every topic of the node graph (docs/topics.md) that a recorded flight must hold.
GRAPH_TOPICS = ('/goal_pose', '/planned_path', '/planner/grid_path', '/world_markers',
                '/trajectory', '/trajectory_path', '/odom', '/cmd_rotor_speeds', '/reference',
                '/tracking_error', '/clock', '/planner/status', '/trajectory/status',
                '/sim/status', '/control/status', '/tf', '/tf_static', '/vehicle_marker',
                '/flown_path', '/reference_marker')


# [s] the longest read_until waits for a line: a stuck graph fails its test with its output
# instead of running into pytest's timeout (which leaves the graph running).
READ_TIMEOUT_S = 120
# [s] how long a graph still running when its test ends gets to end on SIGINT before SIGKILL
END_GRACE_S = 20
# quad-fly processes started by this test (ended by end_survivors)
_started: list = []


def start_quad_fly(*args) -> subprocess.Popen:
    """quad-fly in its own session, so that end_survivors can end its whole process group."""
    process = subprocess.Popen([str(QUAD_FLY), *map(str, args)], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, start_new_session=True)
    _started.append(process)
    return process


def _kill_group(process: subprocess.Popen, sig: int) -> None:
    try:
        os.killpg(process.pid, sig)
    except ProcessLookupError:
        pass


def _end_group(process: subprocess.Popen) -> None:
    """SIGINT, so that quad-fly writes its report and the nodes their logs; SIGKILL after
    END_GRACE_S."""
    _kill_group(process, signal.SIGINT)
    try:
        process.wait(timeout=END_GRACE_S)
    except subprocess.TimeoutExpired:
        _kill_group(process, signal.SIGKILL)


def end_survivors() -> None:
    """End every quad-fly this test started that still runs (and the nodes in its group): a
    failed test must not leave a graph that later tests would talk to."""
    while _started:
        process = _started.pop()
        if process.poll() is None:
            _end_group(process)
        _kill_group(process, signal.SIGKILL)  # a node that outlived quad-fly in its group
        if process.stdout:
            process.stdout.close()
        process.wait()


def read_until(process: subprocess.Popen, needle: str, lines: list,
               timeout_s: float = READ_TIMEOUT_S) -> str:
    """Lines of the process's output until one containing `needle` (collected in `lines`);
    after `timeout_s` the process group is ended and the test fails with what it printed."""
    watchdog = threading.Timer(timeout_s, _end_group, (process,))
    watchdog.start()
    try:
        for line in process.stdout:
            lines.append(line)
            if needle in line:
                return line
    finally:
        watchdog.cancel()
    raise AssertionError(f'{needle!r} never printed (within {timeout_s:g} s):\n'
                         f'{"".join(lines)}')


def report_of(out_dir) -> dict:
    return json.loads((pathlib.Path(out_dir) / 'report.json').read_text())


def assert_no_survivors(report: dict) -> None:
    for name, process in report['processes'].items():
        pid = process['pid']
        if pid is None:
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            continue
        raise AssertionError(f'{name} (pid {pid}) survived quad-fly')


def bag_messages(bag_path) -> dict:
    """Topic -> list of (log time [ns], deserialized message)."""
    messages = {}
    with Reader(bag_path) as reader:
        for connection, stamp, data in reader.messages():
            msg = deserialize_message(data, message_class(connection.msgtype))
            messages.setdefault(connection.topic, []).append((stamp, msg))
    return messages


def odometry_arrays(messages) -> tuple:
    """(stamps [ns], positions (n, 3)) of nav_msgs/Odometry messages."""
    stamps = np.array([m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
                       for _, m in messages], dtype=np.int64)
    positions = np.array([[m.pose.pose.position.x, m.pose.pose.position.y,
                           m.pose.pose.position.z] for _, m in messages])
    return stamps, positions
