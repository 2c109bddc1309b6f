"""Whole graph in one process on a private Context and this run's domain: the default world is
flown, the report agrees with the recorded bag, the bag holds what viewers draw (/tf equal to
/odom), and a Foxglove protocol client watching the flight live receives and decodes /odom and
/tf, read by the bridge from the nodes' copies for viewers (no reader of the view on a full-rate
stream); the bag then replays into the same view."""
import math
import os
import threading
import time

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message

from quad_bringup.mission.flight import EXIT_OK, run_flight
from quad_bringup.mission.mission import build_mission, write_parameters
from quad_bringup.mission.report import StreamSamples, paired_tracking_errors
from quad_bringup.view.foxglove_bridge import BRIDGE_NODE
from quad_bringup.view.foxglove_layout import layout_topics, load_layout, plotted_fields
from quad_common import names
from quad_common.decimation import DEFAULT_VIEW_RATE_HZ, VIEW_SAMPLES_PER_PERIOD
from quad_common.stamps import NANOSECONDS_PER_SECOND, stamp_to_nanoseconds
from quad_common.trajectories import trajectory_from_msg
from quad_model.vehicle import load_vehicle
from quad_tools import bagtypes
from quad_tools.bag import play
from quad_tools.foxglove_view import FoxgloveView
from quad_tools.graph import is_hidden
from quad_tools.record import RECORDER_NODE
from tests.fixtures import default_world as pinned
from tests.foxglove_client import FoxgloveClient, WatchInBackground, free_port
from tests.graph.flights import GRAPH_TOPICS, bag_messages, odometry_arrays, report_of
from tf2_msgs.msg import TFMessage

# The watched flight bounds the Foxglove view's lags by the wall clock: alone (wall_clock).
pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.wall_clock]


# What the live client waits for: every topic advertised, and this many of the streams.
WATCHED_STREAMS, WATCHED_COUNT = ('/odom', '/tf'), 100
GRID_NS = round(NANOSECONDS_PER_SECOND / DEFAULT_VIEW_RATE_HZ)  # the view's 50 Hz of sim time
CLOCK_PERIOD_NS = 10_000_000  # /clock at 100 Hz of sim time (config/sim.yaml)
# The streams that the sim and the controller copy for viewers: the control-rate ones and /tf.
COPIED_STREAMS = (names.ODOM, names.GROUND_TRUTH, names.CMD_ROTOR_SPEEDS, names.REFERENCE,
                  names.TRACKING_ERROR, names.TF)


def subscriber_nodes(probe) -> dict:
    """Topic -> the nodes subscribed to it, for the copied streams and their copies."""
    topics = COPIED_STREAMS + tuple(names.view_topic(t) for t in COPIED_STREAMS)
    return {topic: sorted(info.node_name for info in probe.get_subscriptions_info_by_topic(
        topic)) for topic in topics}


@pytest.fixture(scope='module')
def watched_flight(tmp_path_factory):
    """One recorded in-process lock-step flight of the default world with the Foxglove view on,
    watched by a protocol client from start-up; shared by the tests below. While every channel
    is watched, a probe (a node of its own context) lists who subscribes to the streams."""
    import rclpy
    out_dir = tmp_path_factory.mktemp('flight')
    port = free_port()
    mission = build_mission(out_dir=out_dir, record=True, in_process=True, foxglove_port=port,
                            lock_step=True)
    probe_context = rclpy.Context()
    rclpy.init(context=probe_context, domain_id=int(os.environ['ROS_DOMAIN_ID']))  # the flight's
    probe = rclpy.create_node('reader_probe', context=probe_context)
    watcher = WatchInBackground(f'ws://127.0.0.1:{port}', WATCHED_STREAMS, WATCHED_COUNT,
                                expected_topics=GRAPH_TOPICS,
                                while_watching=lambda: subscriber_nodes(probe))
    watcher.start()
    try:
        code = run_flight(mission, write_parameters(mission))
        watcher.join(timeout=30)
    finally:
        probe.destroy_node()
        rclpy.try_shutdown(context=probe_context)
    return code, report_of(out_dir), bag_messages(mission.bag_path), watcher, mission.bag_path


