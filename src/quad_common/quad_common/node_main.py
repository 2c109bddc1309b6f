"""The common `main` of the project's nodes: environment, init, a heartbeat, spin, clean
shutdown."""
import signal
import sys
import threading
import typing

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

from quad_common.heartbeat import Heartbeat
from quad_common.parameters import ParameterError
from quad_common.ros_env import configure_ros_environment
from quad_config.fields import ConfigError

# [s] longest wait of one spin_once: bounds how late a stop request is noticed.
SPIN_PERIOD_S = 0.1


def spin_until_stopped(executor, context, stop: threading.Event) -> None:
    """Spin until `stop` is set or the context shuts down.

    EventsExecutor.spin() of this rclpy never returns once the context is shut down (it
    busy-loops), and rclpy's own signal handler shuts the context down under a running callback,
    whose next publish then fails. So the nodes take SIGINT/SIGTERM themselves: the handler only
    sets `stop`, the callback in progress finishes, and the loop ends between callbacks.
    """
    while context.ok() and not stop.is_set():
        executor.spin_once(timeout_sec=SPIN_PERIOD_S)


def stop_on_signals(stop: threading.Event) -> None:
    """SIGINT and SIGTERM set `stop` (main thread only, as Python requires)."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.set())


def run_node(node_factory: typing.Callable, args=None, startup_errors=()) -> int:
    """Run one node until SIGINT/SIGTERM; return the process exit code.

    A configuration error at start-up (ParameterError, ConfigError, or one of `startup_errors`)
    gives one line on stderr naming what is wrong, and exit code 2.
    EventsExecutor: the stock MultiThreadedExecutor of this rclpy stalls (rclpy issue 1452).
    """
    configure_ros_environment()
    stop = threading.Event()
    stop_on_signals(stop)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = node_factory()
    except (ParameterError, ConfigError, *startup_errors) as error:
        print(f'{sys.argv[0].rsplit("/", 1)[-1]}: {error}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    heartbeat = Heartbeat(node)  # for a watchdog (quad-fly's) to tell a hung node
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        spin_until_stopped(executor, node.context, stop)
    finally:
        heartbeat.stop()
        close = getattr(node, 'close', None)
        if close is not None:
            close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
