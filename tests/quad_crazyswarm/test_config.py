"""Crazyswarm2's crazyflies.yaml as the server reads it: the enabled robots, frames, firmware
parameters, log rates and the flat parameters; bad files refused naming what is wrong."""
import pytest
import yaml

from quad_config.paths import config_file
from quad_crazyswarm.config import CrazyfliesError, flatten, load_swarm, parse_swarm

# Crazyswarm2's own crazyflies.yaml (crazyflie/config/crazyflies.yaml at f6154e2), its
# comments left out: cf5 is disabled there.
CRAZYSWARM2_DEFAULT = """
fileversion: 3
robots:
  cf231:
    enabled: true
    uri: radio://0/80/2M/E7E7E7E7E7
    initial_position: [0.0, 0.0, 0.0]
    type: cf21
  cf5:
    enabled: false
    uri: radio://0/80/2M/E7E7E7E705
    initial_position: [0.0, -0.5, 0.0]
    type: cf21
robot_types:
  cf21:
    motion_capture:
      tracking: "librigidbodytracker"
      marker: default_single_marker
      dynamics: default
    big_quad: false
    battery:
      voltage_warning: 3.8
      voltage_critical: 3.7
all:
  firmware_logging:
    enabled: true
    default_topics:
      pose:
        frequency: 10
      status:
        frequency: 1
  firmware_params:
    commander:
      enHighLevel: 1
    stabilizer:
      estimator: 2
      controller: 2
    locSrv:
      extPosStdDev: 1e-3
      extQuatStdDev: 0.5e-1
  reference_frame: "world"
  broadcasts:
    num_repeats: 15
    delay_between_repeats_ms: 1
"""


def swarm_of(text):
    return parse_swarm(yaml.safe_load(text), 'test.yaml')


def test_crazyswarm2s_default_file_gives_its_one_enabled_robot():
    swarm = swarm_of(CRAZYSWARM2_DEFAULT)
    assert [robot.name for robot in swarm.robots] == ['cf231']
    robot = swarm.robots[0]
    assert robot.uri.endswith('E7') and robot.initial_position == (0.0, 0.0, 0.0)
    assert robot.frame == 'world' and robot.robot_type == 'cf21'
    # 1e-3 is a string to YAML 1.1 (PyYAML) and a double to ROS's parameter parser
    assert robot.firmware_params['locSrv.extPosStdDev'] == 1e-3
    assert robot.firmware_params['commander.enHighLevel'] == 1
    assert (swarm.pose_rate_hz, swarm.status_rate_hz) == (10.0, 1.0)
    assert swarm.parameters['robots.cf231.initial_position'] == [0.0, 0.0, 0.0]
    assert swarm.parameters['robots.cf5.uri'] == 'radio://0/80/2M/E7E7E7E705'
    assert swarm.parameters['all.broadcasts.num_repeats'] == 15


def test_the_shipped_file_has_the_robots_the_examples_address():
    swarm = load_swarm(config_file('crazyflies.yaml'))
    # swap.py addresses crazyfliesById[231] and [5]: the last byte of the URI, in hex
    assert sorted(int(robot.uri[-2:], 16) for robot in swarm.robots) == [5, 231]


def test_frames_and_firmware_parameters_follow_all_then_type_then_robot():
    data = yaml.safe_load(CRAZYSWARM2_DEFAULT)
    data['robot_types']['cf21']['reference_frame'] = 'mocap'
    data['robot_types']['cf21']['firmware_params'] = {'stabilizer': {'controller': 1}}
    data['robots']['cf5']['enabled'] = True
    data['robots']['cf5']['reference_frame'] = 'odom_cf5'
    data['robots']['cf5']['firmware_params'] = {'stabilizer': {'controller': 3}}
    cf231, cf5 = parse_swarm(data).robots
    assert (cf231.frame, cf5.frame) == ('mocap', 'odom_cf5')
    assert cf231.firmware_params['stabilizer.controller'] == 1
    assert cf5.firmware_params['stabilizer.controller'] == 3


def test_flatten_gives_ros_parameter_values():
    flat = flatten({'a': {'b': [0, 1.5, 2], 'c': [1, 2], 'd': [], 'e': None, 'f': 'x'}})
    assert flat == {'a.b': [0.0, 1.5, 2.0], 'a.c': [1, 2], 'a.f': 'x'}


@pytest.mark.parametrize('change, message', [
    (lambda d: d.update(fileversion=2), 'fileversion 2 is not supported'),
    (lambda d: d['robots']['cf231'].update(enabled=False), 'no robot is enabled'),
    (lambda d: d['robots']['cf231'].update(initial_position=[0, 0]), 'initial_position must'),
    (lambda d: d['robots']['cf231'].update(initial_position=[0, 0, -1]), 'below the floor'),
    (lambda d: d['robots']['cf231'].update(type='cf3'), "type 'cf3' is not one of"),
    (lambda d: d['robots']['cf231'].update(uri=''), 'uri must be a non-empty string'),
    (lambda d: d['all']['firmware_params'].update(x={'y': 'on'}), 'must be a number'),
    (lambda d: d['robots'].update(all=dict(d['robots']['cf231'])), "may not be named 'all'"),
])
def test_bad_files_are_refused_naming_what_is_wrong(change, message):
    data = yaml.safe_load(CRAZYSWARM2_DEFAULT)
    change(data)
    with pytest.raises(CrazyfliesError, match=message):
        parse_swarm(data, 'test.yaml')


def test_an_unreadable_file_is_one_line(tmp_path):
    with pytest.raises(CrazyfliesError, match='cannot be read'):
        load_swarm(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('robots: [\n')
    with pytest.raises(CrazyfliesError, match='not valid YAML') as error:
        load_swarm(bad)
    assert '\n' not in str(error.value)
