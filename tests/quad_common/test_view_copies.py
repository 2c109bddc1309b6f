"""The nodes' copies of their control-rate streams for viewers: hidden names, the sim-time grid of
/tf, at most the viewer's sampling rate in wall time, published only while someone subscribes."""
import pytest
from nav_msgs.msg import Odometry
from quad_msgs.msg import RotorSpeeds

from quad_common import names
from quad_common.decimation import DEFAULT_VIEW_RATE_HZ, VIEW_SAMPLES_PER_PERIOD
from quad_common.qos import VIEW
from quad_common.view_copies import ViewCopies

CONTROL_PERIOD_NS = 2_000_000  # 500 Hz
GRID_NS = 20_000_000           # 50 Hz


class CountingPublisher:
    def __init__(self, topic, qos):
        self.topic, self.qos, self.sent, self.subscriptions = topic, qos, [], 0

    def get_subscription_count(self):
        return self.subscriptions

    def publish(self, msg):
        self.sent.append(msg)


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
    assert names.is_hidden(copy) and not names.is_hidden(topic)
    assert names.viewed_topic(topic) is None and names.viewed_topic('/_viewer/odom') is None
    assert names.is_hidden('/_ros2cli_123') and names.is_hidden('/a/_b/c')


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


@pytest.mark.parametrize('real_time_factor', [3.0, 8.0])
def test_faster_than_real_time_the_copies_keep_to_the_viewers_sampling_rate(real_time_factor):
    clock = WallClock()
    copies = ViewCopies(FakeNode(), DEFAULT_VIEW_RATE_HZ, {names.ODOM: Odometry},
                        wall_clock=clock)
    sim_seconds = 12.0
    due = fly(copies, clock, real_time_factor, sim_seconds)
    assert all(stamp % GRID_NS == 0 for stamp in due), 'stamps stay on the grid'
    wall_seconds = sim_seconds / real_time_factor
    cap = VIEW_SAMPLES_PER_PERIOD * DEFAULT_VIEW_RATE_HZ * wall_seconds  # 100 per wall second
    # At most the cap (and one of backlog), and not less by rounding each gap up to whole
    # periods of the grid (at 3x real time that would be 75 per wall second).
    assert 0.97 * cap <= len(due) <= cap + 1


def test_a_rate_of_zero_makes_no_copies():
    node = FakeNode()
    copies = ViewCopies(node, 0.0, {names.ODOM: Odometry})
    assert node.publishers == {}
    assert not any(copies.due(s) for s in range(0, 10 ** 9, CONTROL_PERIOD_NS))
