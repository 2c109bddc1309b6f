"""`quad-foxglove`: a live Foxglove view of the running graph, without C++ (quad-fly --foxglove
starts it with the graph).

    quad-foxglove [--port PORT] [--host HOST] [--stream-rate-hz HZ] [--use-sim-time]

A foxglove-sdk WebSocket server (quad_tools.foxglove_view) advertises every topic of the graph
as it appears, with its ros2msg schema and CDR encoding, and forwards the raw bytes of each
message. Latched topics are subscribed at once and forwarded whole. A stream is subscribed only
while a client watches its channel, with one subscription whatever the number of clients, and its
copy is decimated to stream_rate_hz of sim time. A stream that its node also copies for viewers
(quad_common.view_copies: /_view/odom for /odom, already decimated) is read from that copy: the
channel keeps the stream's name and the bytes are the stream's messages at the copy's stamps, and
the full-rate stream gets no reader from the view, so a lock-step graph pays for a watched view
one delivery per copy (50 Hz of sim time, and at most 50 per wall second) instead of one per
control period. Other streams get
one best-effort reader of their own. Those readers are not on the executor: the bridge samples
their newest message 2 x stream_rate_hz times per wall second, so its work does not grow with
the control rate or a lock-step graph's speed (which then thins the copy below stream_rate_hz of
sim time). Message times and the server's time follow /clock (use_sim_time: the node's clock,
read when the streams are sampled; /clock itself is a stream like the others). Clients may
publish (the 3-D panel's pose tool on /goal_pose picks the goal of quad-fly --wait-for-goal):
their CDR bytes are republished as they are. Hidden topics (a token starting with '_') are not
advertised. Connect the Foxglove app or its browser version to ws://localhost:PORT
(docs/visualisation.md).
"""
from __future__ import annotations

import dataclasses
import sys

from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from quad_common import names
from quad_common.cli import ArgumentParser, UsageError, bad_input
from quad_common.decimation import VIEW_SAMPLES_PER_PERIOD, Decimator
from quad_common.node_main import run_node
from quad_common.parameters import declare_parameters
from quad_common.qos import VIEW
from quad_config.fields import documented, require, require_positive
from quad_tools import bagtypes
from quad_tools.foxglove_view import (DEFAULT_HOST, DEFAULT_PORT, DEFAULT_STREAM_RATE_HZ,
                                      ClientAdvertisement, ClientMessage, FoxgloveView,
                                      FoxgloveViewError)
from quad_tools.graph import is_hidden, subscription_qos, topic_types
from quad_tools.messages import MessageTypeError, message_class

BRIDGE_NODE = 'quad_foxglove'
# What a client publishes goes out reliable and volatile, which reliable and best-effort
# subscribers (the planner's /goal_pose) both match.
CLIENT_PUBLISH_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE)
# Streams are sampled this many times per 1 / stream_rate_hz of wall time: enough for
# stream_rate_hz of sim time in real time (a sample lands in every period of the grid), and to
# take every one of the nodes' copies for viewers (at most one per 1 / view_rate_hz of wall time
# on average).
SAMPLES_PER_STREAM_PERIOD = VIEW_SAMPLES_PER_PERIOD


@dataclasses.dataclass(frozen=True)
class FoxgloveBridgeConfig:
    """Parameters of the quad_foxglove node."""

    port: int = documented(DEFAULT_PORT, 'TCP port of the WebSocket server (0: any free port)')
    host: str = documented(DEFAULT_HOST, "address to listen on ('0.0.0.0': every interface, "
                           'for a browser on another machine)')
    stream_rate_hz: float = documented(
        DEFAULT_STREAM_RATE_HZ, '[Hz of sim time] each stream (volatile topic) reaches the view '
        'at most once per 1 / rate: the first message of each period; latched topics whole')
    discovery_period_s: float = documented(
        0.1, '[s] wall time between looks for new topics, watched channels and client messages')
    client_publish: bool = documented(
        True, 'clients may publish on the graph (the 3-D panel\'s pose tool on /goal_pose)')

    def __post_init__(self):
        require(0 <= self.port <= 65535, f'port must be 0..65535, got {self.port}')
        require_positive(self, 'stream_rate_hz', 'discovery_period_s')


def _never_called(data) -> None:
    """The callback of a reader that no executor spins (sample_streams takes its messages)."""


