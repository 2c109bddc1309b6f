"""Typed, documented configuration dataclasses and their loading from YAML (no rclpy).

Every gain, limit and option of the project is a field of a dataclass, declared with
`documented(default, doc)` so that its unit and meaning travel with it: nodes declare one ROS
parameter per field (quad_common.parameters), and the command-line tools read the same fields from
the same YAML files in config/. Validation lives in each dataclass's __post_init__ and raises
ConfigError naming the field.
"""
import dataclasses
import json
import math
import pathlib
import typing

import yaml


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type, or out of range."""


def documented(default, doc: str):
    """A dataclass field with a default and a description (unit first, e.g. '[m] ...')."""
    if isinstance(default, (list, dict, set)):
        raise TypeError('use a tuple for sequence defaults: configuration is immutable')
    return dataclasses.field(default=default, metadata={'doc': doc})


def field_docs(config_cls) -> dict:
    """Field name to its description, for --help texts and parameter descriptors."""
    return {f.name: f.metadata.get('doc', '') for f in dataclasses.fields(config_cls)}


def require(condition: bool, message: str) -> None:
    if not condition:
        raise ConfigError(message)


def require_positive(config, *names: str) -> None:
    for name in names:
        value = getattr(config, name)
        require(math.isfinite(value) and value > 0,
                f'{name} must be a finite number > 0, got {value!r}')


def require_non_negative(config, *names: str) -> None:
    for name in names:
        value = getattr(config, name)
        require(math.isfinite(value) and value >= 0,
                f'{name} must be a finite number >= 0, got {value!r}')


def require_choice(config, name: str, choices) -> None:
    value = getattr(config, name)
    require(value in choices,
            f'{name} must be one of {", ".join(map(str, choices))}, got {value!r}')


def _coerce(name: str, value, hint):
    """`value` as the field type `hint`, or ConfigError naming the field."""
    origin = typing.get_origin(hint)
    if origin is tuple:
        element = typing.get_args(hint)[0]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f'{name} must be a list, got {value!r}')
        return tuple(_coerce(f'{name}[{i}]', v, element) for i, v in enumerate(value))
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'{name} must be a number, got {value!r}')
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f'{name} must be an integer, got {value!r}')
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f'{name} must be true or false, got {value!r}')
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f'{name} must be a string, got {value!r}')
        return value
    raise TypeError(f'unsupported configuration type {hint!r} for {name}')


def from_mapping(config_cls, mapping: dict, source: str = 'configuration'):
    """Build `config_cls` from a dict, rejecting unknown keys and wrong types by name."""
    if not isinstance(mapping, dict):
        raise ConfigError(f'{source}: expected a mapping of parameters, got {mapping!r}')
    hints = typing.get_type_hints(config_cls)
    names = {f.name for f in dataclasses.fields(config_cls) if f.init}
    unknown = sorted(set(mapping) - names)
    if unknown:
        raise ConfigError(f'{source}: unknown parameter(s) {", ".join(unknown)}; '
                          f'known: {", ".join(sorted(names))}')
    try:
        values = {k: _coerce(k, v, hints[k]) for k, v in mapping.items()}
        return config_cls(**values)
    except ConfigError as error:
        raise ConfigError(f'{source}: {error}') from None


def read_yaml(path) -> dict:
    """A YAML file as a dict, with errors that name the file."""
    path = pathlib.Path(path)
    try:
        with open(path) as stream:
            data = yaml.safe_load(stream)
    except OSError as error:
        raise ConfigError(f'{path}: cannot read: {error.strerror}') from None
    except yaml.YAMLError as error:
        raise ConfigError(f'{path}: not valid YAML: {error}') from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f'{path}: expected a mapping at the top level')
    return data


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
