"""Reading configuration files: YAML mappings, JSON documents and ROS 2 --params-file sections,
with errors that name the file (pure: no ROS)."""
import json
import pathlib

import yaml

from quad_config.fields import ConfigError, from_mapping


def read_yaml(path) -> dict:
    """A YAML file as a dict, with errors that name the file."""
    path = pathlib.Path(path)
    try:
        with open(path) as stream:
            data = yaml.safe_load(stream)
    except OSError as error:
        raise ConfigError(f'{path}: cannot read: {error.strerror}') from None
    except yaml.YAMLError as error:
        raise ConfigError(f'{path}: not valid YAML: {yaml_problem(error)}') from None
    except UnicodeDecodeError:
        raise ConfigError(f'{path}: not a text (YAML) file') from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f'{path}: expected a mapping at the top level')
    return data


def yaml_problem(error: yaml.YAMLError) -> str:
    """PyYAML's error in one line: what is wrong and where (its own text spans several)."""
    problem = getattr(error, 'problem', None)
    mark = getattr(error, 'problem_mark', None)
    if problem and mark is not None:
        return f'{problem} at line {mark.line + 1}, column {mark.column + 1}'
    return ' '.join(str(error).split())


def read_json(path, error_type=ConfigError, what: str = 'file'):
    """The JSON content of a file; `error_type` naming the file for an unreadable file, one
    that is not text, or invalid JSON (with the line and column)."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise error_type(f'{path}: cannot read the {what}: {error.strerror}') from None
    except UnicodeDecodeError:
        raise error_type(f'{path}: not a text (JSON) file') from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise error_type(f'{path}: not valid JSON: {error.msg} at line {error.lineno}, '
                         f'column {error.colno}') from None


def read_ros_parameters(path, node_name: str) -> dict:
    """The `ros__parameters` of `node_name` in a ROS 2 --params-file YAML (wildcard '/**' too)."""
    data = read_yaml(path)
    parameters = {}
    for key in ('/**', node_name, '/' + node_name):
        section = data.get(key)
        if section is None:
            continue
        if not isinstance(section, dict) or not isinstance(section.get('ros__parameters'), dict):
            raise ConfigError(f'{path}: section {key!r} has no ros__parameters mapping')
        parameters.update(section['ros__parameters'])
    return parameters


def load_config(config_cls, path, node_name: str, **overrides):
    """`config_cls` from a ROS parameter file's section for `node_name`, then `overrides`."""
    mapping = read_ros_parameters(path, node_name) if path is not None else {}
    mapping = {k: v for k, v in mapping.items() if k != 'use_sim_time'}
    mapping.update({k: v for k, v in overrides.items() if v is not None})
    return from_mapping(config_cls, mapping, str(path) if path else 'configuration')
