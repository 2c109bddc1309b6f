"""A Foxglove WebSocket protocol client, written for the tests from the protocol's description
(what the Foxglove app does when it connects): serverInfo, advertise, subscribe, binary message
data and time, and the client side of publishing (advertise, binary client message data).

Binary frames (little endian): server to client, 0x01 message data = u32 subscription id,
u64 log time [ns], payload; 0x02 time = u64 [ns]. Client to server, 0x01 message data = u32
client channel id, payload.
"""
from __future__ import annotations

import json
import socket
import struct
import threading
import time

from websockets.exceptions import ConnectionClosed, InvalidHandshake
from websockets.sync.client import connect

SUBPROTOCOLS = ['foxglove.sdk.v1', 'foxglove.websocket.v1']
MESSAGE_DATA, TIME = 0x01, 0x02
UNKNOWN_CHANNEL = 'Unknown channel ID: '


def free_port() -> int:
    """A TCP port nobody listens on now (for a server started right after)."""
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


class FoxgloveClient:
    """One connection; `poll()` handles the frames that arrived, the rest keeps what they said."""

    def __init__(self, url: str, timeout_s: float = 30.0):
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                # legacy=True: a connection kept open across calls, not a context manager.
                self.socket = connect(url, subprotocols=SUBPROTOCOLS, open_timeout=2.0,
                                      max_size=None, legacy=True)
                break
            except (OSError, InvalidHandshake, TimeoutError):
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)
        self.server_info = None
        self.channels = {}          # channel id -> the advertised channel (dict)
        self.subscriptions = {}     # subscription id -> channel id
        self.messages = {}          # topic -> [(log time [ns], payload bytes)]
        self.times = []             # server times [ns]
        self.text_ops = []
        self.statuses = []          # the server's status messages
        self.refused = []           # channel ids a subscription to was refused as unknown
        self.stray = 0              # messages of subscriptions this client no longer has
        self._next_subscription = 1
        self._next_client_channel = 1

    @property
    def topics(self) -> dict:
        """Topic -> its advertised channel."""
        return {channel['topic']: channel for channel in self.channels.values()}

    def poll(self, timeout_s: float = 0.01) -> int:
        """Handle every frame that arrives within `timeout_s` (then none waits); how many."""
        handled = 0
        wait = timeout_s
        while True:
            try:
                frame = self.socket.recv(timeout=wait)
            except TimeoutError:
                return handled
            self._handle(frame)
            handled += 1
            wait = 0

    def _handle(self, frame) -> None:
        if isinstance(frame, str):
            message = json.loads(frame)
            self.text_ops.append(message['op'])
            if message['op'] == 'serverInfo':
                self.server_info = message
            elif message['op'] == 'advertise':
                self.channels.update({c['id']: c for c in message['channels']})
            elif message['op'] == 'unadvertise':
                for channel_id in message['channelIds']:
                    self.channels.pop(channel_id, None)
            elif message['op'] == 'status':
                self.statuses.append(message)
                # foxglove-sdk 0.30 can refuse a subscription sent within a millisecond of the
                # channel's advertisement; the app subscribes later, a test client at once.
                if message['message'].startswith(UNKNOWN_CHANNEL):
                    self.refused.append(int(message['message'][len(UNKNOWN_CHANNEL):]))
            return
        if frame[0] == MESSAGE_DATA:
            subscription, log_time = struct.unpack_from('<IQ', frame, 1)
            channel_id = self.subscriptions.get(subscription)
            if channel_id is None or channel_id not in self.channels:
                self.stray += 1  # a subscription dropped meanwhile (subscribe_refused)
                return
            topic = self.channels[channel_id]['topic']
            self.messages.setdefault(topic, []).append((log_time, bytes(frame[13:])))
        elif frame[0] == TIME:
            self.times.append(struct.unpack_from('<Q', frame, 1)[0])

    def wait_for(self, predicate, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > deadline:
                return False
            self.poll(0.05)
        return True

    def subscribe(self, topics) -> None:
        subscriptions = []
        for topic in topics:
            subscription = self._next_subscription
            self._next_subscription += 1
            self.subscriptions[subscription] = self.topics[topic]['id']
            subscriptions.append({'id': subscription, 'channelId': self.topics[topic]['id']})
        self.socket.send(json.dumps({'op': 'subscribe', 'subscriptions': subscriptions}))

    def subscribe_refused(self) -> None:
        """Subscribe again to the channels whose subscription was refused as unknown."""
        refused, self.refused = set(self.refused), []
        for subscription, channel_id in list(self.subscriptions.items()):
            if channel_id in refused:
                del self.subscriptions[subscription]
        topics = [self.channels[c]['topic'] for c in refused if c in self.channels]
        if topics:
            time.sleep(0.01)
            self.subscribe(topics)

    def unsubscribe_all(self) -> None:
        self.socket.send(json.dumps({'op': 'unsubscribe',
                                     'subscriptionIds': list(self.subscriptions)}))

    def advertise(self, topic: str, schema_name: str) -> int:
        """Announce publishing `topic` in CDR; returns the client channel id."""
        channel = self._next_client_channel
        self._next_client_channel += 1
        self.socket.send(json.dumps({'op': 'advertise', 'channels': [
            {'id': channel, 'topic': topic, 'encoding': 'cdr', 'schemaName': schema_name}]}))
        return channel

    def publish(self, channel: int, payload: bytes) -> None:
        self.socket.send(struct.pack('<BI', MESSAGE_DATA, channel) + payload)

    def close(self) -> None:
        self.socket.close()


class WatchInBackground(threading.Thread):
    """A client in a thread: connects (retrying) while a flight starts, subscribes to every
    channel as it is advertised, and keeps what arrives until each of `wanted` topics has
    `count` messages and every one of `expected_topics` is advertised, or `timeout_s` passes.
    Then, still subscribed, it calls `while_watching()` (if given) and keeps what it returned in
    `seen_while_watching`."""

    def __init__(self, url: str, wanted, count: int, timeout_s: float = 120.0,
                 expected_topics=(), while_watching=None):
        super().__init__(daemon=True)
        self.url, self.wanted, self.count, self.timeout_s = url, tuple(wanted), count, timeout_s
        self.expected_topics = set(expected_topics)
        self.while_watching = while_watching
        self.seen_while_watching = None
        self.client = None
        self.error = None

    def done(self) -> bool:
        messages = self.client.messages
        return self.expected_topics <= set(self.client.topics) and all(
            len(messages.get(topic, ())) >= self.count for topic in self.wanted)

    def run(self) -> None:
        try:
            self.client = FoxgloveClient(self.url, self.timeout_s)
            deadline = time.monotonic() + self.timeout_s
            subscribed = set()
            while not self.done() and time.monotonic() < deadline:
                self.client.poll(0.05)
                self.client.subscribe_refused()
                new = set(self.client.topics) - subscribed
                if new:
                    self.client.subscribe(sorted(new))
                    subscribed |= new
            if self.while_watching is not None and self.done():
                self.seen_while_watching = self.while_watching()
            self.client.close()
        except (OSError, ConnectionClosed, InvalidHandshake, TimeoutError) as error:
            self.error = error
