"""The simulator node with a world of vehicles, on a private Context: every vehicle under its
namespace, lock-step waiting for every vehicle's command, one /tf message for all, a collision
crashing both vehicles; an onboard law stepped inside the node."""
# Tolerances: a position through Odometry and PoseStamped, float64 all the way: 1e-9 m.
import json

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from quad_msgs.msg import RotorSpeeds, SimStatus
from rclpy.parameter import Parameter
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from quad_common import names
from quad_common.qos import LATCHED, STREAM, TF
from quad_model.vehicle import load_vehicle
from quad_sim.conversions import rotor_speeds_to_msg
from quad_sim.node import SimulatorNode
from tests.ros_helpers import spin_until

pytestmark = pytest.mark.ros

CRAZYFLIE = load_vehicle('crazyflie')
MEAM620 = load_vehicle('meam620')
STARTS = {'cf1': [1.0, 1.0, 1.0], 'cf2': [3.0, 1.0, 1.0], 'cf3': [1.0, 3.0, 1.5]}


def world_file(tmp_path, starts=STARTS, vehicle=None):
    vehicles = [{'name': name, 'start': start, 'goal': [start[0], start[1], 2.0]}
                for name, start in starts.items()]
    if vehicle:
        vehicles[1]['vehicle'] = vehicle
    path = tmp_path / 'swarm.json'
    path.write_text(json.dumps({'bounds': {'extents': [0, 5, 0, 5, 0, 3]}, 'vehicles': vehicles}))
    return str(path)


def make_sim(ros_context, ros_executor, path, onboard=None, **parameters):
    overrides = [Parameter('world_file', value=path), Parameter('command_timeout_s', value=0.2),
                 Parameter('status_period_s', value=0.2)]
    overrides += [Parameter(name, value=value) for name, value in parameters.items()]
    node = SimulatorNode(onboard=onboard, context=ros_context, parameter_overrides=overrides)
    ros_executor.add_node(node)
    return node


class FakeControllers:
    """One node answering every vehicle's /cfN/odom with its hover speeds, as one controller node
    serving several namespaces does; `silent` vehicles get no answer."""

    def __init__(self, ros_context, ros_executor, hover, silent=()):
        self.node = rclpy.create_node('fake_controllers', context=ros_context)
        self.odometry = {name: [] for name in hover}
        self.statuses = {name: [] for name in hover}
        self.silent = set(silent)
        self.publishers = {}
        for name, speed in hover.items():
            publisher = self.node.create_publisher(
                RotorSpeeds, names.vehicle_topic(name, names.CMD_ROTOR_SPEEDS), STREAM)
            self.publishers[name] = publisher
            self.node.create_subscription(
                Odometry, names.vehicle_topic(name, names.ODOM),
                lambda msg, name=name, speed=speed: self.on_odom(name, speed, msg), STREAM)
            self.node.create_subscription(
                SimStatus, names.vehicle_topic(name, names.SIM_STATUS),
                self.statuses[name].append, LATCHED)
        ros_executor.add_node(self.node)

    def on_odom(self, name, speed, msg):
        self.odometry[name].append(msg)
        if name not in self.silent:
            self.publishers[name].publish(rotor_speeds_to_msg([speed] * 4, msg.header.stamp))


class Listener:
    def __init__(self, ros_context, ros_executor, topics):
        self.node = rclpy.create_node('listener', context=ros_context)
        self.messages = {topic: [] for topic in topics}
        for topic, (kind, qos) in topics.items():
            self.node.create_subscription(kind, topic, self.messages[topic].append, qos)
        ros_executor.add_node(self.node)


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def periods(messages) -> list:
    """The stamps of `messages` with repeats dropped: a state the sim waited on for
    command_timeout_s of wall time is published again (a loaded machine's fake controller may
    take that long), the same period and not a step."""
    stamps = [stamp_ns(m) for m in messages]
    return [s for i, s in enumerate(stamps) if i == 0 or s != stamps[i - 1]]


