"""The Foxglove side of the live bridge and of the bag player (no rclpy): a foxglove-sdk WebSocket
server whose channels carry ROS 2 messages as they went over DDS.

Each topic is one channel with its `ros2msg` schema (the definition with its dependencies, as
rosbag2 stores it in MCAP) and `cdr` encoding; the bytes are forwarded as they are, never
re-encoded. Message times and the server's time are the graph's clock (sim time under
/clock). Streams (volatile topics) are decimated to one message per 1 / stream_rate_hz of that
time (quad_common.decimation); latched topics are forwarded whole, and their last message is sent
again when a client subscribes, as a transient-local subscriber would receive it.

The SDK calls the listener from its own threads: the callbacks only queue events, which the
owner takes with `take_events()` on its own thread.
"""
from __future__ import annotations

import collections
import dataclasses
import typing

import foxglove
from foxglove import Channel, Context, Schema
from foxglove.websocket import Capability

from quad_common.cdr import CdrError, header_stamp_ns
from quad_common.decimation import DEFAULT_VIEW_RATE_HZ, Decimator

SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
DEFAULT_PORT = 8765
DEFAULT_HOST = '127.0.0.1'
DEFAULT_STREAM_RATE_HZ = DEFAULT_VIEW_RATE_HZ  # the rate of the nodes' copies for viewers


class FoxgloveViewError(RuntimeError):
    """The server cannot start (the port is taken, the host is not this machine's)."""


@dataclasses.dataclass
class ViewTopic:
    """One advertised topic: its channel, whether it is latched, its decimation and last bytes."""

    name: str
    type_name: str
    channel: Channel
    latched: bool
    decimator: typing.Optional[Decimator]
    stamped: bool = False
    """the message starts with a std_msgs/Header: decimated on its stamp, else on its time"""
    last: typing.Optional[bytes] = None
    last_time_ns: int = 0
    offered: int = 0      # messages given to forward()
    forwarded: int = 0    # of them sent (not decimated away)

    @staticmethod
    def _stamp_ns(data) -> int:
        try:
            return header_stamp_ns(data)
        except CdrError:
            return 0

    @property
    def watched(self) -> bool:
        """Whether a client is subscribed to the channel."""
        return self.channel.has_sinks()

    def forward(self, data: bytes, time_ns: int) -> bool:
        """Send the bytes of one message at `time_ns` [ns] unless decimated; whether sent."""
        self.offered += 1
        if self.latched:
            self.last, self.last_time_ns = bytes(data), time_ns
        elif not self.decimator.due(self._stamp_ns(data) if self.stamped else time_ns):
            return False
        self.channel.log(bytes(data), log_time=time_ns)
        self.forwarded += 1
        return True


@dataclasses.dataclass(frozen=True)
class ClientAdvertisement:
    """A client announced it will publish on `topic` (e.g. the 3-D panel's goal tool)."""

    client_id: int
    channel_id: int
    topic: str
    type_name: str
    encoding: str


@dataclasses.dataclass(frozen=True)
class ClientMessage:
    client_id: int
    channel_id: int
    data: bytes


class _Listener:
    """foxglove's ServerListener: queue what clients do (called on the SDK's threads)."""

    def __init__(self, events: collections.deque):
        self._events = events

    def on_subscribe(self, client, channel) -> None:
        self._events.append(('subscribe', channel.topic))

    def on_unsubscribe(self, client, channel) -> None:
        self._events.append(('unsubscribe', channel.topic))

    def on_client_advertise(self, client, channel) -> None:
        self._events.append(ClientAdvertisement(client.id, channel.id, channel.topic,
                                                channel.schema_name, channel.encoding))

    def on_client_unadvertise(self, client, client_channel_id) -> None:
        self._events.append(('unadvertise', (client.id, client_channel_id)))

    def on_message_data(self, client, client_channel_id, data) -> None:
        self._events.append(ClientMessage(client.id, client_channel_id, bytes(data)))


def _starts_with_header(definition: str) -> bool:
    """Whether the first field of a ros2msg definition (constants take no bytes) is a
    std_msgs/Header."""
    for line in definition.splitlines():
        words = line.split('#', 1)[0].split()
        if len(words) >= 2 and '=' not in words[1] and not words[1].startswith('='):
            return words[0] in ('std_msgs/Header', 'Header', 'std_msgs/msg/Header')
    return False


