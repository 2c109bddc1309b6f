"""TrajectoryConfig validation and config/trajectory.yaml."""
import dataclasses
import pathlib

import pytest

from quad_common.names import TRAJECTORY_NODE
from quad_config.fields import ConfigError, field_docs
from quad_config.files import load_config, read_ros_parameters
from quad_trajectory.config import TrajectoryConfig

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
YAML = REPOSITORY / 'config/trajectory.yaml'


def test_yaml_documents_every_field_with_the_defaults():
    parameters = read_ros_parameters(YAML, TRAJECTORY_NODE)
    # (a list field's default is a tuple: configuration is immutable; YAML reads a list)
    fields = {f.name: list(f.default) if isinstance(f.default, tuple) else f.default
              for f in dataclasses.fields(TrajectoryConfig)}
    assert set(parameters) == set(fields)
    assert parameters == fields
    load_config(TrajectoryConfig, YAML, TRAJECTORY_NODE)


def test_every_field_has_a_doc():
    assert all(field_docs(TrajectoryConfig).values())


@pytest.mark.parametrize('overrides, message', [
    ({'total_time_s': -1.0}, 'total_time_s'),
    ({'max_speed_mps': 0.0}, 'max_speed_mps'),
    ({'max_acceleration_mps2': float('nan')}, 'max_acceleration_mps2'),
    ({'solver': 'cvxopt'}, 'solver'),
    ({'gradient': 'secant'}, 'gradient'),
    ({'backtracking_factor': 1.0}, 'backtracking_factor'),
    ({'thrust_fraction': 1.5}, 'thrust_fraction'),
    ({'max_iterations': -1}, 'max_iterations'),
    ({'feasibility_samples_per_segment': 1}, 'feasibility_samples_per_segment'),
    ({'max_time_scale': 0.5}, 'max_time_scale'),
    ({'path_sample_step_s': 0.0}, 'path_sample_step_s'),
])
def test_bad_values_name_the_field(overrides, message):
    with pytest.raises(ConfigError, match=message):
        TrajectoryConfig(**overrides)


def test_settings_views_carry_the_fields():
    config = TrajectoryConfig(max_speed_mps=2.0, gradient='finite-difference',
                              max_repair_rounds=3)
    assert config.feasibility_limits().max_speed_mps == 2.0
    assert config.time_optimization().gradient == 'finite-difference'
    assert config.repair_settings().max_rounds == 3
