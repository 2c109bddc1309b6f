"""The quad_sim node on a private Context: lock-step with a fake controller, timeouts, reset."""
# Tolerances: a position through the sim's Odometry message, float64 all the way: 1e-9 m.
import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry
from quad_msgs.msg import RotorSpeeds, SimStatus, WorldUpdate
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from std_srvs.srv import Trigger

from quad_common import names
from quad_common.odometry import decode_odometry
from quad_common.qos import LATCHED, STREAM
from quad_common.world_updates import world_update_to_msg
from quad_model.vehicle import load_vehicle
from quad_sim.conversions import rotor_speeds_to_msg
from quad_sim.node import SimulatorNode
from quad_world.updates import WorldUpdate as WorldUpdateCore
from quad_world.world import Block
from tests.ros_helpers import spin_until

MEAM620 = load_vehicle('meam620')

pytestmark = pytest.mark.ros

START = [1.0, 2.0, 1.5]


def make_sim(ros_context, ros_executor, **parameters):
    overrides = [Parameter('initial_position', value=START),
                 Parameter('command_timeout_s', value=0.2),
                 Parameter('status_period_s', value=0.2)]
    overrides += [Parameter(name, value=value) for name, value in parameters.items()]
    node = SimulatorNode(context=ros_context, parameter_overrides=overrides)
    ros_executor.add_node(node)
    return node


class FakeController:
    """Answers every /odom with fixed rotor speeds stamped with the odometry's stamp."""

    def __init__(self, ros_context, ros_executor, speeds, answer=True):
        self.node = rclpy.create_node('fake_controller', context=ros_context)
        self.speeds = speeds
        self.answer = answer
        self.odometry = []
        self.statuses = []
        self.publisher = self.node.create_publisher(RotorSpeeds, names.CMD_ROTOR_SPEEDS, STREAM)
        self.node.create_subscription(Odometry, names.ODOM, self.on_odom, STREAM)
        self.node.create_subscription(SimStatus, names.SIM_STATUS, self.statuses.append, LATCHED)
        ros_executor.add_node(self.node)

    def on_odom(self, msg):
        self.odometry.append(msg)
        if self.answer:
            self.publisher.publish(rotor_speeds_to_msg(self.speeds, msg.header.stamp))

    def sim_time(self):
        stamp = self.odometry[-1].header.stamp
        return stamp.sec + stamp.nanosec * 1e-9


def test_lock_step_hover_advances_one_period_per_command(ros_context, ros_executor):
    hover = [MEAM620.hover_rotor_speed] * 4
    controller = FakeController(ros_context, ros_executor, hover)
    make_sim(ros_context, ros_executor)
    assert spin_until(ros_executor, lambda: len(controller.odometry) >= 300, timeout_s=20)
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in controller.odometry]
    assert stamps[:3] == [0, 2_000_000, 4_000_000]  # 500 Hz, exact nanoseconds
    assert all(b - a == 2_000_000 for a, b in zip(stamps, stamps[1:]))
    last = controller.odometry[-1]
    assert last.header.frame_id == 'map' and last.child_frame_id == 'base_link'
    assert decode_odometry(serialize_message(last)).position == pytest.approx(START, abs=1e-9)
    assert spin_until(ros_executor, lambda: any(
        s.state == SimStatus.RUNNING for s in controller.statuses), timeout_s=5)
    assert controller.statuses[0].state in (SimStatus.IDLE, SimStatus.RUNNING)
    running = [s for s in controller.statuses if s.state == SimStatus.RUNNING][-1]
    assert running.command_timeouts == 0 and running.mode == SimStatus.MODE_LOCK_STEP


def test_missing_command_times_out_and_time_still_advances(ros_context, ros_executor):
    controller = FakeController(ros_context, ros_executor, [0.0] * 4, answer=False)
    make_sim(ros_context, ros_executor)
    # Each period waits command_timeout_s (0.2 s) and then runs on the held command.
    assert spin_until(ros_executor, lambda: len(controller.odometry) >= 4, timeout_s=10)
    assert controller.sim_time() == pytest.approx(0.006)
    assert spin_until(ros_executor, lambda: controller.statuses and
                      controller.statuses[-1].command_timeouts >= 3, timeout_s=5)
    status = controller.statuses[-1]
    assert 'did not come in time' in status.message
    assert status.state == SimStatus.RUNNING


def test_does_not_start_without_a_controller(ros_context, ros_executor):
    received = []
    listener = rclpy.create_node('listener', context=ros_context)
    listener.create_subscription(Odometry, names.ODOM, received.append, STREAM)
    statuses = []
    listener.create_subscription(SimStatus, names.SIM_STATUS, statuses.append, LATCHED)
    ros_executor.add_node(listener)
    make_sim(ros_context, ros_executor)
    assert spin_until(ros_executor, lambda: statuses, timeout_s=5)
    spin_until(ros_executor, lambda: False, timeout_s=0.5)
    assert received == []
    assert statuses[-1].state == SimStatus.IDLE
    assert 'waiting for a controller' in statuses[-1].message


def test_reset_service_returns_the_vehicle_to_its_start(ros_context, ros_executor):
    climb = [MEAM620.hover_rotor_speed * 1.05] * 4
    controller = FakeController(ros_context, ros_executor, climb)
    make_sim(ros_context, ros_executor)
    assert spin_until(ros_executor, lambda: controller.odometry and
                      controller.odometry[-1].pose.pose.position.z > START[2] + 0.05,
                      timeout_s=20)
    client = controller.node.create_client(Trigger, f'/{names.SIM_NODE}/reset')
    assert client.wait_for_service(timeout_sec=5)
    future = client.call_async(Trigger.Request())
    assert spin_until(ros_executor, future.done, timeout_s=5)
    assert future.result().success
    time_at_reset = controller.sim_time()
    assert spin_until(ros_executor, lambda: controller.odometry[-1].pose.pose.position.z <
                      START[2] + 0.001, timeout_s=5)
    assert controller.sim_time() >= time_at_reset  # the clock never goes back


