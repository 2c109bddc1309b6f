"""The common `main` of the project's nodes: environment, init, spin, clean shutdown."""
import sys
import typing

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor

from quad_common.config import ConfigError
from quad_common.parameters import ParameterError
from quad_common.ros_env import configure_ros_environment


def run_node(node_factory: typing.Callable, args=None) -> int:
    """Run one node until SIGINT/SIGTERM; return the process exit code.

    A configuration error at start-up gives one line on stderr naming the parameter, and 2.
    EventsExecutor: the stock MultiThreadedExecutor of this rclpy stalls (rclpy issue 1452).
    """
    configure_ros_environment()
    rclpy.init(args=args)
    try:
        node = node_factory()
    except (ParameterError, ConfigError) as error:
        print(f'{sys.argv[0].rsplit("/", 1)[-1]}: {error}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        close = getattr(node, 'close', None)
        if close is not None:
            close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