def test_every_vehicle_flies_under_its_namespace_in_lock_step(ros_context, ros_executor,
                                                              tmp_path):
    hover = {'cf1': CRAZYFLIE.hover_rotor_speed, 'cf2': MEAM620.hover_rotor_speed,
             'cf3': CRAZYFLIE.hover_rotor_speed}
    listener = Listener(ros_context, ros_executor, {
        names.TF: (TFMessage, TF), '/cf3/pose': (PoseStamped, STREAM),
        '/cf2/vehicle_description': (String, LATCHED), names.SIM_STATUS: (SimStatus, LATCHED),
        '/cf1/sim/ground_truth': (Odometry, STREAM), names.ODOM: (Odometry, STREAM)})
    controllers = FakeControllers(ros_context, ros_executor, hover)
    make_sim(ros_context, ros_executor, world_file(tmp_path, vehicle='meam620'),
             vehicle='crazyflie')
    assert spin_until(ros_executor, lambda: all(
        len(periods(m)) >= 100 for m in controllers.odometry.values()), timeout_s=30)
    for name, messages in controllers.odometry.items():
        stamps = periods(messages)[:100]
        assert stamps == [2_000_000 * k for k in range(100)], name  # every period, in step
        assert messages[-1].child_frame_id == name
        position = messages[-1].pose.pose.position
        assert [position.x, position.y, position.z] == pytest.approx(STARTS[name], abs=1e-3)
    assert spin_until(ros_executor, lambda: len(listener.messages[names.TF]) >= 3, timeout_s=5)
    transforms = listener.messages[names.TF][-1].transforms
    assert [t.child_frame_id for t in transforms] == ['cf1', 'cf2', 'cf3']
    assert {t.header.frame_id for t in transforms} == {'map'}
    assert len({stamp_ns(t) for t in transforms}) == 1
    poses = listener.messages['/cf3/pose']
    assert poses and poses[-1].header.frame_id == 'map'
    assert poses[-1].pose.position.z == pytest.approx(1.5, abs=1e-3)
    # /cf3/pose at the telemetry rate (100 Hz): on its 10 ms grid.
    assert all(stamp_ns(pose) % 10_000_000 == 0 for pose in poses)
    description = listener.messages['/cf2/vehicle_description'][-1].data
    assert description == MEAM620.description
    assert listener.messages['/cf1/sim/ground_truth']
    assert listener.messages[names.ODOM] == [], 'no global /odom for a swarm'
    assert spin_until(ros_executor, lambda: any(
        s.state == SimStatus.RUNNING for s in controllers.statuses['cf2']), timeout_s=5)


def test_lock_step_waits_for_every_vehicle(ros_context, ros_executor, tmp_path):
    hover = {name: CRAZYFLIE.hover_rotor_speed for name in STARTS}
    controllers = FakeControllers(ros_context, ros_executor, hover, silent={'cf2'})
    listener = Listener(ros_context, ros_executor, {names.SIM_STATUS: (SimStatus, LATCHED)})
    make_sim(ros_context, ros_executor, world_file(tmp_path), vehicle='crazyflie')
    assert spin_until(ros_executor, lambda: len(controllers.odometry['cf2']) >= 3, timeout_s=10)
    assert {stamp_ns(m) for name in STARTS for m in controllers.odometry[name]} == {0}
    assert spin_until(ros_executor, lambda: listener.messages[names.SIM_STATUS] and 'from cf2' in
                      listener.messages[names.SIM_STATUS][-1].message, timeout_s=5)
    controllers.silent.clear()
    assert spin_until(ros_executor,
                      lambda: stamp_ns(controllers.odometry["cf1"][-1]) >= 20_000_000,
                      timeout_s=10)


