"""Crazyswarm2's crazyflies.yaml (fileversion 3), read as Crazyswarm2's servers read it (pure).

What the simulator uses of it: `robots` (each with `enabled`, `uri`, `initial_position` [m] in
the reference frame, `type`, a name of `robot_types`), the reference frame (`all`, then the
robot type's, then the robot's `reference_frame`; default 'world'), the firmware parameters
(`firmware_params` of `all`, the type and the robot, later ones winning) and the rates of the
default log topics (`firmware_logging.default_topics`: pose and status [Hz]). Every entry of the
file also becomes a parameter of the crazyflie_server node (`robots.cf231.uri`, ...), as
Crazyswarm2's launch file passes the file to its server.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import re

import yaml

SUPPORTED_FILEVERSION = 3
DEFAULT_FRAME = 'world'
# [Hz] Crazyswarm2's default log rates (its crazyflies.yaml: pose 10 Hz, status 1 Hz).
DEFAULT_POSE_RATE_HZ = 10.0
DEFAULT_STATUS_RATE_HZ = 1.0
# ROS parameter names: tokens of letters, digits and underscores.
_NAME = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
# YAML 1.1 (PyYAML) reads 1e-3 as a string; ROS's parameter parser reads it as a double.
_FLOAT = re.compile(r'^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$')


class CrazyfliesError(ValueError):
    """A crazyflies.yaml the server cannot use, and why."""


@dataclasses.dataclass(frozen=True)
class Robot:
    """One enabled robot: its name (the namespace of its services and topics), radio URI,
    initial position [m] (x, y, z in `frame`, on the ground at z), robot type, frame, and its
    firmware parameters (`group.name` -> int or float)."""

    name: str
    uri: str
    initial_position: tuple
    robot_type: str
    frame: str
    firmware_params: dict


@dataclasses.dataclass(frozen=True)
class Swarm:
    """The enabled robots of a crazyflies.yaml, the firmware parameters of `all`, the log
    rates [Hz] (0: not published) and every entry as a flat parameter (name -> value)."""

    robots: tuple
    all_firmware_params: dict
    pose_rate_hz: float
    status_rate_hz: float
    parameters: dict


def _ros_value(value):
    """A YAML scalar as ROS's parameter parser reads it (numeric strings are doubles)."""
    if isinstance(value, str) and _FLOAT.match(value):
        return float(value)
    return value


def flatten(tree: dict, prefix: str = '') -> dict:
    """Nested mappings as dotted parameter names; lists become arrays (integers widened to
    doubles when mixed); empty lists, nulls and names ROS refuses are left out."""
    flat = {}
    for key, value in tree.items():
        if not _NAME.match(str(key)):
            continue
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(flatten(value, name + '.'))
        elif isinstance(value, list):
            items = [_ros_value(v) for v in value]
            if items and all(isinstance(v, bool) for v in items):
                flat[name] = items
            elif items and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                               for v in items):
                flat[name] = items if all(isinstance(v, int) for v in items) else \
                    [float(v) for v in items]
            elif items and all(isinstance(v, str) for v in items):
                flat[name] = items
        elif value is not None:
            flat[name] = _ros_value(value)
    return flat


