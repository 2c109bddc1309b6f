"""The message definitions and type hashes a rosbag2 bag stores for each topic.

rosbags' built-in Jazzy typestore knows the standard interfaces. Any other interface package (a
project's own messages) is read from its installed interface files
(<prefix>/share/<package>/msg/*.msg) the first time one of its types is asked for, with the
packages its types refer to. The RIHS01 type hashes computed from them equal the ones rosidl
generated (a test checks against the installed .json type descriptions), so rosbag2 and Foxglove
accept the bags.
"""
import functools
import os
import pathlib
import sys
import threading

from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

# The recorder, the bridge and the player may ask from several threads of one process.
_REGISTERING = threading.Lock()


def interface_prefixes() -> list:
    """Install prefixes to search for interface files: AMENT_PREFIX_PATH, then this venv."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    return prefixes + [sys.prefix]


def interface_file(package: str, name: str, suffix: str = '.msg') -> pathlib.Path:
    """The installed interface file <prefix>/share/<package>/msg/<name><suffix>."""
    for prefix in interface_prefixes():
        path = pathlib.Path(prefix) / 'share' / package / 'msg' / f'{name}{suffix}'
        if path.exists():
            return path
    raise FileNotFoundError(f'no interface file {package}/msg/{name}{suffix} under '
                            f'{", ".join(interface_prefixes())}')


@functools.lru_cache(maxsize=1)
def typestore():
    """The rosbags typestore: the Jazzy interfaces, and each package read so far."""
    return get_typestore(Stores.ROS2_JAZZY)


def _referenced_type(field_type):
    """The 'pkg/msg/Type' a rosbags field type (Nodetype, spec) refers to, else None: a nested
    message is (NAME, name); an array or sequence is (ARRAY or SEQUENCE, (element type, size))."""
    nodetype, spec = field_type
    if nodetype == Nodetype.NAME:
        return spec
    if nodetype in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        return _referenced_type(spec[0])
    return None


def _referenced_types(type_name: str) -> set:
    """The message types the fields of a registered `type_name` refer to."""
    _, fields = typestore().fielddefs[type_name]
    return {name for _, field_type in fields
            if (name := _referenced_type(field_type)) is not None}


def _register_package(package: str) -> None:
    """Read every message of an installed interface package into the typestore."""
    for prefix in interface_prefixes():
        directory = pathlib.Path(prefix) / 'share' / package / 'msg'
        if directory.is_dir():
            types = {}
            for path in sorted(directory.glob('*.msg')):
                types.update(get_types_from_msg(path.read_text(), f'{package}/msg/{path.stem}'))
            typestore().register(types)
            return


def known(type_name: str) -> str:
    """`type_name` once it and every type it refers to are in the typestore; KeyError naming the
    first type that no installed interface package holds."""
    store = typestore()
    pending, seen = [type_name], set()
    with _REGISTERING:
        while pending:
            name = pending.pop()
            if name in seen:
                continue
            seen.add(name)
            if name not in store.fielddefs:
                _register_package(name.split('/')[0])
            if name not in store.fielddefs:
                raise KeyError(f'no installed interface file for {name} under '
                               f'{", ".join(interface_prefixes())}')
            pending.extend(_referenced_types(name) - seen)
    return type_name


def message_definition(type_name: str) -> str:
    """The ros2msg definition text (with dependencies) that rosbag2 stores for `type_name`."""
    definition, _ = typestore().generate_msgdef(known(type_name), ros_version=2)
    return definition


def type_hash(type_name: str) -> str:
    """The RIHS01 type hash of `type_name`."""
    return typestore().hash_rihs01(known(type_name))
