"""Decimated copies of a node's control-rate streams, for viewers (the Foxglove bridge).

A viewer that subscribed to a 500 Hz stream would be one more reader to which the middleware
delivers every message, and in lock-step the loop pays for each delivery. So the node that
publishes a stream also publishes its copy on the hidden topic names.view_topic(stream)
(/_view/odom), best effort and newest only (qos.VIEW); a copy is the very message of the stream
at its stamp. The copies are:

- decimated to view_rate_hz of sim time, on the grid of quad_common.decimation (the grid of /tf:
  copies of streams stamped alike keep the same stamps);
- at most VIEW_SAMPLES_PER_PERIOD x view_rate_hz per second of wall time, the rate at which a
  viewer takes them (the bridge samples its readers that often): a lock-step graph running
  several times faster than real time would otherwise publish copies that are replaced before
  anyone takes them (at a real-time factor of 8, three in four). In real time this never binds;
  and a copy skipped for it is the first of a later period of the grid, so stamps stay on it;
- published only while someone subscribes to the copy: one integer comparison per control
  period, and once per period of the grid a clock read and a subscriber count (about 2 us),
  instead of a publish (about 25-45 us for an Odometry) nobody reads.
"""
from __future__ import annotations

import time

from quad_common.decimation import VIEW_SAMPLES_PER_PERIOD, Decimator
from quad_common.names import view_topic
from quad_common.qos import VIEW
from quad_common.stamps import NANOSECONDS_PER_SECOND


class ViewCopies:
    """One node's copies: `streams` maps each stream's topic to its message type.

        if copies.due(stamp_ns):           # once per step, with the step's stamp
            copies.publish(names.ODOM, odom_msg)

    A rate of 0 creates no copy at all (due() is then never true). `wall_clock` [ns] is
    time.monotonic_ns unless a test gives its own.
    """

    def __init__(self, node, rate_hz: float, streams: dict, wall_clock=time.monotonic_ns):
        self._due = Decimator(rate_hz)
        self._wall_clock = wall_clock
        self._wall_period_ns = round(NANOSECONDS_PER_SECOND / (
            VIEW_SAMPLES_PER_PERIOD * rate_hz)) if self._due.enabled else 0
        self._next_wall_ns = 0  # [ns] of wall_clock: no copy before
        self._publishers = {
            topic: node.create_publisher(msg_type, view_topic(topic), VIEW)
            for topic, msg_type in streams.items()} if self._due.enabled else {}

    def due(self, stamp_ns: int) -> bool:
        """Whether the step stamped `stamp_ns` [ns] gets copies: it is the first of its period
        of the grid, and the wall-time budget allows one."""
        if not self._due.due(stamp_ns):
            return False
        now_ns = self._wall_clock()
        if now_ns < self._next_wall_ns:
            return False
        # On average one per wall period, not each gap rounded up to whole periods of the grid;
        # a pause (real time, a slow step) leaves a backlog of one at most.
        self._next_wall_ns = max(self._next_wall_ns, now_ns - self._wall_period_ns) + \
            self._wall_period_ns
        return True

    def publish(self, topic: str, msg) -> None:
        """Copy `msg` of stream `topic`, if anyone subscribes to the copy."""
        publisher = self._publishers[topic]
        if publisher.get_subscription_count():
            publisher.publish(msg)
