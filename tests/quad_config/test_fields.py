"""quad_common.config: typed dataclasses from YAML, with errors that name file and field."""
import dataclasses

import pytest

from quad_config.fields import (ConfigError, documented, field_docs, from_mapping, require_choice,
                                require_positive)
from quad_config.files import load_config, read_ros_parameters


@dataclasses.dataclass(frozen=True)
class ExampleConfig:
    margin: float = documented(0.2, '[m] inflation margin')
    iterations: int = documented(10, 'iteration budget')
    algorithm: str = documented('astar', "'astar' or 'dijkstra'")
    enabled: bool = documented(True, 'switch')
    start: tuple[float, ...] = documented((0.0, 0.0, 1.0), '[m] start')

    def __post_init__(self):
        require_positive(self, 'margin')
        require_choice(self, 'algorithm', ('astar', 'dijkstra'))


def test_from_mapping_coerces_ints_to_floats_and_lists_to_tuples():
    config = from_mapping(ExampleConfig, {'margin': 1, 'start': [1, 2, 3]})
    assert config.margin == 1.0 and isinstance(config.margin, float)
    assert config.start == (1.0, 2.0, 3.0)


@pytest.mark.parametrize('mapping, words', [
    ({'margn': 0.1}, ['unknown', 'margn']),
    ({'margin': 'wide'}, ['margin', 'number']),
    ({'margin': -1.0}, ['margin', '> 0']),
    ({'margin': float('nan')}, ['margin']),
    ({'iterations': 2.5}, ['iterations', 'integer']),
    ({'enabled': 'yes'}, ['enabled', 'true or false']),
    ({'algorithm': 'bfs'}, ['algorithm', 'astar']),
    ({'start': 3.0}, ['start', 'list']),
    ({'start': [1.0, 'x']}, ['start[1]']),
])
def test_bad_values_are_rejected_by_name(mapping, words):
    with pytest.raises(ConfigError) as error:
        from_mapping(ExampleConfig, mapping, 'example.yaml')
    for word in ['example.yaml'] + words:
        assert word in str(error.value)


def test_documented_refuses_mutable_defaults():
    with pytest.raises(TypeError):
        documented([1.0], 'a list')


def test_field_docs_carry_units():
    assert field_docs(ExampleConfig)['margin'] == '[m] inflation margin'


def test_ros_parameter_file_sections(tmp_path):
    path = tmp_path / 'params.yaml'
    path.write_text('/**:\n  ros__parameters:\n    use_sim_time: true\n    margin: 0.3\n'
                    'planner:\n  ros__parameters:\n    iterations: 4\n')
    assert read_ros_parameters(path, 'planner') == {
        'use_sim_time': True, 'margin': 0.3, 'iterations': 4}
    config = load_config(ExampleConfig, path, 'planner', algorithm='dijkstra', margin=None)
    assert (config.margin, config.iterations, config.algorithm) == (0.3, 4, 'dijkstra')


@pytest.mark.parametrize('text, words', [
    ('planner: [1, 2]\n', ['planner', 'ros__parameters']),
    ('- a\n- b\n', ['mapping']),
    ('planner: {ros__parameters: {a: [}\n', ['not valid YAML']),
])
def test_malformed_parameter_files_name_the_file(tmp_path, text, words):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(ConfigError) as error:
        read_ros_parameters(path, 'planner')
    assert str(path) in str(error.value)
    for word in words:
        assert word in str(error.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match='missing.yaml: cannot read'):
        read_ros_parameters(tmp_path / 'missing.yaml', 'planner')


@pytest.mark.parametrize('content, words', [
    (None, ['cannot read the thing']),
    (b'\xff\xfe\x00', ['not a text']),
    (b'{"a": [1, 2}', ['not valid JSON', 'line 1']),
])
def test_read_json_names_the_file_and_the_problem(tmp_path, content, words):
    from quad_config.files import read_json

    class ThingError(ValueError):
        pass
    path = tmp_path / 'thing.json'
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ThingError) as error:
        read_json(path, ThingError, 'thing')
    for word in [str(path)] + words:
        assert word in str(error.value)
    path.write_text('{"a": [1, 2]}')
    assert read_json(path, ThingError) == {'a': [1, 2]}
