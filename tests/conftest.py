"""Test-wide ROS isolation and helpers.

Every run (and every worker of pytest -n) picks its own ROS_DOMAIN_ID (unless
QUADFLIGHT_TEST_DOMAIN_ID pins one) and keeps
discovery on localhost, so concurrent runs on one machine never see each other. This happens at
import, before any test module imports rclpy; child processes inherit it.
"""
import os

import pytest

from quad_common.ros_env import configure_ros_environment

# A worker of pytest -n (make test) is a process of its own, so the pid tells workers apart; a
# pinned domain is offset by the worker's number (gw0, gw1, ...) for the same reason.
_WORKER = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:])
TEST_DOMAIN_ID = (int(os.environ['QUADFLIGHT_TEST_DOMAIN_ID']) + _WORKER
                  if 'QUADFLIGHT_TEST_DOMAIN_ID' in os.environ else 1 + os.getpid() % 200)
os.environ['ROS_DOMAIN_ID'] = str(TEST_DOMAIN_ID)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
configure_ros_environment()

# tools/tolerance_margins.py: log each checked tolerance's largest error (tests/tolerance_log.py).
if os.environ.get('QUADFLIGHT_TOLERANCE_LOG'):
    pytest_plugins = ['tests.tolerance_log']


@pytest.fixture
def ros_context():
    """A private, initialised rclpy Context on this run's domain; shut down afterwards."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=TEST_DOMAIN_ID)
    yield context
    rclpy.try_shutdown(context=context)


@pytest.fixture
def ros_executor(ros_context):
    """A SingleThreadedExecutor on the private context (nodes added by the test)."""
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=ros_context)
    yield executor
    for node in list(executor.get_nodes()):
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()
