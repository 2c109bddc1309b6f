"""Typed, documented configuration dataclasses (pure: no ROS).

Every gain, limit and option of the project is a field of a dataclass, declared with
`documented(default, doc)` so that its unit and meaning travel with it: nodes declare one ROS
parameter per field (quad_common.parameters), and the command-line tools read the same fields from
the same YAML files in config/ (quad_config.files). Validation lives in each dataclass's
__post_init__ and raises ConfigError naming the field.
"""
import dataclasses
import math
import typing


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type, or out of range."""


def documented(default, doc: str):
    """A dataclass field with a default and a description (unit first, e.g. '[m] ...')."""
    if isinstance(default, (list, dict, set)):
        raise TypeError('use a tuple for sequence defaults: configuration is immutable')
    return dataclasses.field(default=default, metadata={'doc': doc})


def required(doc: str):
    """A dataclass field without a default (a constant every instance must state) and its
    description."""
    return dataclasses.field(metadata={'doc': doc})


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
    missing = [f.name for f in dataclasses.fields(config_cls) if f.init and f.name not in mapping
               and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    if missing:
        raise ConfigError(f'{source}: missing {", ".join(missing)}')
    try:
        values = {k: _coerce(k, v, hints[k]) for k, v in mapping.items()}
        return config_cls(**values)
    except ConfigError as error:
        raise ConfigError(f'{source}: {error}') from None