class FoxgloveBridge(Node):
    """quad_foxglove: see the module docstring."""

    def __init__(self, **node_kwargs):
        super().__init__(BRIDGE_NODE, **node_kwargs)
        self.config = declare_parameters(self, FoxgloveBridgeConfig)
        self.view = FoxgloveView(self.config.port, self.config.host, 'quadflight',
                                 self.config.stream_rate_hz, self.config.client_publish)
        self.subscriptions_by_topic = {}
        self.sources = {}  # watched stream -> the topic its subscription reads (itself, a copy)
        self.copies = {}   # stream -> its copy for viewers (names.view_topic) that has publishers
        self.skipped = {}
        self._subscription_args = {}  # topic -> (message class, QoS)
        self._client_publishers = {}  # (client id, client channel id) -> publisher
        self._time_due = Decimator(self.config.stream_rate_hz)
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(self.config.discovery_period_s, self.update,
                                        clock=steady)
        # The streams' readers live on a node no executor spins: sample_streams() takes from
        # them, so no message of a 500 Hz stream costs the bridge a callback.
        self._stream_node = Node(f'{BRIDGE_NODE}_streams', context=self.context,
                                 start_parameter_services=False)
        self._sampler = self.create_timer(
            1.0 / (SAMPLES_PER_STREAM_PERIOD * self.config.stream_rate_hz), self.sample_streams,
            clock=steady)
        self.get_logger().info(f'Foxglove view on {self.view.url}')
        self.update()

    def now_ns(self) -> int:
        """[ns] the graph's time: the newest /clock under use_sim_time, else the wall clock."""
        return self.get_clock().now().nanoseconds

    def update(self) -> None:
        """Advertise new topics, follow what clients watch, republish what they send."""
        self._discover()
        self._follow_viewers()
        self._serve_clients()

    # -- graph to view ---------------------------------------------------------------------

    def _discover(self) -> None:
        self.copies = {}
        for topic, type_name in topic_types(self).items():
            if is_hidden(topic):
                self._note_copy(topic, type_name)
            elif topic not in self.view.topics and topic not in self.skipped:
                publishers = self.get_publishers_info_by_topic(topic)
                if publishers:
                    self._advertise(topic, type_name, publishers)

    def _note_copy(self, topic: str, type_name: str) -> None:
        """A copy for viewers is a source of its stream while it has publishers (a topic with
        only the bridge's own reader left is not)."""
        stream = names.viewed_topic(topic)
        if stream is not None and self.count_publishers(topic):
            self.copies[stream] = (topic, type_name)

    def _advertise(self, topic: str, type_name: str, publishers) -> None:
        try:
            cls = message_class(type_name)
            definition = bagtypes.message_definition(type_name)
        except (MessageTypeError, KeyError) as error:
            self.skipped[topic] = f'type {type_name} unknown here: {error}'
            self.get_logger().warning(f'not forwarding {topic}: {self.skipped[topic]}')
            return
        qos = subscription_qos([info.qos_profile for info in publishers])
        latched = qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
        self.view.advertise(topic, type_name, definition, latched)
        # A stream (or its copy) is read best effort, newest only (qos.VIEW): the publishers
        # (the lock-step loop) then neither keep its messages for the bridge nor wait for its
        # acknowledgements, and the middleware keeps just the newest until it is sampled.
        self._subscription_args[topic] = (cls, qos if latched else VIEW)
        if latched:
            self._subscribe(topic)

    def _follow_viewers(self) -> None:
        """Streams are subscribed while watched, one subscription however many clients, to the
        stream's copy for viewers when it has one."""
        for topic, view_topic in self.view.topics.items():
            if view_topic.latched:
                continue
            subscribed = topic in self.subscriptions_by_topic
            if subscribed and (not view_topic.watched or self.sources[topic] != self._source(
                    topic)):
                self._unsubscribe(topic)  # nobody watches, or a copy (dis)appeared
                subscribed = False
            if view_topic.watched and not subscribed:
                self._subscribe(topic)

    def _source(self, topic: str) -> str:
        """The topic a watched stream is read from: its copy for viewers, if of its type."""
        copy = self.copies.get(topic)
        if copy is not None and copy[1] == self.view.topics[topic].type_name:
            return copy[0]
        return topic

    def _subscribe(self, topic: str) -> None:
        cls, qos = self._subscription_args[topic]
        view_topic = self.view.topics[topic]
        if view_topic.latched:
            self.subscriptions_by_topic[topic] = self.create_subscription(
                cls, topic, lambda data: view_topic.forward(data, self.now_ns()), qos, raw=True)
        else:
            source = self.sources[topic] = self._source(topic)
            self.subscriptions_by_topic[topic] = self._stream_node.create_subscription(
                cls, source, _never_called, qos, raw=True)

    def _unsubscribe(self, topic: str) -> None:
        subscription = self.subscriptions_by_topic.pop(topic)
        self.sources.pop(topic, None)
        owner = self if self.view.topics[topic].latched else self._stream_node
        owner.destroy_subscription(subscription)

    def sample_streams(self) -> None:
        """The view's time, and the newest message of each watched stream (if its period is
        due)."""
        now_ns = self.now_ns()
        if self._time_due.due(now_ns):
            self.view.set_time(now_ns)
        for topic, subscription in list(self.subscriptions_by_topic.items()):
            view_topic = self.view.topics[topic]
            if view_topic.latched:
                continue
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type, True)
            if taken is not None:
                view_topic.forward(taken[0], now_ns)

    # -- view to graph ---------------------------------------------------------------------

    def _serve_clients(self) -> None:
        for event in self.view.take_events():
            if isinstance(event, ClientAdvertisement):
                self._client_advertised(event)
            elif isinstance(event, ClientMessage):
                publisher = self._client_publishers.get((event.client_id, event.channel_id))
                if publisher is not None:
                    publisher.publish(event.data)
            else:
                publisher = self._client_publishers.pop(event[1], None)
                if publisher is not None:
                    self.destroy_publisher(publisher)

    def _client_advertised(self, event: ClientAdvertisement) -> None:
        if event.encoding != 'cdr':
            self.get_logger().warning(f'a client offers {event.topic} in {event.encoding!r}; '
                                      'only cdr is republished')
            return
        try:
            cls = message_class(event.type_name)
        except MessageTypeError as error:
            self.get_logger().warning(f'a client offers {event.topic}: {error}')
            return
        self._client_publishers[(event.client_id, event.channel_id)] = self.create_publisher(
            cls, event.topic, CLIENT_PUBLISH_QOS)
        self.get_logger().info(f'a client publishes {event.topic} ({event.type_name})')

    def close(self) -> None:
        """Stop the server (quad_common.node_main and the orchestrator call this)."""
        self._timer.cancel()
        self._sampler.cancel()
        self.view.close()
        self._stream_node.destroy_node()


