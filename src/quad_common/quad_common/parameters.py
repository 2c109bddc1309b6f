"""Declare a node's ROS parameters from a configuration dataclass and validate them at start-up.

One parameter per dataclass field, typed from its annotation, with the field's default and its
documentation as the descriptor's description. Parameters are read-only: the nodes read them once
at start-up. A value of the wrong type or out of range raises ParameterError naming the parameter,
which quad_common.node_main turns into one line on stderr and exit code 2.
"""
import dataclasses
import typing

from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterException, ParameterUninitializedException
from rclpy.parameter import Parameter

from quad_config.fields import ConfigError

_ROS_TYPES = {
    float: ParameterType.PARAMETER_DOUBLE,
    int: ParameterType.PARAMETER_INTEGER,
    bool: ParameterType.PARAMETER_BOOL,
    str: ParameterType.PARAMETER_STRING,
    tuple[float, ...]: ParameterType.PARAMETER_DOUBLE_ARRAY,
    tuple[int, ...]: ParameterType.PARAMETER_INTEGER_ARRAY,
    tuple[str, ...]: ParameterType.PARAMETER_STRING_ARRAY,
}


class ParameterError(ValueError):
    """A node parameter has the wrong type or a value the node cannot use."""


def _declare(node, name: str, default, ros_type: int, doc: str):
    descriptor = ParameterDescriptor(name=name, type=ros_type, description=doc, read_only=True)
    if isinstance(default, tuple) and not default:
        # An empty list carries no element type: declare by type, fall back to the default.
        node.declare_parameter(name, Parameter.Type(ros_type), descriptor)
        try:
            return tuple(node.get_parameter(name).value)
        except ParameterUninitializedException:
            return default
    value = node.declare_parameter(name, list(default) if isinstance(default, tuple) else default,
                                   descriptor).value
    return tuple(value) if isinstance(value, (list, tuple)) else value


def declare_parameters(node, config_cls):
    """Declare every field of `config_cls` on `node` and return the validated configuration."""
    hints = typing.get_type_hints(config_cls)
    values = {}
    for field in dataclasses.fields(config_cls):
        if not field.init:
            continue
        if field.name not in hints or hints[field.name] not in _ROS_TYPES:
            raise TypeError(f'{config_cls.__name__}.{field.name}: no ROS parameter type')
        ros_type = _ROS_TYPES[hints[field.name]]
        try:
            values[field.name] = _declare(node, field.name, field.default, ros_type,
                                          field.metadata.get('doc', ''))
        except ParameterException as error:
            raise ParameterError(f'parameter {field.name}: {error}') from None
    try:
        return config_cls(**values)
    except ConfigError as error:
        raise ParameterError(f'parameter {error}') from None
