"""Child process of test_quad_msgs: publishes every sample message until killed.

    usage: python publish_samples.py TOPIC_PREFIX
"""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException

from quad_common.qos import LATCHED
from tests.foundation.msg_samples import MESSAGE_TYPES, sample


def main() -> None:
    prefix = sys.argv[1]
    rclpy.init()
    node = rclpy.create_node('sample_publisher')
    publishers = {name: node.create_publisher(type(sample(name)), f'{prefix}/{name}', LATCHED)
                  for name in MESSAGE_TYPES}

    def publish_all():
        for name, publisher in publishers.items():
            publisher.publish(sample(name))

    node.create_timer(0.2, publish_all)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