class FoxgloveView:
    """A running foxglove WebSocket server on `host`:`port` (0: any free port) and its topics."""

    def __init__(self, port: int = DEFAULT_PORT, host: str = DEFAULT_HOST,
                 name: str = 'quad_tools', stream_rate_hz: float = DEFAULT_STREAM_RATE_HZ,
                 client_publish: bool = False):
        if not 0 <= port <= 65535:
            raise FoxgloveViewError(f'port must be 0..65535, got {port}')
        self.stream_rate_hz = stream_rate_hz
        self._events = collections.deque()
        self._context = Context()
        self.topics = {}
        capabilities = [Capability.Time] + ([Capability.ClientPublish] if client_publish else [])
        try:
            self._server = foxglove.start_server(
                name=name, host=host, port=port, capabilities=capabilities,
                supported_encodings=[MESSAGE_ENCODING], server_listener=_Listener(self._events),
                context=self._context)
        except Exception as error:  # the SDK raises its own RuntimeError types
            raise FoxgloveViewError(f'cannot serve Foxglove on {host}:{port}: {error}') from None
        self.port = self._server.port
        self.host = host

    @property
    def url(self) -> str:
        return f'ws://{"localhost" if self.host in ("127.0.0.1", "0.0.0.0") else self.host}:' \
               f'{self.port}'

    def advertise(self, topic: str, type_name: str, definition: str,
                  latched: bool) -> ViewTopic:
        """A channel for `topic` of ROS type `type_name` ('pkg/msg/Type') with its ros2msg
        `definition`; latched topics are never decimated, streams whose definition starts with
        a std_msgs/Header are decimated on its stamp (their own sim time)."""
        schema = Schema(name=type_name, encoding=SCHEMA_ENCODING, data=definition.encode())
        channel = Channel(topic, schema=schema, message_encoding=MESSAGE_ENCODING,
                          context=self._context)
        view_topic = ViewTopic(topic, type_name, channel, latched,
                               None if latched else Decimator(self.stream_rate_hz),
                               _starts_with_header(definition))
        self.topics[topic] = view_topic
        return view_topic

    def set_time(self, time_ns: int) -> None:
        """The server's time [ns], which the app's clock follows."""
        self._server.broadcast_time(int(time_ns))

    def take_events(self) -> list:
        """What clients did since the last call: latched topics subscribed to get their last
        message again (done here); client advertisements and messages are returned."""
        events = []
        while self._events:
            event = self._events.popleft()
            if isinstance(event, tuple) and event[0] == 'subscribe':
                self._resend(event[1])
            elif not isinstance(event, tuple) or event[0] == 'unadvertise':
                events.append(event)
        return events

    def _resend(self, topic: str) -> None:
        view_topic = self.topics.get(topic)
        if view_topic is not None and view_topic.latched and view_topic.last is not None:
            view_topic.channel.log(view_topic.last, log_time=view_topic.last_time_ns)

    def close(self) -> None:
        for view_topic in self.topics.values():
            view_topic.channel.close()
        self._server.stop()


def advertise_bag_topics(view: FoxgloveView, connections) -> dict:
    """A channel per topic of rosbags bag connections; connection id -> its ViewTopic.

    The schema is the definition the bag stores (rosbag2's ros2msg text), else the one of
    quad_tools.bagtypes; a topic is latched when every recorded publisher offered
    transient-local durability.
    """
    from rosbags.interfaces import MessageDefinitionFormat, QosDurability

    from quad_tools import bagtypes
    by_connection = {}
    for connection in connections:
        topic = view.topics.get(connection.topic)
        if topic is None:
            stored = connection.msgdef
            definition = stored.data if stored.format == MessageDefinitionFormat.MSG and \
                stored.data else bagtypes.message_definition(connection.msgtype)
            profiles = connection.ext.offered_qos_profiles
            latched = bool(profiles) and all(
                p.durability == QosDurability.TRANSIENT_LOCAL for p in profiles)
            topic = view.advertise(connection.topic, connection.msgtype, definition, latched)
        by_connection[connection.id] = topic
    return by_connection