@pytest.fixture(scope='module')
def flight(watched_flight):
    return watched_flight[:3]


def test_default_world_reaches_the_goal(flight):
    code, report, _ = flight
    assert code == EXIT_OK, report['failure']
    assert report['reached_goal'] and not report['crashed']
    assert report['final_distance_to_goal_m'] <= 0.05
    rms, maximum = pinned.TRACKING_ERROR_M
    assert report['tracking_error_rms_m'] <= 10 * rms
    assert report['tracking_error_max_m'] <= 10 * maximum
    # The flown track stays in free voxels, whose centres lie farther than the margin from every
    # block: clearance of at least the margin less half a voxel diagonal (0.113 m here).
    assert report['min_clearance_m'] >= 0.2 - 0.5 * math.sqrt(3.0) * 0.1
    assert report['trajectory_duration_s'] >= 14.0 - 1e-9, 'the default world flies 14 s'
    assert report['tracking_samples'] > 0.9 * 500 * report['trajectory_duration_s']


def test_the_flight_plans_the_pinned_figures(flight):
    _, report, _ = flight
    assert report['vehicle'] == 'meam620'
    assert report['path_length_m'] == pytest.approx(pinned.PATH_LENGTH_M, rel=pinned.RELATIVE)
    counts = (report['num_path_cells'], report['num_waypoints'])
    assert counts == (pinned.NUM_PATH_CELLS, pinned.NUM_WAYPOINTS)
    np.testing.assert_allclose(report['segment_durations'], pinned.SEGMENT_DURATIONS_S,
                               rtol=pinned.RELATIVE)
    for axis, cost in pinned.SNAP_COST.items():
        assert report['snap_cost'][axis] == pytest.approx(cost, rel=pinned.RELATIVE), axis


def test_report_agrees_with_the_recorded_odometry(flight):
    _, report, messages = flight
    stamps, positions = odometry_arrays(messages['/odom'])
    np.testing.assert_allclose(positions[-1], report['final_position'], atol=1e-6)
    trajectory_msg = messages['/trajectory'][-1][1]
    # The controller starts a trajectory at its stamp, or on arrival if it came late.
    start = round(report['trajectory_start_time_s'] * 1e9)
    assert start >= stamp_to_nanoseconds(trajectory_msg.header.stamp)
    end = start + round(trajectory_from_msg(trajectory_msg).duration * 1e9)
    ref_stamps, ref_positions = odometry_arrays(messages['/reference'])
    zeros = np.zeros_like(positions)
    odom = StreamSamples(stamps, positions, zeros).between(start, end)
    reference = StreamSamples(ref_stamps, ref_positions, np.zeros_like(ref_positions))
    _, errors = paired_tracking_errors(odom, reference)
    assert errors.size == report['tracking_samples']
    assert np.sqrt(np.mean(errors ** 2)) == pytest.approx(report['tracking_error_rms_m'])
    assert errors.max() == pytest.approx(report['tracking_error_max_m'])


def test_bag_holds_every_topic_of_the_graph(flight):
    _, report, messages = flight
    missing = [topic for topic in GRAPH_TOPICS if not messages.get(topic)]
    assert not missing, f'not in the bag: {missing}'
    planned = messages['/planned_path'][-1][1]
    assert len(planned.poses) == report['num_waypoints']
    goal = messages['/goal_pose'][-1][1].pose.position
    assert [goal.x, goal.y, goal.z] == report['goal']


def poses_by_stamp(messages) -> dict:
    """Stamp [ns] -> (position, orientation) of recorded nav_msgs/Odometry messages."""
    return {stamp_to_nanoseconds(m.header.stamp): (
        (m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z),
        (m.pose.pose.orientation.x, m.pose.pose.orientation.y, m.pose.pose.orientation.z,
         m.pose.pose.orientation.w)) for _, m in messages}


def transform_pose(transform):
    t, q = transform.transform.translation, transform.transform.rotation
    return (t.x, t.y, t.z), (q.x, q.y, q.z, q.w)


