"""The common `main` of the project's nodes: environment, init, spin, clean shutdown."""
import sys
import typing

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor

from quad_common.config import ConfigError
from quad_common.parameters import ParameterError
from quad_common.ros_env import configure_ros_environment


# [s] longest wait of one spin_once: bounds how late a shutdown is noticed.
SPIN_PERIOD_S = 0.1


def spin_until_shutdown(executor, context) -> None:
    """Spin until the context shuts down (SIGINT/SIGTERM) or KeyboardInterrupt.

    EventsExecutor.spin() of this rclpy never returns once a signal has shut the context down
    (it busy-loops); spin_once with a timeout sees the shutdown and returns.
    """
    while context.ok():
        executor.spin_once(timeout_sec=SPIN_PERIOD_S)


def run_node(node_factory: typing.Callable, args=None, startup_errors=()) -> int:
    """Run one node until SIGINT/SIGTERM; return the process exit code.

    A configuration error at start-up (ParameterError, ConfigError, or one of `startup_errors`)
    gives one line on stderr naming what is wrong, and exit code 2.
    EventsExecutor: the stock MultiThreadedExecutor of this rclpy stalls (rclpy issue 1452).
    """
    configure_ros_environment()
    rclpy.init(args=args)
    try:
        node = node_factory()
    except (ParameterError, ConfigError, *startup_errors) as error:
        print(f'{sys.argv[0].rsplit("/", 1)[-1]}: {error}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        spin_until_shutdown(executor, node.context)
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
