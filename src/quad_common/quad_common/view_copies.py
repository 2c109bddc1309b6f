"""Decimated copies of a node's control-rate streams, for viewers (the Foxglove bridge).

A viewer that subscribed to a 500 Hz stream would be one more reader to which the middleware
delivers every message, and in lock-step the loop pays for each delivery. So the node that
publishes a stream also publishes its copy on the hidden topic names.view_topic(stream)
(/_view/odom), best effort and newest only (qos.VIEW); a copy is the very message of the stream
at its stamp. The copies are:

- decimated to view_rate_hz of sim time, on the grid of quad_common.decimation (the grid of /tf:
  copies of streams stamped alike keep the same stamps);
- at most view_rate_hz per second of wall time on average too (a budget of wall time that a copy
  spends 1 / view_rate_hz of, holding at most WALL_BUDGET_PERIODS of them): a lock-step graph
  running several times faster than real time would otherwise copy every period of the grid, at
  several times the rate a person can see, and the view's work (publishing, sampling, sending)
  would grow with the graph's speed. In real time this never binds (the slack of the budget
  absorbs the jitter of the steps); and a copy skipped for it is the first of a later period of
  the grid, so stamps stay on it. The viewer samples its readers VIEW_SAMPLES_PER_PERIOD times
  per period, so it takes every copy;
- published only while someone subscribes to the copy: one integer comparison per control
  period, and once per period of the grid a clock read and a subscriber count (about 2 us),
  instead of a publish (about 25-45 us for an Odometry) nobody reads.
"""
from __future__ import annotations

import time

from quad_common.decimation import Decimator
from quad_common.names import view_topic
from quad_common.qos import VIEW
from quad_common.stamps import NANOSECONDS_PER_SECOND

# The most wall-time budget kept, in periods: in real time a step may come up to a period early
# or late without losing a copy (each step's own jitter, not a drift); and after a pause at most
# two copies come at once.
WALL_BUDGET_PERIODS = 2.0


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
        self._wall_period_ns = round(NANOSECONDS_PER_SECOND / rate_hz) \
            if self._due.enabled else 0
        self._budget_cap_ns = round(WALL_BUDGET_PERIODS * self._wall_period_ns)
        self._budget_ns = self._wall_period_ns  # [ns] of wall time: the first copy is due
        self._budget_at_ns = wall_clock()
        self._node = node
        self._publishers = {}
        for topic, msg_type in streams.items():
            self.add_stream(topic, msg_type)

    def due(self, stamp_ns: int) -> bool:
        """Whether the step stamped `stamp_ns` [ns] gets copies: it is the first of its period
        of the grid, and the wall-time budget allows one."""
        if not self._due.due(stamp_ns):
            return False
        now_ns = self._wall_clock()
        self._budget_ns = min(self._budget_cap_ns, self._budget_ns + now_ns - self._budget_at_ns)
        self._budget_at_ns = now_ns
        if self._budget_ns < self._wall_period_ns:
            return False
        self._budget_ns -= self._wall_period_ns
        return True

    def add_stream(self, topic: str, msg_type) -> None:
        """One more stream to copy (quad_common.scene's /tf)."""
        if self._due.enabled:
            self._publishers[topic] = self._node.create_publisher(msg_type, view_topic(topic),
                                                                  VIEW)

    def publish(self, topic: str, msg) -> None:
        """Copy `msg` of stream `topic`, if anyone subscribes to the copy."""
        publisher = self._publishers[topic]
        if publisher.get_subscription_count():
            publisher.publish(msg)