def test_tf_equals_the_odometry_pose_at_the_same_stamps(flight):
    _, report, messages = flight
    odom = poses_by_stamp(messages['/odom'])
    transforms = [m.transforms for _, m in messages['/tf']]
    assert all(len(batch) == 1 for batch in transforms)
    stamps = [stamp_to_nanoseconds(batch[0].header.stamp) for batch in transforms]
    assert set(np.diff(stamps)) == {10_000_000}, '/tf at 100 Hz of sim time, none missing'
    for (transform,), stamp in zip(transforms, stamps):
        assert (transform.header.frame_id, transform.child_frame_id) == ('map', 'base_link')
        assert transform_pose(transform) == odom[stamp]
    static = {t.child_frame_id: t for t in messages['/tf_static'][-1][1].transforms}
    assert set(static) == {'odom', 'rotor_1', 'rotor_2', 'rotor_3', 'rotor_4'}
    hubs = [transform_pose(static[f'rotor_{i}'])[0] for i in range(1, 5)]
    np.testing.assert_array_equal(hubs, load_vehicle(report['vehicle']).rotor_positions)


def test_the_track_and_the_reference_marker_follow_the_flight(flight):
    _, _, messages = flight
    odom = poses_by_stamp(messages['/odom'])
    track = messages['/flown_path'][-1][1].poses
    assert len(track) > 10 * 14, 'the 14 s flight at 10 poses per second'
    for pose in track:
        assert (transform_pose_of(pose)) == odom[stamp_to_nanoseconds(pose.header.stamp)]
    reference = poses_by_stamp(messages['/reference'])
    markers = [m for _, m in messages['/reference_marker']]
    assert len(markers) > 50 * 14
    for marker in markers:
        p = marker.pose.position
        assert (p.x, p.y, p.z) == reference[stamp_to_nanoseconds(marker.header.stamp)][0]
    vehicle = messages['/vehicle_marker'][-1][1].markers
    assert {m.header.frame_id for m in vehicle} == {'base_link'}


def transform_pose_of(pose):
    p, q = pose.pose.position, pose.pose.orientation
    return (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)


