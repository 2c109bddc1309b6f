"""Control on board: the batch law steps every vehicle as its own SE3Controller would, and the
onboard node flies a swarm's vehicles along the trajectories sent on /cfN/trajectory."""
# Tolerances: the batch law and SE3Controller's per-step call run the same compiled _law of
# quad_control.kernels on the same inputs; tests/quad_control/test_kernels.py holds the compiled
# law to the Python one at 1e-12 relative (rounding of the law's ~600 operations at the rotor
# speeds' working scale), the bound taken here. The flight: model: the geometric law tracks a
# gentle 2 m leg to well under a centimetre (tests/integration); 5 cm leaves room for any CPU.
import json

import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry
from quad_msgs.msg import ControlStatus, PolynomialTrajectory
from rclpy.parameter import Parameter

from quad_common import names
from quad_common.qos import LATCHED, STREAM
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.trajectories import trajectory_to_msg
from quad_control.config import ControllerGains
from quad_control.controller import SE3Controller
from quad_model.flat_outputs import FlatOutputs
from quad_model.vehicle import load_vehicle
from quad_onboard.laws import OnboardLaws
from quad_onboard.node import OnboardSimulatorNode
from tests.quad_control.references import min_snap_through
from tests.ros_helpers import spin_until

CRAZYFLIE = load_vehicle('crazyflie')
MEAM620 = load_vehicle('meam620')


def test_the_batch_law_steps_every_vehicle_as_its_own_controller():
    params = [MEAM620, CRAZYFLIE, MEAM620]
    gains = ControllerGains()
    laws = OnboardLaws(params, gains)
    lone = [SE3Controller(p, gains) for p in params]
    rng = np.random.default_rng(3)
    starts = rng.uniform(-1, 1, (3, 3))
    for step in range(50):
        bodies = np.zeros((3, 13))
        bodies[:, 0:3] = starts + rng.normal(0, 0.05, (3, 3))
        bodies[:, 3:6] = rng.normal(0, 0.3, (3, 3))
        quaternions = rng.normal(0, 0.05, (3, 4)) + [0, 0, 0, 1]
        bodies[:, 6:10] = quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True)
        bodies[:, 10:13] = rng.normal(0, 0.5, (3, 3))
        time_ns = 2_000_000 * step
        speeds = laws.commands(time_ns, bodies).copy()
        for index, controller in enumerate(lone):
            body = bodies[index].tolist()
            # Before any trajectory each law hovers at the first position it saw.
            hover = laws.schedules[index].hover_reference
            reference = FlatOutputs.hover(hover.position, hover.yaw)
            expected = controller.compute_motion(body[0:3], body[3:6], body[6:10], body[10:13],
                                                 reference, time_ns * 1e-9)
            assert speeds[index] == pytest.approx(expected.rotor_speeds, rel=1e-12)
    assert laws.commands_computed == 50


def test_tracking_on_board_follows_the_reference_of_the_schedule():
    params = [CRAZYFLIE, MEAM620]
    laws = OnboardLaws(params)
    lone = [SE3Controller(p) for p in params]
    legs = [min_snap_through(np.array([[0.0, 0, 1], [2.0, 0, 1], [2.0, 1, 1.5]]), [1.5, 1.0]),
            min_snap_through(np.array([[0.0, 1, 1], [0.0, 3, 1]]), [2.0])]
    for index, leg in enumerate(legs):
        laws.submit(index, leg, 100_000_000, 0)
    scheduled = [laws.schedules[i].trajectories.in_force(0.2) for i in range(2)]
    bodies = np.zeros((2, 13))
    bodies[:, 9] = 1.0
    bodies[:, 0:3] = [[0.0, 0, 1], [0.0, 1, 1]]
    for step in range(0, 1500, 7):  # before, during (both segments) and after the legs
        time_ns = 2_000_000 * step
        speeds = laws.commands(time_ns, bodies).copy()
        for index, controller in enumerate(lone):
            entry = scheduled[index]
            t = time_ns * 1e-9
            if t < entry.start_time:
                hover = laws.schedules[index].hover_reference
                reference = FlatOutputs.hover(hover.position, hover.yaw)
            else:
                reference = entry.evaluator.at(t - entry.start_time)
            body = bodies[index].tolist()
            expected = controller.compute_motion(body[0:3], body[3:6], body[6:10], body[10:13],
                                                 reference, t)
            assert speeds[index] == pytest.approx(expected.rotor_speeds, rel=1e-12), (step, index)
    assert [mode.name for mode in laws.modes] == ['HOLDING', 'HOLDING']


