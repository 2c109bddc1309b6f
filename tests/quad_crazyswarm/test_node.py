"""The crazyflie_server node: what crazyflie_py discovers (services, parameters), commands
carried out on the addressed vehicles, bad commands and messages refused with the reason while
the node keeps serving."""
import numpy as np
import pytest

from quad_config.paths import config_file
from quad_crazyswarm.config import load_swarm

pytestmark = pytest.mark.ros

SERVICES = ('emergency', 'takeoff', 'land', 'go_to', 'upload_trajectory', 'start_trajectory',
            'notify_setpoints_stop', 'arm')


@pytest.fixture
def server(ros_context, ros_executor):
    from quad_crazyswarm.node import CrazyflieServerNode
    node = CrazyflieServerNode(load_swarm(config_file('crazyflies.yaml')), context=ros_context)
    ros_executor.add_node(node)
    return node


def duration(seconds):
    from builtin_interfaces.msg import Duration
    return Duration(sec=int(seconds), nanosec=int(round((seconds % 1) * 1e9)))


def test_it_serves_what_crazyflie_py_looks_for(server, ros_executor):
    from tests.ros_helpers import spin_until
    expected = {f'/{prefix}/{service}' for prefix in ('cf231', 'cf5', 'all')
                for service in SERVICES}

    def served():
        return expected <= {name for name, _ in server.get_service_names_and_types()}
    assert spin_until(ros_executor, served, 10.0)
    names = set(server._parameters)
    assert {'robots.cf231.uri', 'robots.cf231.initial_position', 'all.params.usd.logging',
            'cf5.params.usd.logging', 'cf231.params.stabilizer.controller'} <= names
    assert 'robots.cf6.uri' in names  # disabled robots are parameters too, as in Crazyswarm2


def test_a_broadcast_addresses_every_vehicle_and_a_unicast_one(server):
    from crazyflie_interfaces.srv import GoTo, Takeoff
    server._call(server._takeoff, ['cf231', 'cf5'], 'takeoff',
                 Takeoff.Request(height=0.5, duration=duration(1.0)), Takeoff.Response())
    server.swarm.advance_to(2.0)
    request = GoTo.Request(relative=True, yaw=0.0, duration=duration(1.0))
    request.goal.x = 0.3
    server._call(server._go_to, ['cf5'], 'go_to', request, GoTo.Response())
    server.swarm.advance_to(3.5)
    positions = {name: np.array(v.simulator.rigid_body[0:3])
                 for name, v in server.swarm.vehicles.items()}
    np.testing.assert_allclose(positions['cf231'], (0.0, 0.0, 0.5), atol=0.01)
    np.testing.assert_allclose(positions['cf5'], (0.3, -0.5, 0.5), atol=0.01)


def test_refused_commands_are_logged_and_the_server_keeps_serving(server):
    from crazyflie_interfaces.msg import FullState, TrajectoryPolynomialPiece
    from crazyflie_interfaces.srv import StartTrajectory, Takeoff, UploadTrajectory
    piece = TrajectoryPolynomialPiece(poly_x=[0.0] * 8, poly_y=[0.0] * 8, poly_z=[0.0] * 8,
                                      poly_yaw=[0.0] * 8, duration=duration(0.5))
    server._call(server._upload, ['cf231'], 'upload_trajectory',
                 UploadTrajectory.Request(trajectory_id=1, pieces=[piece] * 32),
                 UploadTrajectory.Response())
    server._call(server._start_trajectory, ['cf231'], 'start_trajectory',
                 StartTrajectory.Request(trajectory_id=1, timescale=1.0),
                 StartTrajectory.Response())
    from quad_crazyswarm.conversions import full_state_point
    no_orientation = FullState()
    no_orientation.pose.orientation.w = 0.0  # a zero quaternion
    server._stream(full_state_point, ['cf231'], 'cmd_full_state', no_orientation)
    refused = [text for _, text in server.refused]
    assert 'upload refused: 32 pieces' in refused[0]
    assert 'trajectory 1 is not defined' in refused[1]
    assert 'not a unit quaternion' in refused[2]
    server._call(server._takeoff, ['cf231'], 'takeoff',
                 Takeoff.Request(height=0.5, duration=duration(1.0)), Takeoff.Response())
    server.swarm.advance_to(1.5)
    height = server.swarm.vehicles['cf231'].simulator.rigid_body[2]
    assert height == pytest.approx(0.5, abs=0.01)


def test_firmware_parameters_can_be_set_and_the_file_s_cannot(server):
    from rclpy.parameter import Parameter
    done = server.set_parameters([Parameter('all.params.usd.logging', value=1)])
    assert done[0].successful
    done = server.set_parameters([Parameter('robots.cf231.uri', value='radio://x')])
    assert not done[0].successful and 'crazyflies.yaml' in done[0].reason


def test_the_group_mask_parameter_is_the_commanders(server):
    """crazyflie_py's setGroupMask sets <name>.params.hlCommander.groupmask; a broadcast with
    another group then leaves the vehicle on the ground (group_mask.py)."""
    from crazyflie_interfaces.srv import Takeoff
    from rclpy.parameter import Parameter
    assert server.set_parameters([Parameter('cf5.params.hlCommander.groupmask', value=9)])[0] \
        .successful
    assert not server.set_parameters(
        [Parameter('cf5.params.hlCommander.groupmask', value=256)])[0].successful
    server._call(server._takeoff, ['cf231', 'cf5'], 'takeoff',
                 Takeoff.Request(group_mask=2, height=0.5, duration=duration(1.0)),
                 Takeoff.Response())
    server.swarm.advance_to(2.0)
    heights = {name: v.simulator.rigid_body[2] for name, v in server.swarm.vehicles.items()}
    # cf231 is in no group (mask 0) and cf5 in groups 1 and 4: neither shares group 2
    assert heights == {'cf231': 0.0, 'cf5': 0.0}
