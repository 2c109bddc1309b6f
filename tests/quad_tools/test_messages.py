"""Message introspection of the topic and bag tools: type names, YAML in and out like ros2cli."""
import pytest
import yaml

from quad_tools.messages import (MessageFieldError, MessageTypeError, canonical_type_name,
                                 message_class, message_from_yaml, message_to_dict,
                                 message_to_yaml, type_name_of)
from tests.foundation.msg_samples import MESSAGE_TYPES, sample

GOAL_YAML = '{header: {frame_id: map}, pose: {position: {x: 4.0, y: 4.0, z: 2.0}}}'


def test_type_names_in_both_spellings():
    assert canonical_type_name('geometry_msgs/PoseStamped') == 'geometry_msgs/msg/PoseStamped'
    cls = message_class('geometry_msgs/msg/PoseStamped')
    assert type_name_of(cls) == 'geometry_msgs/msg/PoseStamped'
    assert type_name_of(message_class('quad_msgs/RotorSpeeds')()) == 'quad_msgs/msg/RotorSpeeds'


@pytest.mark.parametrize('name, words', [
    ('nonexistent_pkg/msg/Thing', ['nonexistent_pkg']),
    ('geometry_msgs/msg/Nothing', ['Nothing']),
    ('PoseStamped', ['not a message type name']),
    ('geometry_msgs/srv/Foo', ['not a message type name']),
])
def test_unknown_types_are_named(name, words):
    with pytest.raises(MessageTypeError) as error:
        message_class(name)
    for word in words:
        assert word in str(error.value)


def test_goal_yaml_of_the_readme():
    msg = message_from_yaml('geometry_msgs/msg/PoseStamped', GOAL_YAML)
    assert msg.header.frame_id == 'map'
    assert (msg.pose.position.x, msg.pose.position.y, msg.pose.position.z) == (4.0, 4.0, 2.0)
    assert msg.pose.orientation.w == 1.0, 'unset fields keep their defaults'


def test_integers_are_accepted_for_floats_and_now_stamps():
    msg = message_from_yaml('geometry_msgs/msg/PoseStamped',
                            '{header: {stamp: now}, pose: {position: {x: 4}}}', 3_500_000_000)
    assert msg.pose.position.x == 4.0
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (3, 500_000_000)
    auto = message_from_yaml('quad_msgs/msg/RotorSpeeds', '{header: auto}', 7)
    assert auto.header.stamp.nanosec == 7


@pytest.mark.parametrize('type_name, text, words', [
    ('geometry_msgs/msg/PoseStamped', '{pose: {positon: {x: 1.0}}}', ['pose.positon', 'position']),
    ('geometry_msgs/msg/PoseStamped', '{pose: {position: {x: abc}}}', ['position.x', 'number']),
    ('geometry_msgs/msg/PoseStamped', '{header: 3}', ['header', 'mapping']),
    ('geometry_msgs/msg/PoseStamped', '[1, 2]', ['mapping']),
    ('geometry_msgs/msg/PoseStamped', '{a: [}', ['not valid YAML']),
    ('quad_msgs/msg/RotorSpeeds', '{rotor_speeds: [1.0, 2.0]}', ['rotor_speeds', '4']),
    ('quad_msgs/msg/PlannerStatus', '{state: 256}', ['state', 'uint8']),
    ('quad_msgs/msg/PlannerStatus', '{message: 5}', ['message', 'string']),
    ('quad_msgs/msg/SimStatus', '{on_ground: 1}', ['on_ground', 'true or false']),
    ('nav_msgs/msg/Path', '{poses: [{pose: {position: {x: q}}}]}', ['poses[0].pose.position.x']),
])
def test_bad_values_name_the_field(type_name, text, words):
    with pytest.raises(MessageFieldError) as error:
        message_from_yaml(type_name, text)
    for word in words:
        assert word in str(error.value)


@pytest.mark.parametrize('type_name', MESSAGE_TYPES)
def test_yaml_round_trip_of_every_project_message(type_name):
    msg = sample(type_name)
    text = message_to_yaml(msg)
    back = message_from_yaml(f'quad_msgs/msg/{type_name}', text)
    assert message_to_dict(back) == message_to_dict(msg)


def test_echo_layout_is_block_yaml_in_field_order():
    text = message_to_yaml(message_from_yaml('geometry_msgs/msg/PoseStamped', GOAL_YAML))
    assert text.splitlines()[:3] == ['header:', '  stamp:', '    sec: 0']
    assert '    x: 4.0' in text.splitlines()
    assert yaml.safe_load(text)['pose']['position'] == {'x': 4.0, 'y': 4.0, 'z': 2.0}