def test_a_trajectory_late_to_a_vehicle_at_rest_starts_on_arrival_and_not_while_tracking():
    laws = OnboardLaws([CRAZYFLIE])
    leg = min_snap_through(np.array([[0.0, 0, 1], [2.0, 0, 1]]), [2.0])
    bodies = np.zeros((1, 13))
    bodies[:, 9], bodies[:, 2] = 1.0, 1.0
    laws.commands(0, bodies)  # hovering
    # Switch time 0.1 s, arriving at 0.5 s: from its beginning then, not 0.4 s into it.
    assert laws.submit(0, leg, 100_000_000, 500_000_000).start_time == pytest.approx(0.5)
    laws.commands(600_000_000, bodies)
    assert laws.modes[0].name == 'TRACKING'
    # While tracking, a late one keeps its switch time (a replan from the reference then).
    assert laws.submit(0, leg, 700_000_000, 800_000_000).start_time == pytest.approx(0.7)


def swarm_world(tmp_path):
    vehicles = [{'name': 'cf1', 'start': [1.0, 1.0, 1.0], 'goal': [3.0, 1.0, 1.0]},
                {'name': 'cf2', 'start': [1.0, 3.0, 1.0], 'goal': [1.0, 3.0, 1.0]}]
    path = tmp_path / 'swarm.json'
    path.write_text(json.dumps({'bounds': {'extents': [0, 5, 0, 5, 0, 3]},
                                'vehicles': vehicles}))
    return str(path)


@pytest.mark.ros
def test_the_onboard_node_flies_each_vehicle_along_its_trajectory(ros_context, ros_executor,
                                                                  tmp_path):
    client = rclpy.create_node('ground_station', context=ros_context)
    odometry = {'cf1': [], 'cf2': []}
    statuses = []
    for name in odometry:
        client.create_subscription(Odometry, f'/{name}/odom', odometry[name].append, STREAM)
    client.create_subscription(ControlStatus, '/cf1/control/status', statuses.append, LATCHED)
    trajectory_pub = client.create_publisher(PolynomialTrajectory, '/cf1/trajectory', LATCHED)
    ros_executor.add_node(client)
    # A 2 m leg along x in 2 s, switching in at t = 0.2 s.
    leg = min_snap_through(np.array([[1.0, 1.0, 1.0], [3.0, 1.0, 1.0]]), [2.0])
    trajectory_pub.publish(trajectory_to_msg(leg, nanoseconds_to_stamp(200_000_000)))
    sim = OnboardSimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('world_file', value=swarm_world(tmp_path)),
        Parameter('vehicle', value='meam620')])
    ros_executor.add_node(sim)
    assert sim.swarm.onboard.laws is not None and len(sim.swarm.onboard.laws) == 2
    assert spin_until(ros_executor, lambda: odometry['cf1'] and
                      odometry['cf1'][-1].header.stamp.sec >= 3, timeout_s=60)
    end = odometry['cf1'][-1].pose.pose.position
    assert [end.x, end.y, end.z] == pytest.approx([3.0, 1.0, 1.0], abs=0.05)
    hover = odometry['cf2'][-1].pose.pose.position
    assert [hover.x, hover.y, hover.z] == pytest.approx([1.0, 3.0, 1.0], abs=0.05)
    assert any(s.state == ControlStatus.TRACKING for s in statuses)
    assert spin_until(ros_executor, lambda: statuses[-1].state == ControlStatus.HOLDING,
                      timeout_s=10)
    # Up at the telemetry rate: on the 100 Hz grid of sim time (a loaded executor may drop
    # some from this listener's queue, never publish between).
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in odometry['cf2']]
    assert all(stamp % 10_000_000 == 0 for stamp in stamps) and np.all(np.diff(stamps) > 0)
    assert 10_000_000 in set(np.diff(stamps))
    assert sim.count_subscribers(names.vehicle_topic('cf1', names.CMD_ROTOR_SPEEDS)) == 0


def test_the_console_script_refuses_a_world_it_cannot_fly_with_exit_2(tmp_path):
    import subprocess
    import sys
    from pathlib import Path
    path = tmp_path / 'bad.json'
    path.write_text(json.dumps({'bounds': {'extents': [0, 5, 0, 5, 0, 3]}, 'vehicles': [
        {'name': 'cf1', 'start': [1, 1, 1]}, {'name': 'cf1', 'start': [3, 1, 1]}]}))
    script = Path(sys.prefix) / 'bin' / 'quad-onboard-node'
    done = subprocess.run([str(script), '--ros-args', '-p', f'world_file:={path}'],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert "vehicles[1].name: 'cf1' is also the name of vehicles[0]" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
