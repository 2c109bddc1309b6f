"""Controller configuration: the shipped YAML matches the defaults, bad values are named."""
import dataclasses
import pathlib

import pytest

from quad_config.fields import ConfigError, from_mapping
from quad_control.config import ControllerGains, ControllerNodeConfig, load_controller_config

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config' / 'controller.yaml'


def test_shipped_yaml_loads_and_equals_the_dataclass_defaults():
    gains, node = load_controller_config(CONFIG)
    assert gains == ControllerGains()
    assert node == ControllerNodeConfig()


def test_shipped_yaml_sets_every_field():
    text = CONFIG.read_text()
    for cls in (ControllerGains, ControllerNodeConfig):
        for field in dataclasses.fields(cls):
            assert f'    {field.name}:' in text, field.name


@pytest.mark.parametrize('mapping, word', [
    ({'law': 'pid'}, 'law'),
    ({'position_gain': (1.0, 2.0)}, 'position_gain'),
    ({'attitude_gain': (1.0, -2.0, 3.0)}, 'attitude_gain'),
    ({'velocity_gain': (1.0, float('nan'), 3.0)}, 'velocity_gain'),
    ({'min_force_norm': 0.0}, 'min_force_norm'),
    ({'positon_gain': (1.0, 1.0, 1.0)}, 'positon_gain'),
    ({'disturbance_observer_bandwidth': 0.0}, 'disturbance_observer_bandwidth'),
    ({'disturbance_observer_damping': float('inf')}, 'disturbance_observer_damping'),
    ({'disturbance_observer_limit': (1.0, 0.0, 1.0)}, 'disturbance_observer_limit'),
    ({'disturbance_rate_bandwidth': -1.0}, 'disturbance_rate_bandwidth'),
])
def test_bad_gains_name_the_field(mapping, word):
    with pytest.raises(ConfigError, match=word):
        from_mapping(ControllerGains, mapping)


def test_unknown_key_in_the_yaml_is_rejected(tmp_path):
    path = tmp_path / 'controller.yaml'
    path.write_text('quad_control:\n  ros__parameters:\n    kp: 3.0\n')
    with pytest.raises(ConfigError, match='kp'):
        load_controller_config(path)


def test_node_options_are_validated():
    with pytest.raises(ConfigError, match='status_period_s'):
        ControllerNodeConfig(status_period_s=-1.0)
    with pytest.raises(ConfigError, match='map_frame'):
        ControllerNodeConfig(map_frame='')
