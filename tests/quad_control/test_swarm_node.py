"""One controller node serving several namespaces, on a private Context: with the swarm's
simulator node in lock-step, every vehicle is commanded on its own topics and hovers."""
# Tolerances: model: a hover under the geometric law from rest holds the start to well under a
# millimetre over 1 s (tests/integration's closed loop); 1 cm leaves room for any CPU.
import json

import pytest
import rclpy
from nav_msgs.msg import Odometry
from quad_msgs.msg import ControlStatus, RotorSpeeds
from rclpy.parameter import Parameter

from quad_common import names
from quad_common.qos import LATCHED, STREAM
from quad_config.fields import ConfigError
from quad_control.config import ControllerNodeConfig
from quad_control.node import ControllerNode
from quad_sim.node import SimulatorNode
from tests.ros_helpers import spin_until

pytestmark = pytest.mark.ros

STARTS = {'cf1': [1.0, 1.0, 1.0], 'cf2': [3.0, 1.0, 1.0], 'cf3': [1.0, 3.0, 1.5]}


def swarm_world(tmp_path):
    path = tmp_path / 'swarm.json'
    vehicles = [{'name': n, 'start': s, 'goal': s} for n, s in STARTS.items()]
    vehicles[2]['vehicle'] = 'crazyflie'
    path.write_text(json.dumps({'bounds': {'extents': [0, 5, 0, 5, 0, 3]},
                                'vehicles': vehicles}))
    return str(path)


def test_one_node_controls_every_namespace_in_lock_step(ros_context, ros_executor, tmp_path):
    listener = rclpy.create_node('listener', context=ros_context)
    odometry = {name: [] for name in STARTS}
    commands, statuses = [], []
    for name in STARTS:
        listener.create_subscription(Odometry, f'/{name}/odom', odometry[name].append, STREAM)
    listener.create_subscription(RotorSpeeds, '/cf2/cmd_rotor_speeds', commands.append, STREAM)
    listener.create_subscription(ControlStatus, '/cf3/control/status', statuses.append, LATCHED)
    ros_executor.add_node(listener)
    controller = ControllerNode(context=ros_context, parameter_overrides=[
        Parameter('vehicles', value=list(STARTS)),
        Parameter('vehicle_presets', value=['meam620', 'meam620', 'crazyflie'])])
    sim = SimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('world_file', value=swarm_world(tmp_path))])
    ros_executor.add_node(controller)
    ros_executor.add_node(sim)
    assert len(controller.vehicles) == 3
    assert spin_until(ros_executor, lambda: all(len(m) >= 500 for m in odometry.values()),
                      timeout_s=60)
    for name, messages in odometry.items():
        position = messages[-1].pose.pose.position
        assert [position.x, position.y, position.z] == pytest.approx(STARTS[name], abs=0.01)
    assert commands[-1].header.frame_id == 'cf2'
    assert all(vehicle.commands >= 499 for vehicle in controller.vehicles)
    assert statuses and statuses[-1].state == ControlStatus.HOVERING
    assert controller.vehicles[2].controller.params.name == 'crazyflie'
    assert not sim.swarm.loop.crashed()
    # No global topics for a swarm.
    assert controller.count_subscribers(names.CMD_ROTOR_SPEEDS) == 0
    assert controller.count_publishers(names.CMD_ROTOR_SPEEDS) == 0


@pytest.mark.parametrize('values, words', [
    ({'vehicles': ('cf1', 'cf1')}, 'distinct'),
    ({'vehicles': ('cf/1',)}, 'distinct'),
    ({'vehicles': ('cf1', 'cf2'), 'vehicle_presets': ('meam620',)}, 'one per vehicle'),
])
def test_bad_namespaces_are_refused(values, words):
    with pytest.raises(ConfigError, match=words):
        ControllerNodeConfig(**values)


def test_served_vehicles():
    assert ControllerNodeConfig().served_vehicles() == [(None, 'meam620')]
    assert ControllerNodeConfig(vehicles=('cf1', 'cf2')).served_vehicles() == [
        ('cf1', 'meam620'), ('cf2', 'meam620')]