def test_a_foxglove_client_watches_the_flight_live(watched_flight):
    _, _, messages, watcher, _ = watched_flight
    client = watcher.client
    assert client is not None and watcher.done(), (watcher.error, sorted(client.topics))
    for topic in GRAPH_TOPICS:
        channel = client.topics[topic]
        assert (channel['encoding'], channel['schemaEncoding']) == ('cdr', 'ros2msg')
        assert channel['schema'] == bagtypes.message_definition(channel['schemaName'])
    recorded = {stamp_to_nanoseconds(m.header.stamp): m for _, m in messages['/odom']}
    odom = client.messages['/odom']
    for log_time, payload in odom:
        msg = deserialize_message(payload, Odometry)
        assert msg == recorded[stamp_to_nanoseconds(msg.header.stamp)]
    stamps = [stamp_to_nanoseconds(deserialize_message(p, Odometry).header.stamp)
              for _, p in odom]
    assert len({s // GRID_NS for s in stamps}) == len(stamps), \
        'decimated to one per 20 ms (50 Hz) of sim time'
    recorded_tf = {stamp_to_nanoseconds(m.transforms[0].header.stamp): m
                   for _, m in messages['/tf']}
    for _, payload in client.messages['/tf']:
        msg = deserialize_message(payload, TFMessage)
        assert msg == recorded_tf[stamp_to_nanoseconds(msg.transforms[0].header.stamp)]
    # Times follow /clock: the server's times are recorded /clock values, and each message's
    # time is the clock when it came (the clock runs at 100 Hz of sim time).
    clock = {stamp_to_nanoseconds(m.clock) for _, m in messages['/clock']}
    assert client.times and set(client.times) <= clock and client.times == sorted(client.times)
    # The /odom the bridge forwards is the newest copy for viewers when it samples. Copies come
    # once per period of the grid and at most once per view period (20 ms) of wall time, and the
    # bridge samples every half view period: a copy is at most a grid period, a view period and
    # a sampling period of wall time (in sim time: times the real-time factor) old, plus a
    # /clock period (10 ms) since log times are /clock values. The newest /odom is up to a
    # /clock period newer than the newest /clock; the bounds allow one more. Measured at a
    # real-time factor of 5.3 (copies at most twice per view period): from -50 ms to +10 ms.
    _, report, _, _, _ = watched_flight
    wall_ns = GRID_NS * (1 + 1 / VIEW_SAMPLES_PER_PERIOD)  # a view and a sampling period
    oldest_ns = GRID_NS + wall_ns * report['real_time_factor'] + 2 * CLOCK_PERIOD_NS
    lags = [stamp - log_time for (log_time, _), stamp in zip(odom, stamps)]
    assert -oldest_ns <= min(lags) and max(lags) <= 2 * CLOCK_PERIOD_NS, (lags, oldest_ns)


def test_the_watched_view_reads_the_copies_and_the_bag_the_full_rate_streams(watched_flight):
    _, _, messages, watcher, _ = watched_flight
    readers = watcher.seen_while_watching
    assert readers is not None, 'the probe ran while every channel was watched'
    for topic in COPIED_STREAMS:
        assert not [n for n in readers[topic] if n.startswith(BRIDGE_NODE)], readers
        assert RECORDER_NODE in readers[topic], readers
        copy = names.view_topic(topic)
        assert [n for n in readers[copy] if n.startswith(BRIDGE_NODE)], readers
        assert RECORDER_NODE not in readers[copy], readers
    assert not [topic for topic in messages if is_hidden(topic)], 'copies not recorded'
    stamps = [stamp_to_nanoseconds(m.header.stamp) for _, m in messages['/odom']]
    assert set(np.diff(stamps)) == {2_000_000}, 'the bag holds every 500 Hz /odom'


def test_the_bag_replays_into_the_same_view(watched_flight):
    _, _, messages, _, bag_path = watched_flight
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    view = FoxgloveView(port=0)
    topics = ['/odom', '/tf', '/tf_static', '/vehicle_marker', '/clock']
    result = {}
    player = threading.Thread(target=lambda: result.setdefault('count', play(
        bag_path, rate=20.0, topics=topics, wait_s=0.0, context=context, view=view)))
    player.start()
    try:
        client = FoxgloveClient(f'ws://127.0.0.1:{view.port}')
        assert client.wait_for(lambda: set(topics) <= set(client.topics), 10.0)
        client.subscribe(topics)
        deadline = time.monotonic() + 60
        while player.is_alive() and time.monotonic() < deadline:
            client.poll(0.05)
        client.poll(0.5)
    finally:
        view.close()
        rclpy.try_shutdown(context=context)
    assert result['count'] == sum(len(messages[t]) for t in topics)
    static = deserialize_message(client.messages['/tf_static'][0][1], TFMessage)
    assert static == messages['/tf_static'][-1][1]
    recorded = {stamp_to_nanoseconds(m.transforms[0].header.stamp): m
                for _, m in messages['/tf']}
    replayed = [deserialize_message(p, TFMessage) for _, p in client.messages['/tf']]
    assert len(replayed) >= 0.9 * len(recorded) / 2, 'the 100 Hz /tf at 50 Hz'
    assert all(m == recorded[stamp_to_nanoseconds(m.transforms[0].header.stamp)]
               for m in replayed)
    assert client.times == sorted(client.times) and client.times[-1] >= max(recorded)


def field_value(msg, path: str):
    """The value at a Foxglove message path's field part, e.g. 'pose.pose.position.x' or
    'rotor_speeds[2]'."""
    for part in path.split('.'):
        name, _, index = part.partition('[')
        msg = getattr(msg, name)
        if index:
            msg = msg[int(index.rstrip(']'))]
    return msg


def test_the_layout_names_only_topics_and_fields_the_graph_publishes(flight):
    _, _, messages = flight
    layout = load_layout()
    assert layout_topics(layout) <= set(messages), layout_topics(layout) - set(messages)
    for panel, topic, field in plotted_fields(layout):
        value = field_value(messages[topic][-1][1], field)
        assert isinstance(value, (int, float)) and not isinstance(value, bool), (panel, field)
