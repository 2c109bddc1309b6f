"""Child process of test_node_main: a node kept busy publishing, run through run_node."""
import sys

from rclpy.node import Node
from std_msgs.msg import String

from quad_common.node_main import run_node
from quad_common.qos import STREAM


class BusyNode(Node):
    """Publishes from a 1 ms timer so that a signal is likely to land inside a callback."""

    def __init__(self):
        super().__init__('busy_node')
        self._publisher = self.create_publisher(String, '/busy_node/chatter', STREAM)
        self.create_timer(0.001, self._tick)
        print('busy_node: ready', flush=True)

    def _tick(self):
        for _ in range(20):
            self._publisher.publish(String(data='x' * 100))

    def close(self):
        print('busy_node: closed', flush=True)


if __name__ == '__main__':
    sys.exit(run_node(BusyNode))