def parse_arguments(argv):
    parser = ArgumentParser(prog='quad-foxglove', description=__doc__.splitlines()[0])
    parser.add_argument('--port', type=int, default=DEFAULT_PORT,
                        help=f'WebSocket port (default {DEFAULT_PORT}; 0: any free port)')
    parser.add_argument('--host', default=DEFAULT_HOST,
                        help=f'address to listen on (default {DEFAULT_HOST})')
    parser.add_argument('--stream-rate-hz', type=float, default=DEFAULT_STREAM_RATE_HZ,
                        help='[Hz of sim time] decimated rate of each stream (default '
                             f'{DEFAULT_STREAM_RATE_HZ:g})')
    parser.add_argument('--use-sim-time', action='store_true',
                        help='message times from /clock (as quad-fly runs it)')
    return parser.parse_args(argv)


def ros_arguments(port: int, host: str = DEFAULT_HOST,
                  stream_rate_hz: float = DEFAULT_STREAM_RATE_HZ, use_sim_time=True) -> list:
    """The --ros-args that give the bridge node these options."""
    return ['--ros-args', '-p', f'port:={port}', '-p', f'host:={host}',
            '-p', f'stream_rate_hz:={float(stream_rate_hz)!r}',
            '-p', f'use_sim_time:={str(bool(use_sim_time)).lower()}']


def main(argv=None) -> int:
    try:
        args = parse_arguments(sys.argv[1:] if argv is None else argv)
    except UsageError as error:
        return bad_input('quad-foxglove', error)
    return run_node(FoxgloveBridge, ['quad-foxglove', *ros_arguments(
        args.port, args.host, args.stream_rate_hz, args.use_sim_time)],
        startup_errors=(FoxgloveViewError,))


if __name__ == '__main__':
    sys.exit(main())
