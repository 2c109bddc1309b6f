"""A heartbeat on /_heartbeat/<node> that the node's own executor beats (for nodes only).

quad-fly's watchdog takes a node whose beats stop for a hung one
(quad_bringup.mission.supervision): the beat is a steady-clock timer of the node's executor, so a
callback that blocks the executor stops it, while the DDS threads, which would keep a liveliness
lease alive, run on.
"""
from rclpy.clock import Clock, ClockType
from std_msgs.msg import Header

from quad_common.qos import HEARTBEAT


def heartbeat_topic(node_name: str) -> str:
    """The heartbeat of a node: '/_heartbeat/quad_control', hidden like the copies for viewers
    (bags and topic lists leave it out). Any node's: nothing here knows the graph."""
    return f'/_heartbeat/{node_name}'


# [s] wall period of the beats: far below any hang timeout, and 2 messages a second cost nothing.
HEARTBEAT_PERIOD_S = 0.5


class Heartbeat:
    """Beats for `node` every HEARTBEAT_PERIOD_S of steady (wall) time."""

    def __init__(self, node):
        self._clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._msg = Header(frame_id=node.get_name())
        self._publisher = node.create_publisher(Header, heartbeat_topic(node.get_name()),
                                                HEARTBEAT)
        self._timer = node.create_timer(HEARTBEAT_PERIOD_S, self._beat, clock=self._clock)
        self._beat()

    def _beat(self) -> None:
        self._msg.stamp = self._clock.now().to_msg()
        self._publisher.publish(self._msg)

    def stop(self) -> None:
        self._timer.cancel()
