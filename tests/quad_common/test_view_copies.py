"""The nodes' copies of their control-rate streams for viewers: hidden names, the sim-time grid of
/tf, at most the view rate in wall time too (every period in real time, early or late steps
included), published only while someone subscribes."""
import copy

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from quad_msgs.msg import RotorSpeeds

from quad_common import names
from quad_common.decimation import DEFAULT_VIEW_RATE_HZ, VIEW_SAMPLES_PER_PERIOD
from quad_common.qos import VIEW
from quad_common.scene import VehicleScene
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.view_copies import WALL_BUDGET_PERIODS, ViewCopies
from quad_model.vehicle import load_vehicle
from quad_tools.graph import is_hidden

CONTROL_PERIOD_NS = 2_000_000  # 500 Hz
GRID_NS = 20_000_000           # 50 Hz


class CountingPublisher:
    def __init__(self, topic, qos):
        self.topic, self.qos, self.sent, self.subscriptions = topic, qos, [], 0

    def get_subscription_count(self):
        return self.subscriptions

    def publish(self, msg):
        self.sent.append(copy.deepcopy(msg))  # publishers reuse their message


class FakeNode:
    def __init__(self):
        self.publishers = {}

    def create_publisher(self, msg_type, topic, qos):
        self.publishers[topic] = CountingPublisher(topic, qos)
        return self.publishers[topic]


class WallClock:
    """Wall time [ns]; the test moves it."""

    def __init__(self):
        self.now_ns = 10 ** 12

    def __call__(self) -> int:
        return self.now_ns


def fly(copies, clock, real_time_factor: float, seconds: float) -> list:
    """The stamps whose steps got copies, stepping 500 Hz stamps at `real_time_factor`."""
    due = []
    for step in range(round(seconds * 1e9 / CONTROL_PERIOD_NS)):
        stamp_ns = step * CONTROL_PERIOD_NS
        if copies.due(stamp_ns):
            due.append(stamp_ns)
        clock.now_ns += round(CONTROL_PERIOD_NS / real_time_factor)
    return due


@pytest.mark.parametrize('topic, copy', [('/odom', '/_view/odom'),
                                         ('/sim/ground_truth', '/_view/sim/ground_truth')])
def test_a_copy_is_a_hidden_topic_named_after_its_stream(topic, copy):
    assert names.view_topic(topic) == copy and names.viewed_topic(copy) == topic
    assert is_hidden(copy) and not is_hidden(topic)
    assert names.viewed_topic(topic) is None and names.viewed_topic('/_viewer/odom') is None
    assert is_hidden('/_ros2cli_123') and is_hidden('/a/_b/c')


def test_in_real_time_every_period_of_the_grid_is_copied_while_subscribed():
    node, clock = FakeNode(), WallClock()
    copies = ViewCopies(node, DEFAULT_VIEW_RATE_HZ, {names.ODOM: Odometry,
                                                     names.CMD_ROTOR_SPEEDS: RotorSpeeds},
                        wall_clock=clock)
    odom = node.publishers['/_view/odom']
    command = node.publishers['/_view/cmd_rotor_speeds']
    assert set(node.publishers) == {'/_view/odom', '/_view/cmd_rotor_speeds'}
    assert odom.qos == VIEW

    due = []
    for index in range(1000):  # 2 s of a 500 Hz stream in real time
        stamp_ns = index * CONTROL_PERIOD_NS
        if index == 500:
            odom.subscriptions = 1  # a viewer subscribes to the copy of /odom after 1 s
        if copies.due(stamp_ns):
            due.append(stamp_ns)
            copies.publish(names.ODOM, ('odom', stamp_ns))
            copies.publish(names.CMD_ROTOR_SPEEDS, ('command', stamp_ns))
        clock.now_ns += CONTROL_PERIOD_NS
    assert due == list(range(0, 2_000_000_000, GRID_NS)), '50 Hz on the grid of sim time'
    assert odom.sent == [('odom', s) for s in due if s >= 1_000_000_000]
    assert command.sent == [], 'nobody subscribed: nothing published'


