"""ROS message introspection for the topic and bag tools (what rosidl_runtime_py does for ros2cli,
which the PyPI wheels lack): type lookup by name, message <-> plain data, YAML as `ros2 topic`.
"""
import importlib
import math

import yaml
from builtin_interfaces.msg import Time
from rosidl_parser.definition import AbstractNestedType, Array, BoundedSequence, NamespacedType

from quad_common.stamp_messages import nanoseconds_to_stamp


class MessageTypeError(ValueError):
    """A message type name that does not name an installed message."""


class MessageFieldError(ValueError):
    """Data that does not fit the fields of a message (unknown field, wrong type)."""


def canonical_type_name(type_name: str) -> str:
    """'pkg/msg/Type' for 'pkg/msg/Type' or 'pkg/Type'."""
    parts = type_name.strip('/').split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts) or parts[1] != 'msg':
        raise MessageTypeError(f'not a message type name: {type_name!r} '
                               '(expected e.g. geometry_msgs/msg/PoseStamped)')
    return '/'.join(parts)


def message_class(type_name: str):
    """The Python class of a message type name such as 'geometry_msgs/msg/PoseStamped'."""
    package, _, name = canonical_type_name(type_name).split('/')
    try:
        module = importlib.import_module(f'{package}.msg')
    except ImportError:
        raise MessageTypeError(f'unknown message package {package!r} in {type_name!r}') from None
    cls = getattr(module, name, None)
    if cls is None or not hasattr(cls, 'get_fields_and_field_types'):
        raise MessageTypeError(f'{package} has no message {name!r}')
    return cls


