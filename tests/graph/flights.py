"""Helpers of the whole-graph tests: run quad-fly, read its report and bag."""
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader

from quad_bringup.messages import message_class

QUAD_FLY = pathlib.Path(sys.prefix) / 'bin' / 'quad-fly'
# Every topic of the node graph (DESIGN.md) that a recorded flight must hold.
GRAPH_TOPICS = ('/goal_pose', '/planned_path', '/planner/grid_path', '/world_markers',
                '/trajectory', '/trajectory_path', '/odom', '/cmd_rotor_speeds', '/reference',
                '/tracking_error', '/clock', '/planner/status', '/trajectory/status',
                '/sim/status', '/control/status', '/tf', '/tf_static', '/vehicle_marker',
                '/flown_path', '/reference_marker')


def start_quad_fly(*args) -> subprocess.Popen:
    return subprocess.Popen([str(QUAD_FLY), *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def read_until(process: subprocess.Popen, needle: str, lines: list) -> str:
    """Lines of the process's output until one containing `needle` (collected in `lines`)."""
    for line in process.stdout:
        lines.append(line)
        if needle in line:
            return line
    raise AssertionError(f'{needle!r} never printed:\n{"".join(lines)}')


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
