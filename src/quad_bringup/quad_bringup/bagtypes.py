"""The message definitions and type hashes a rosbag2 bag stores for each topic.

rosbags' built-in Jazzy typestore knows the standard interfaces; the project's own quad_msgs and
crazyflie_interfaces are read from the installed interface files
(<prefix>/share/<package>/msg/*.msg). The RIHS01 type hashes computed from them equal the ones
rosidl generated (a test checks against the installed .json type descriptions), so rosbag2 and
Foxglove accept the bags.
"""
import functools
import os
import pathlib
import sys

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

# The interface packages built here (make setup), each with one of its messages to find it by;
# crazyflie_interfaces for the bags of quad-fly --crazyswarm2.
PROJECT_INTERFACE_PACKAGES = {'quad_msgs': 'PolynomialTrajectory',
                              'crazyflie_interfaces': 'Status'}


def interface_prefixes() -> list:
    """Install prefixes to search for interface files: AMENT_PREFIX_PATH, then this venv."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    return prefixes + [sys.prefix]


def interface_file(package: str, name: str, suffix: str = '.msg') -> pathlib.Path:
    """The installed interface file <prefix>/share/<package>/msg/<name><suffix>."""
    for prefix in interface_prefixes():
        path = pathlib.Path(prefix) / 'share' / package / 'msg' / f'{name}{suffix}'
        if path.exists():
            return path
    raise FileNotFoundError(f'no interface file {package}/msg/{name}{suffix} under '
                            f'{", ".join(interface_prefixes())}')


@functools.lru_cache(maxsize=1)
def typestore():
    """A rosbags typestore with the Jazzy interfaces and the project's own messages."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for package, probe in PROJECT_INTERFACE_PACKAGES.items():
        try:
            directory = interface_file(package, probe).parent
        except FileNotFoundError:
            if package == 'quad_msgs':
                raise
            continue  # crazyflie_interfaces: only quad-fly --crazyswarm2 needs it
        for path in sorted(directory.glob('*.msg')):
            types.update(get_types_from_msg(path.read_text(), f'{package}/msg/{path.stem}'))
    store.register(types)
    return store


def message_definition(type_name: str) -> str:
    """The ros2msg definition text (with dependencies) that rosbag2 stores for `type_name`."""
    definition, _ = typestore().generate_msgdef(type_name, ros_version=2)
    return definition


def type_hash(type_name: str) -> str:
    """The RIHS01 type hash of `type_name`."""
    return typestore().hash_rihs01(type_name)
