"""Environment defaults for every process of the project that starts ROS.

Fast DDS multicasts discovery out of the machine's network interface unless told otherwise, which
is slower and flakier and lets unrelated runs see each other; the project keeps discovery on the
host unless the user chose a range. `ament_index_python` (and with it the message definitions
that bags need) finds packages through AMENT_PREFIX_PATH, which a pip venv does not set.
"""
import os
import sys

DISCOVERY_RANGE = 'ROS_AUTOMATIC_DISCOVERY_RANGE'
DEFAULT_DISCOVERY_RANGE = 'LOCALHOST'


def configure_ros_environment(environ=None) -> dict:
    """Fill in the project's defaults in `environ` (os.environ by default) and return it.

    Values the user set are kept. Call before rclpy.init; child processes inherit the result.
    """
    env = os.environ if environ is None else environ
    env.setdefault(DISCOVERY_RANGE, DEFAULT_DISCOVERY_RANGE)
    prefixes = [p for p in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        env['AMENT_PREFIX_PATH'] = os.pathsep.join(prefixes + [sys.prefix])
    return env