def test_a_collision_crashes_both_vehicles_naming_each_other(ros_context, ros_executor,
                                                             tmp_path):
    # cf1 climbs into cf2, 0.35 m above it (outside the 0.3 m downwash radius at the start).
    starts = {'cf1': [1.0, 1.0, 1.0], 'cf2': [1.0, 1.0, 1.35]}
    hover = {'cf1': CRAZYFLIE.hover_rotor_speed * 1.3, 'cf2': CRAZYFLIE.hover_rotor_speed}
    controllers = FakeControllers(ros_context, ros_executor, hover)
    listener = Listener(ros_context, ros_executor, {names.SIM_STATUS: (SimStatus, LATCHED)})
    make_sim(ros_context, ros_executor, world_file(tmp_path, starts), vehicle='crazyflie')

    def crashed(name):
        return any(s.state == SimStatus.CRASHED for s in controllers.statuses[name])
    assert spin_until(ros_executor, lambda: crashed('cf1') and crashed('cf2'), timeout_s=20)
    first = next(s for s in controllers.statuses['cf1'] if s.state == SimStatus.CRASHED)
    second = next(s for s in controllers.statuses['cf2'] if s.state == SimStatus.CRASHED)
    assert 'collided with cf2' in first.message and 'collided with cf1' in second.message
    assert spin_until(ros_executor, lambda: any(
        s.state == SimStatus.CRASHED and 'cf1' in s.message and 'cf2' in s.message
        for s in listener.messages[names.SIM_STATUS]), timeout_s=5)


class HoverLaw:
    """An onboard law for the test: every vehicle's hover speeds; records what it was given."""

    def __init__(self):
        self.calls = []

    def attach(self, node, vehicle_names, params):
        self.names, self.hover = vehicle_names, [p.hover_rotor_speed for p in params]

    def commands(self, time_ns, rigid_bodies):
        self.calls.append((time_ns, np.array(rigid_bodies)))
        return [[speed] * 4 for speed in self.hover]


def test_an_onboard_law_runs_inside_the_step_and_odometry_goes_up_at_100_hz(
        ros_context, ros_executor, tmp_path):
    listener = Listener(ros_context, ros_executor, {
        '/cf1/odom': (Odometry, STREAM), '/cf2/pose': (PoseStamped, STREAM)})
    law = HoverLaw()
    make_sim(ros_context, ros_executor, world_file(tmp_path), onboard=law, vehicle='crazyflie')
    assert spin_until(ros_executor, lambda: len(listener.messages['/cf1/odom']) >= 20,
                      timeout_s=20)
    assert law.names == ('cf1', 'cf2', 'cf3')
    # On the 100 Hz grid of sim time (a loaded executor may drop some from this listener's
    # queue, never publish between).
    stamps = [stamp_ns(m) for m in listener.messages['/cf1/odom']]
    assert all(stamp % 10_000_000 == 0 for stamp in stamps)
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    times = [t for t, _ in law.calls[:10]]
    assert times == [2_000_000 * k for k in range(10)], 'the law runs every 500 Hz period'
    assert law.calls[0][1].shape == (3, 13)
    assert listener.messages['/cf2/pose'][-1].pose.position.x == pytest.approx(3.0, abs=1e-3)


def test_a_one_vehicle_world_on_board_flies_its_vehicle_on_the_global_topics(
        ros_context, ros_executor, tmp_path):
    path = tmp_path / 'one.json'
    path.write_text(json.dumps({'bounds': {'extents': [0, 5, 0, 5, 0, 3]},
                                'start': [1, 2, 1]}))
    listener = Listener(ros_context, ros_executor, {
        names.ODOM: (Odometry, STREAM), names.POSE: (PoseStamped, STREAM)})
    law = HoverLaw()
    sim = make_sim(ros_context, ros_executor, str(path), onboard=law)
    assert spin_until(ros_executor, lambda: len(listener.messages[names.ODOM]) >= 5
                      and listener.messages[names.POSE], timeout_s=20)
    assert law.names == (None,) and sim.swarm is not None
    last = listener.messages[names.ODOM][-1]
    assert last.child_frame_id == 'base_link'
    assert [last.pose.pose.position.x, last.pose.pose.position.y] == pytest.approx([1, 2],
                                                                                   abs=1e-3)