def type_name_of(msg_or_class) -> str:
    """'pkg/msg/Type' of a message instance or class."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    return f'{cls.__module__.split(".")[0]}/msg/{cls.__name__}'


def _is_message(value) -> bool:
    return hasattr(value, 'get_fields_and_field_types')


def _plain(value):
    if _is_message(value):
        return message_to_dict(value)
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, str):
        return value
    if hasattr(value, '__len__') and not isinstance(value, dict):
        return [_plain(v) for v in value]
    if hasattr(value, 'item'):  # numpy scalars
        return value.item()
    return value


def message_to_dict(msg) -> dict:
    """A message as nested dicts and lists of Python scalars, in field order."""
    return {name: _plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}


class _EchoDumper(yaml.SafeDumper):
    """Block-style YAML like `ros2 topic echo`: keys in field order, floats as ROS prints them."""


def _represent_float(dumper, value):
    if math.isnan(value):
        text = '.nan'
    elif math.isinf(value):
        text = '.inf' if value > 0 else '-.inf'
    else:
        text = repr(value)
    return dumper.represent_scalar('tag:yaml.org,2002:float', text)


_EchoDumper.add_representer(float, _represent_float)


def message_to_yaml(msg) -> str:
    """A message as YAML in the layout of `ros2 topic echo` (without the '---' separator)."""
    return yaml.dump(message_to_dict(msg), Dumper=_EchoDumper, default_flow_style=False,
                     sort_keys=False, width=float('inf'), allow_unicode=True)


def _nested_class(slot_type):
    return message_class('/'.join(slot_type.namespaces + [slot_type.name]))


def _converted(path: str, slot_type, value, now_ns: int):
    """`value` (YAML data) as what the message field of `slot_type` accepts."""
    if isinstance(slot_type, NamespacedType):
        cls = _nested_class(slot_type)
        if cls is Time and value == 'now':
            return nanoseconds_to_stamp(now_ns)
        if type_name_of(cls) == 'std_msgs/msg/Header' and value == 'auto':
            value = {'stamp': 'now'}
        if not isinstance(value, dict):
            raise MessageFieldError(f'{path} must be a mapping of {type_name_of(cls)} fields, '
                                    f'got {value!r}')
        return fill_message(cls(), value, now_ns, path)
    if isinstance(slot_type, AbstractNestedType):
        if not isinstance(value, (list, tuple)):
            raise MessageFieldError(f'{path} must be a list, got {value!r}')
        if isinstance(slot_type, Array) and len(value) != slot_type.size:
            raise MessageFieldError(
                f'{path} must have exactly {slot_type.size} elements, got {len(value)}')
        if isinstance(slot_type, BoundedSequence) and len(value) > slot_type.maximum_size:
            raise MessageFieldError(
                f'{path} takes at most {slot_type.maximum_size} elements, got {len(value)}')
        return [_converted(f'{path}[{i}]', slot_type.value_type, v, now_ns)
                for i, v in enumerate(value)]
    return _checked_scalar(path, slot_type, value)


_INTEGER_RANGES = {
    'int8': (-2 ** 7, 2 ** 7 - 1), 'uint8': (0, 2 ** 8 - 1), 'octet': (0, 2 ** 8 - 1),
    'char': (0, 2 ** 8 - 1), 'int16': (-2 ** 15, 2 ** 15 - 1), 'uint16': (0, 2 ** 16 - 1),
    'int32': (-2 ** 31, 2 ** 31 - 1), 'uint32': (0, 2 ** 32 - 1),
    'int64': (-2 ** 63, 2 ** 63 - 1), 'uint64': (0, 2 ** 64 - 1),
}


def _checked_scalar(path: str, slot_type, value):
    """`value` checked against a basic field type (rclpy only checks with
    ROS_PYTHON_CHECK_FIELDS set, and then with an assertion that names no field)."""
    typename = getattr(slot_type, 'typename', None)
    if typename is None:  # a string type
        if not isinstance(value, str):
            raise MessageFieldError(f'{path} must be a string, got {value!r}')
        return value
    if typename in ('float', 'double', 'long double'):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise MessageFieldError(f'{path} must be a number, got {value!r}')
        return float(value)
    if typename == 'boolean':
        if not isinstance(value, bool):
            raise MessageFieldError(f'{path} must be true or false, got {value!r}')
        return value
    low, high = _INTEGER_RANGES.get(typename, (None, None))
    if low is not None:
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise MessageFieldError(f'{path} must be an integer in [{low}, {high}] '
                                    f'({typename}), got {value!r}')
    return value


def fill_message(msg, data: dict, now_ns: int = 0, path: str = ''):
    """Set the fields of `msg` from YAML data, as `ros2 topic pub` does; returns `msg`.

    Fields not mentioned keep their defaults. 'now' for a builtin_interfaces/Time and 'auto' for a
    std_msgs/Header stamp the message with `now_ns`. Errors name the field.
    """
    fields = list(msg.get_fields_and_field_types())
    if not isinstance(data, dict):
        raise MessageFieldError(f'{path or type_name_of(msg)}: expected a mapping of fields, '
                                f'got {data!r}')
    for name, value in data.items():
        field_path = f'{path}.{name}' if path else str(name)
        if name not in fields:
            raise MessageFieldError(f'{type_name_of(msg)} has no field {name!r} ({field_path}); '
                                    f'fields: {", ".join(fields)}')
        slot_type = msg.SLOT_TYPES[fields.index(name)]
        converted = _converted(field_path, slot_type, value, now_ns)
        try:
            setattr(msg, name, converted)
        except (AssertionError, TypeError, ValueError) as error:
            detail = str(error).splitlines()[0] if str(error) else 'wrong type or range'
            raise MessageFieldError(f'{field_path}: cannot set {value!r}: {detail}') from None
    return msg


def message_from_yaml(type_name: str, text: str, now_ns: int = 0):
    """A message of `type_name` from the YAML text of `ros2 topic pub` ('' or '{}': defaults)."""
    try:
        data = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as error:
        raise MessageFieldError(f'message values are not valid YAML: {error}') from None
    return fill_message(message_class(type_name)(), data or {}, now_ns)
