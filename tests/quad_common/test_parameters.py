"""Nodes declare one typed, documented, read-only parameter per field and reject bad ones."""
import dataclasses

import pytest
import rclpy
from rcl_interfaces.msg import ParameterType

from quad_common.parameters import ParameterError, declare_parameters
from quad_config.fields import documented, require_positive


@dataclasses.dataclass(frozen=True)
class NodeConfig:
    rate_hz: float = documented(500.0, '[Hz] control rate')
    steps: int = documented(3, 'count')
    mode: str = documented('lock_step', 'mode')
    verbose: bool = documented(False, 'switch')
    start: tuple[float, ...] = documented((0.0, 0.0, 1.0), '[m] start')
    names: tuple[str, ...] = documented((), 'optional names')

    def __post_init__(self):
        require_positive(self, 'rate_hz')


def make_node(context, *overrides):
    args = ['--ros-args'] + [a for o in overrides for a in ('-p', o)]
    return rclpy.create_node('param_test', context=context, cli_args=args)


@pytest.mark.ros
def test_defaults_types_and_descriptions(ros_context):
    node = make_node(ros_context)
    try:
        config = declare_parameters(node, NodeConfig)
        assert config == NodeConfig()
        descriptor = node.describe_parameter('rate_hz')
        assert descriptor.type == ParameterType.PARAMETER_DOUBLE
        assert descriptor.description == '[Hz] control rate' and descriptor.read_only
        assert node.describe_parameter('names').type == ParameterType.PARAMETER_STRING_ARRAY
    finally:
        node.destroy_node()


@pytest.mark.ros
def test_overrides_are_applied(ros_context):
    node = make_node(ros_context, 'rate_hz:=250.0', 'start:=[1.0,2.0,3.0]', 'names:=[a,b]')
    try:
        config = declare_parameters(node, NodeConfig)
        assert (config.rate_hz, config.start, config.names) == (250.0, (1.0, 2.0, 3.0), ('a', 'b'))
    finally:
        node.destroy_node()


@pytest.mark.ros
@pytest.mark.parametrize('override, words', [
    ('rate_hz:=fast', ['rate_hz']),
    ('rate_hz:=-5.0', ['rate_hz', '> 0']),
    ('steps:=2.5', ['steps']),
])
def test_bad_values_name_the_parameter(ros_context, override, words):
    node = make_node(ros_context, override)
    try:
        with pytest.raises(ParameterError) as error:
            declare_parameters(node, NodeConfig)
        for word in words:
            assert word in str(error.value)
    finally:
        node.destroy_node()