def test_in_real_time_steps_that_come_early_or_late_lose_no_period_of_the_grid():
    clock = WallClock()
    copies = ViewCopies(FakeNode(), DEFAULT_VIEW_RATE_HZ, {names.ODOM: Odometry},
                        wall_clock=clock)
    jitter = np.random.default_rng(12).uniform(-0.49, 0.49, 500) * GRID_NS
    due = []
    for index, late_ns in enumerate(jitter):  # the first step of each period, early or late
        stamp_ns = index * GRID_NS
        clock.now_ns = 10 ** 12 + GRID_NS + stamp_ns + round(late_ns)
        if copies.due(stamp_ns):
            due.append(stamp_ns)
    assert due == [index * GRID_NS for index in range(500)]


@pytest.mark.parametrize('real_time_factor', [1.5, 3.0, 8.0])
def test_faster_than_real_time_the_copies_keep_to_the_view_rate_in_wall_time(real_time_factor):
    clock = WallClock()
    copies = ViewCopies(FakeNode(), DEFAULT_VIEW_RATE_HZ, {names.ODOM: Odometry},
                        wall_clock=clock)
    sim_seconds = 12.0
    due = fly(copies, clock, real_time_factor, sim_seconds)
    assert all(stamp % GRID_NS == 0 for stamp in due), 'stamps stay on the grid'
    cap = DEFAULT_VIEW_RATE_HZ * sim_seconds / real_time_factor  # 50 per wall second
    # At most the cap (and the budget's most), and not less by rounding each
    # gap up to whole periods of the grid (at 1.5x real time that would be 25 per wall second).
    assert 0.97 * cap <= len(due) <= cap + WALL_BUDGET_PERIODS
    gaps_ns = np.diff(due) / real_time_factor  # [ns] of wall time between copies
    assert min(gaps_ns) >= GRID_NS / VIEW_SAMPLES_PER_PERIOD, 'the viewer can sample each copy'


def test_a_rate_of_zero_makes_no_copies():
    node = FakeNode()
    copies = ViewCopies(node, 0.0, {names.ODOM: Odometry})
    assert node.publishers == {}
    assert not any(copies.due(s) for s in range(0, 10 ** 9, CONTROL_PERIOD_NS))


def test_the_scene_copies_the_tf_of_the_copied_steps():
    node, clock = FakeNode(), WallClock()
    copies = ViewCopies(node, DEFAULT_VIEW_RATE_HZ, {names.ODOM: Odometry}, wall_clock=clock)
    scene = VehicleScene(node, load_vehicle('meam620'), tf_rate_hz=100.0, path_rate_hz=10.0,
                         path_publish_rate_hz=2.0, path_duration_s=1.0, view_copies=copies)
    tf_copy = node.publishers['/_view/tf']
    assert tf_copy.qos == VIEW
    tf_copy.subscriptions = 1
    copied = []
    for index in range(500):  # 1 s of 500 Hz states in real time
        stamp_ns = index * CONTROL_PERIOD_NS
        copy_this = copies.due(stamp_ns)
        if copy_this:
            copied.append(stamp_ns)
        scene.update(stamp_ns, [float(index), 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                                0.0, 0.0, 0.0], copy_this)
        clock.now_ns += CONTROL_PERIOD_NS
    assert len(node.publishers[names.TF].sent) == 100, '/tf itself at 100 Hz'
    sent = tf_copy.sent
    assert [stamp_to_nanoseconds(m.transforms[0].header.stamp) for m in sent] == copied
    assert copied == list(range(0, 1_000_000_000, GRID_NS))
    assert [m.transforms[0].transform.translation.x for m in sent] == \
        [float(s // CONTROL_PERIOD_NS) for s in copied], 'each copy is the /tf of its step'