def test_real_time_mode_paces_by_the_wall_clock(ros_context, ros_executor):
    hover = [MEAM620.hover_rotor_speed] * 4
    controller = FakeController(ros_context, ros_executor, hover)
    make_sim(ros_context, ros_executor, mode='real_time', real_time_factor=2.0,
             control_rate_hz=100.0)
    assert spin_until(ros_executor, lambda: controller.odometry, timeout_s=5)
    spin_until(ros_executor, lambda: False, timeout_s=0.5)
    # 0.5 s of wall time at factor 2 is about 1 s of sim time; loose bounds (noisy machine).
    assert 0.05 < controller.sim_time() < 3.0  # lock-step would be far ahead
    assert spin_until(ros_executor, lambda: any(
        s.mode == SimStatus.MODE_REAL_TIME for s in controller.statuses), timeout_s=5)


def test_bad_parameter_is_a_parameter_error(ros_context):
    from quad_common.parameters import ParameterError
    with pytest.raises(ParameterError, match='mode'):
        SimulatorNode(context=ros_context,
                      parameter_overrides=[Parameter('mode', value='fast')])
    with pytest.raises(ParameterError, match='view_rate_hz must be a finite number >= 0'):
        SimulatorNode(context=ros_context,
                      parameter_overrides=[Parameter('view_rate_hz', value=-50.0)])


def test_a_crash_is_reported_in_the_status(ros_context, ros_executor, tmp_path):
    world = tmp_path / 'room.json'
    world.write_text('{"bounds": {"extents": [0, 3, 0, 3, 0, 3]}, '
                     '"blocks": [{"extents": [0, 3, 0, 3, 2.5, 3]}]}')
    climb = [MEAM620.hover_rotor_speed * 1.3] * 4
    controller = FakeController(ros_context, ros_executor, climb)
    make_sim(ros_context, ros_executor, world_file=str(world))
    assert spin_until(ros_executor, lambda: controller.statuses and
                      controller.statuses[-1].state == SimStatus.CRASHED, timeout_s=20)
    assert 'inside obstacle block 0' in controller.statuses[-1].message
    frozen = controller.odometry[-1].pose.pose.position.z
    count = len(controller.odometry)
    assert spin_until(ros_executor, lambda: len(controller.odometry) > count + 20, timeout_s=5)
    assert controller.odometry[-1].pose.pose.position.z == frozen  # frozen, clock goes on


def test_a_block_appearing_on_the_vehicle_crashes_it_and_a_bad_update_is_refused(
        ros_context, ros_executor, tmp_path):
    world = tmp_path / 'room.json'
    world.write_text('{"bounds": {"extents": [0, 3, 0, 3, 0, 3]}, "blocks": []}')
    hover = [MEAM620.hover_rotor_speed] * 4
    controller = FakeController(ros_context, ros_executor, hover)
    sim = make_sim(ros_context, ros_executor, world_file=str(world))
    updates = controller.node.create_publisher(WorldUpdate, names.WORLD_UPDATES, STREAM)
    assert spin_until(ros_executor, lambda: len(controller.odometry) > 10
                      and updates.get_subscription_count() > 0)
    updates.publish(world_update_to_msg(WorldUpdateCore(0, remove_blocks=('ghost',))))
    assert spin_until(ros_executor, lambda: 'world update refused' in
                      controller.statuses[-1].message and 'ghost' in
                      controller.statuses[-1].message)
    assert controller.statuses[-1].state != SimStatus.CRASHED
    x, y, z = START
    box = Block(extents=np.array([x - 0.5, x + 0.5, y - 0.5, y + 0.5, z - 0.5, z + 0.5]),
                name='box')
    updates.publish(world_update_to_msg(WorldUpdateCore(0, add_blocks=(box,))))
    assert spin_until(ros_executor, lambda: controller.statuses[-1].state == SimStatus.CRASHED)
    assert 'inside obstacle block 0' in controller.statuses[-1].message
    assert len(sim.loop.world.world.blocks) == 1


def test_console_script_rejects_bad_parameters_with_exit_code_2():
    import subprocess
    import sys
    from pathlib import Path
    script = Path(sys.prefix) / 'bin' / 'quad-sim-node'
    done = subprocess.run([str(script), '--ros-args', '-p', 'mode:=fast'], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and 'mode' in lines[0], done.stderr


@pytest.mark.parametrize('clock_rate_hz, period_ns', [(100.0, 10_000_000), (500.0, 2_000_000),
                                                      (2000.0, 2_000_000)])
def test_clock_runs_at_its_rate_on_odometry_stamps(ros_context, ros_executor, clock_rate_hz,
                                                   period_ns):
    from rosgraph_msgs.msg import Clock
    hover = [MEAM620.hover_rotor_speed] * 4
    controller = FakeController(ros_context, ros_executor, hover)
    clocks = []
    controller.node.create_subscription(Clock, names.CLOCK, clocks.append, 10)
    make_sim(ros_context, ros_executor, clock_rate_hz=clock_rate_hz)
    assert spin_until(ros_executor, lambda: len(clocks) >= 20, timeout_s=20)
    clock_ns = [c.clock.sec * 10**9 + c.clock.nanosec for c in clocks]
    odom_ns = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in controller.odometry}
    assert clock_ns[0] == 0 and set(clock_ns) <= odom_ns | {max(clock_ns)}
    assert {b - a for a, b in zip(clock_ns, clock_ns[1:])} == {period_ns}
