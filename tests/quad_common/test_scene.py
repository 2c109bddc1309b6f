"""What viewers draw of the vehicle: decimation, the static frames and the vehicle marker follow
the vehicle's real geometry and layout, /tf and /flown_path follow the states they are given."""
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from visualization_msgs.msg import Marker

from quad_common import names
from quad_common.decimation import Decimator
from quad_common.scene import (ReferenceMarkerPublisher, VehicleScene, static_transforms,
                               vehicle_markers)
from quad_common.stamps import stamp_to_nanoseconds
from quad_model.vehicle import load_vehicle

PRESETS = ('meam620', 'crazyflie')
CONTROL_PERIOD_NS = 2_000_000


@given(st.floats(1.0, 1000.0), st.integers(1, 20))
def test_decimation_keeps_the_first_sample_of_each_period(rate_hz, step_ms):
    decimator = Decimator(rate_hz)
    stamps = np.arange(0, 2_000_000_000, step_ms * 1_000_000)
    kept = [s for s in stamps if decimator.due(int(s))]
    periods = [s // decimator.period_ns for s in stamps]
    assert [s // decimator.period_ns for s in kept] == sorted(set(periods))
    assert kept[0] == 0


def test_decimation_of_streams_that_share_stamps_keeps_the_same_stamps():
    odom, reference = Decimator(50.0), Decimator(50.0)
    stamps = range(0, 1_000_000_000, CONTROL_PERIOD_NS)
    assert [s for s in stamps if odom.due(s)] == [s for s in stamps if reference.due(s)] == \
        list(range(0, 1_000_000_000, 20_000_000))


def test_decimation_restarts_when_time_goes_back_and_rate_zero_keeps_nothing():
    decimator = Decimator(10.0)
    assert decimator.due(5_000_000_000) and not decimator.due(5_050_000_000)
    assert decimator.due(0)
    assert not any(Decimator(0.0).due(s) for s in range(0, 10 ** 9, 10 ** 7))
    with pytest.raises(ValueError, match='>= 0 Hz'):
        Decimator(-1.0)


@pytest.mark.parametrize('preset', PRESETS)
def test_static_frames_are_the_rotor_hubs_of_the_layout(preset):
    params = load_vehicle(preset)
    transforms = static_transforms(params).transforms
    first = transforms[0]
    assert (first.header.frame_id, first.child_frame_id) == (names.MAP_FRAME, names.ODOM_FRAME)
    assert first.transform.rotation.w == 1.0 and first.transform.translation.x == 0.0
    rotors = transforms[1:]
    assert [t.child_frame_id for t in rotors] == ['rotor_1', 'rotor_2', 'rotor_3', 'rotor_4']
    assert {t.header.frame_id for t in rotors} == {names.BASE_FRAME}
    hubs = [[t.transform.translation.x, t.transform.translation.y, t.transform.translation.z]
            for t in rotors]
    np.testing.assert_array_equal(hubs, params.rotor_positions)


@pytest.mark.parametrize('preset', PRESETS)
def test_the_vehicle_marker_has_the_real_geometry_and_spin_directions(preset):
    params = load_vehicle(preset)
    markers = vehicle_markers(params).markers
    assert len({m.id for m in markers}) == len(markers)
    assert all(m.header.frame_id == names.BASE_FRAME and m.frame_locked for m in markers)
    discs = [m for m in markers if m.type == Marker.CYLINDER]
    centres = [[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in discs]
    np.testing.assert_array_equal(centres, params.rotor_positions)
    # Neighbouring discs do not overlap: the arm length sets the drawing's size.
    spacing = np.linalg.norm(params.rotor_positions[0] - params.rotor_positions[1])
    assert all(m.scale.x < spacing for m in discs)
    colours = [(m.color.r, m.color.g, m.color.b) for m in discs]
    clockwise = params.rotor_directions > 0
    assert len({c for c, cw in zip(colours, clockwise) if cw}) == 1
    assert colours[0] != colours[1]
    arms = next(m for m in markers if m.type == Marker.LINE_LIST)
    ends = [[p.x, p.y, p.z] for p in arms.points[1::2]]
    np.testing.assert_array_equal(ends, params.rotor_positions)
    labels = [m.text for m in markers if m.type == Marker.TEXT_VIEW_FACING]
    assert labels == ['1', '2', '3', '4']
    heading = next(m for m in markers if m.type == Marker.ARROW)
    assert heading.scale.x == params.arm_length


class FakePublisher:
    def __init__(self, topic):
        self.topic, self.sent = topic, []

    def publish(self, msg):
        self.sent.append(_copy(msg))


def _copy(msg):
    from rclpy.serialization import deserialize_message, serialize_message
    return deserialize_message(serialize_message(msg), type(msg))


class FakeNode:
    """What the scene needs of a node: publishers, recorded by topic."""

    def __init__(self):
        self.publishers = {}

    def create_publisher(self, msg_type, topic, qos):
        self.publishers[topic] = FakePublisher(topic)
        return self.publishers[topic]


def states(count):
    """(stamp [ns], 13 floats) of a vehicle flying along x at 1 m/s with a yaw."""
    for step in range(count):
        stamp = step * CONTROL_PERIOD_NS
        x = stamp * 1e-9
        yield stamp, [x, 0.5, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, np.sin(x / 2), np.cos(x / 2),
                      0.0, 0.0, 0.0]


def test_the_scene_broadcasts_decimated_tf_with_the_state_stamps_and_a_bounded_track():
    node = FakeNode()
    scene = VehicleScene(node, load_vehicle('meam620'), tf_rate_hz=100.0, path_rate_hz=10.0,
                         path_publish_rate_hz=2.0, path_duration_s=1.0)
    given_states = dict(states(1500))  # 3 s of 500 Hz states
    for stamp, state in given_states.items():
        scene.update(stamp, state)
    tf = node.publishers[names.TF].sent
    assert len(tf) == 300
    for msg in tf:
        (transform,) = msg.transforms
        assert (transform.header.frame_id, transform.child_frame_id) == ('map', 'base_link')
        state = given_states[stamp_to_nanoseconds(transform.header.stamp)]
        t, q = transform.transform.translation, transform.transform.rotation
        assert [t.x, t.y, t.z, q.x, q.y, q.z, q.w] == state[0:3] + state[6:10]
    paths = node.publishers[names.FLOWN_PATH].sent
    assert [stamp_to_nanoseconds(p.header.stamp) for p in paths] == \
        list(range(0, 3_000_000_000, 500_000_000))  # 2 Hz over 3 s
    last = paths[-1].poses
    assert len(last) == 10, 'the newest 1 s at 10 Hz, up to the 2.5 s publication'
    stamps = [stamp_to_nanoseconds(p.header.stamp) for p in last]
    assert stamps == list(range(1_600_000_000, 2_600_000_000, 100_000_000))
    assert [p.pose.position.x for p in last] == [s * 1e-9 for s in stamps]
    assert len(node.publishers[names.TF_STATIC].sent) == 1
    assert len(node.publishers[names.VEHICLE_MARKER].sent) == 1


def test_the_reference_marker_is_decimated_and_can_be_off():
    node = FakeNode()
    publisher = ReferenceMarkerPublisher(node, load_vehicle('meam620'), 50.0)
    for stamp, state in states(500):
        publisher.update(stamp, state[0:3])
    sent = node.publishers[names.REFERENCE_MARKER].sent
    assert len(sent) == 50
    assert sent[-1].pose.position.x == pytest.approx(0.98)
    silent = FakeNode()
    off = ReferenceMarkerPublisher(silent, load_vehicle('meam620'), 0.0)
    off.update(0, (0.0, 0.0, 0.0))
    assert names.REFERENCE_MARKER not in silent.publishers