def _mapping(value, where: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise CrazyfliesError(f'{where} must be a mapping, got {value!r}')
    return value


def _firmware_params(section: dict, where: str) -> dict:
    params = {}
    for name, value in flatten(_mapping(section.get('firmware_params'),
                                        f'{where}.firmware_params')).items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise CrazyfliesError(f'{where}.firmware_params.{name} must be a number, got '
                                  f'{value!r}')
        params[name] = value
    return params


def _rate(logging: dict, topic: str, default: float) -> float:
    topics = logging.get('default_topics')
    if logging.get('enabled', True) is False or (logging and topics is None):
        return 0.0
    if topics is None:
        return default
    entry = _mapping(topics, 'all.firmware_logging.default_topics').get(topic)
    if entry is None:
        return 0.0
    rate = _mapping(entry, f'default_topics.{topic}').get('frequency', default)
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not \
            (math.isfinite(rate) and rate >= 0):
        raise CrazyfliesError(f'all.firmware_logging.default_topics.{topic}.frequency must '
                              f'be a number >= 0 [Hz], got {rate!r}')
    return float(rate)


def _robot(name: str, entry, types: dict, all_section: dict) -> Robot:
    where = f'robots.{name}'
    entry = _mapping(entry, where)
    if not _NAME.match(name):
        raise CrazyfliesError(f'{where}: a robot name must be a ROS name token (letters, '
                              'digits, underscores)')
    position = entry.get('initial_position')
    if not (isinstance(position, list) and len(position) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in position)):
        raise CrazyfliesError(f'{where}.initial_position must be three finite numbers [m], '
                              f'got {position!r}')
    if position[2] < 0:
        raise CrazyfliesError(f'{where}.initial_position: z = {position[2]} m is below the '
                              'floor (z = 0)')
    robot_type = entry.get('type')
    if robot_type not in types:
        raise CrazyfliesError(f'{where}.type {robot_type!r} is not one of robot_types '
                              f'({", ".join(sorted(types)) or "none"})')
    type_section = _mapping(types[robot_type], f'robot_types.{robot_type}')
    uri = entry.get('uri', '')
    if not isinstance(uri, str) or not uri:
        raise CrazyfliesError(f'{where}.uri must be a non-empty string, got {uri!r}')
    frame = entry.get('reference_frame', type_section.get(
        'reference_frame', all_section.get('reference_frame', DEFAULT_FRAME)))
    firmware = {**_firmware_params(all_section, 'all'),
                **_firmware_params(type_section, f'robot_types.{robot_type}'),
                **_firmware_params(entry, where)}
    return Robot(name, uri, tuple(float(v) for v in position), robot_type, str(frame),
                 firmware)


def parse_swarm(data, source: str = 'crazyflies.yaml') -> Swarm:
    """The Swarm of a parsed crazyflies.yaml (CrazyfliesError naming what is wrong)."""
    if not isinstance(data, dict):
        raise CrazyfliesError(f'{source}: not a mapping')
    version = data.get('fileversion')
    if version != SUPPORTED_FILEVERSION:
        raise CrazyfliesError(f'{source}: fileversion {version!r} is not supported (only '
                              f'{SUPPORTED_FILEVERSION}, Crazyswarm2\'s current format)')
    try:
        types = _mapping(data.get('robot_types'), 'robot_types')
        all_section = _mapping(data.get('all'), 'all')
        robots = tuple(_robot(str(name), entry, types, all_section)
                       for name, entry in _mapping(data.get('robots'), 'robots').items()
                       if isinstance(entry, dict) and entry.get('enabled') is True)
        logging = _mapping(all_section.get('firmware_logging'), 'all.firmware_logging')
        swarm = Swarm(robots, _firmware_params(all_section, 'all'),
                      _rate(logging, 'pose', DEFAULT_POSE_RATE_HZ),
                      _rate(logging, 'status', DEFAULT_STATUS_RATE_HZ), flatten(data))
    except CrazyfliesError as error:
        raise CrazyfliesError(f'{source}: {error}') from None
    if not robots:
        raise CrazyfliesError(f'{source}: no robot is enabled')
    if 'all' in {robot.name for robot in robots}:
        raise CrazyfliesError(f"{source}: a robot may not be named 'all' (the broadcasts' "
                              'namespace)')
    return swarm


def load_swarm(path) -> Swarm:
    """The Swarm of a crazyflies.yaml file."""
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise CrazyfliesError(f'{path}: cannot be read ({error.strerror})') from None
    except yaml.YAMLError as error:
        raise CrazyfliesError(f'{path}: not valid YAML ({error})'.splitlines()[0]) from None
    return parse_swarm(data, str(path))
