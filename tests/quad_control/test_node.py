"""The quad_control node alone on a private Context, driven by a test node that plays the
simulator: stamps, frames, the reference rules, bad input, parameters."""
# Tolerances: commands and references through messages are float64: the hover command to rel
# 1e-9 (the mixer's sqrt of a 4x4 solve), a stamp converted to seconds to 1e-12 s, a reference
# evaluated from the same coefficients on both sides to 1e-12 m, a body-frame velocity rotated
# back to the world to 1e-9 m/s.
import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry
from quad_msgs.msg import ControlStatus, PolynomialTrajectory, RotorSpeeds, TrackingError
from rclpy.parameter import Parameter
from std_msgs.msg import String

from quad_common import names
from quad_common.parameters import ParameterError
from quad_common.qos import LATCHED, STREAM
from quad_common.stamp_messages import nanoseconds_to_stamp, seconds_to_stamp
from quad_common.trajectories import trajectory_to_msg
from quad_config.fields import ConfigError
from quad_control.node import ControllerNode
from quad_model.rotations import quaternion_to_matrix
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.conversions import odometry_from_state
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from tests.quad_control.test_reference import line
from tests.ros_helpers import spin_until

MEAM620 = load_vehicle('meam620')

pytestmark = pytest.mark.ros

START = (1.0, 2.0, 1.5)
PERIOD_NS = 2_000_000


class FakeSimulator:
    """Publishes /odom of a fixed state on demand and records everything the controller sends;
    describes `vehicle` on /vehicle_description (None: publishes no description)."""

    def __init__(self, ros_context, ros_executor, vehicle=MEAM620):
        self.node = rclpy.create_node('fake_sim', context=ros_context)
        self.executor = ros_executor
        self.commands, self.references, self.errors, self.statuses = [], [], [], []
        self.description_pub = self.node.create_publisher(String, names.VEHICLE_DESCRIPTION,
                                                          LATCHED)
        if vehicle is not None:
            self.description_pub.publish(String(data=vehicle.description))
        self.odom_pub = self.node.create_publisher(Odometry, names.ODOM, STREAM)
        self.trajectory_pub = self.node.create_publisher(PolynomialTrajectory, names.TRAJECTORY,
                                                         LATCHED)
        for msg_type, topic, sink, qos in (
                (RotorSpeeds, names.CMD_ROTOR_SPEEDS, self.commands, STREAM),
                (Odometry, names.REFERENCE, self.references, STREAM),
                (TrackingError, names.TRACKING_ERROR, self.errors, STREAM),
                (ControlStatus, names.CONTROL_STATUS, self.statuses, LATCHED)):
            self.node.create_subscription(msg_type, topic, sink.append, qos)
        ros_executor.add_node(self.node)

    def connected(self, controller, described=True):
        return spin_until(self.executor, lambda: (
            self.odom_pub.get_subscription_count() > 0
            and controller.count_subscribers(names.TRAJECTORY) > 0
            and self.node.count_publishers(names.CMD_ROTOR_SPEEDS) > 0 and self.statuses
            and (controller.vehicle_check.received or not described)), timeout_s=10)

    def step(self, stamp_ns, state=VehicleState(position=START), frame_id='map'):
        """Publish one odometry and wait for its command."""
        msg = odometry_from_state(state, nanoseconds_to_stamp(stamp_ns), frame_id=frame_id)
        count = len(self.commands)
        self.odom_pub.publish(msg)
        return spin_until(self.executor, lambda: len(self.commands) > count, timeout_s=5)

    def wait_for_status(self, predicate):
        return spin_until(self.executor, lambda: self.statuses and predicate(self.statuses[-1]),
                          timeout_s=5)


@pytest.fixture
def rig(ros_context, ros_executor):
    controller = ControllerNode(context=ros_context, parameter_overrides=[
        Parameter('status_period_s', value=0.1)])
    ros_executor.add_node(controller)
    sim = FakeSimulator(ros_context, ros_executor)
    assert sim.connected(controller)
    return controller, sim


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_waiting_at_start_then_hovering_at_the_first_position(rig):
    controller, sim = rig
    assert sim.statuses[0].state == ControlStatus.WAITING
    for k in range(5):
        assert sim.step(k * PERIOD_NS)
    assert spin_until(sim.executor, lambda: len(sim.errors) >= 5 and len(sim.references) >= 5)
    assert [stamp_ns(m) for m in sim.commands] == [k * PERIOD_NS for k in range(5)]
    command = sim.commands[-1]
    assert command.header.frame_id == 'base_link'
    np.testing.assert_allclose(command.rotor_speeds, MEAM620.hover_rotor_speed,
                               rtol=1e-9)
    reference = sim.references[-1]
    assert stamp_ns(reference) == 4 * PERIOD_NS
    assert reference.header.frame_id == 'map' and reference.child_frame_id == 'base_link'
    p = reference.pose.pose.position
    assert (p.x, p.y, p.z) == START
    assert stamp_ns(sim.errors[-1]) == 4 * PERIOD_NS and sim.errors[-1].position_error_norm == 0
    assert sim.wait_for_status(lambda s: s.state == ControlStatus.HOVERING and s.commands == 1)
    assert controller.commands == 5 and controller.saturated_commands == 0


def test_trajectory_starts_at_its_stamp_and_ends_holding(rig):
    controller, sim = rig
    sim.step(0)
    trajectory = line(START, (2.0, 2.0, 1.5), 0.01)
    sim.trajectory_pub.publish(trajectory_to_msg(trajectory, seconds_to_stamp(0.004)))
    assert sim.wait_for_status(lambda s: 'trajectory received' in s.message)
    sim.step(PERIOD_NS)
    assert sim.statuses[-1].state == ControlStatus.HOVERING
    sim.step(2 * PERIOD_NS)
    assert sim.wait_for_status(lambda s: s.state == ControlStatus.TRACKING)
    status = sim.statuses[-1]
    assert status.trajectory_start_s == pytest.approx(0.004)
    assert status.trajectory_end_s == pytest.approx(0.014)
    sim.step(5 * PERIOD_NS)
    assert spin_until(sim.executor, lambda: len(sim.references) >= 4)
    # At t = 0.010 s the reference is 0.006 s into the 0.01 s line: x = 1.6.
    assert sim.references[-1].pose.pose.position.x == pytest.approx(1.6)
    # The twist is in the desired body frame: rotated back it is the line's 100 m/s along x.
    o, v = sim.references[-1].pose.pose.orientation, sim.references[-1].twist.twist.linear
    world = quaternion_to_matrix([o.x, o.y, o.z, o.w]) @ [v.x, v.y, v.z]
    np.testing.assert_allclose(world, [100.0, 0.0, 0.0], atol=1e-9)
    sim.step(10 * PERIOD_NS)
    assert sim.wait_for_status(lambda s: s.state == ControlStatus.HOLDING)
    assert spin_until(sim.executor, lambda: len(sim.references) >= 5)
    assert sim.references[-1].pose.pose.position.x == pytest.approx(2.0)
    status = sim.statuses[-1]
    # Statistics cover the trajectory's span only (the vehicle never moves): errors 0 m at its
    # start (0.004 s) and 0.6 m at 0.010 s; not the 1.0 m of the held end.
    assert status.position_error_norm == pytest.approx(1.0)
    assert status.position_error_max == pytest.approx(0.6)
    assert status.position_error_rms == pytest.approx(np.sqrt(0.6 ** 2 / 2))


def test_a_late_trajectory_starts_on_arrival_from_its_beginning(rig):
    controller, sim = rig
    sim.step(0)
    sim.step(50 * PERIOD_NS)  # t = 0.1 s
    trajectory = line(START, (2.0, 2.0, 1.5), 0.01)
    sim.trajectory_pub.publish(trajectory_to_msg(trajectory, seconds_to_stamp(0.004)))
    assert sim.wait_for_status(lambda s: 'late' in s.message)
    assert controller.late_trajectories == 1
    sim.step(51 * PERIOD_NS)
    assert sim.wait_for_status(lambda s: s.state == ControlStatus.TRACKING)
    status = sim.statuses[-1]
    assert status.trajectory_start_s == pytest.approx(0.1)
    assert status.trajectory_end_s == pytest.approx(0.11)
    assert spin_until(sim.executor, lambda: len(sim.references) >= 3)
    # One period into the line, not 0.098 s past its end: x = 1.0 + 100 m/s * 0.002 s.
    assert sim.references[-1].pose.pose.position.x == pytest.approx(1.2)


def test_bad_trajectory_is_rejected_and_the_old_one_kept(rig):
    controller, sim = rig
    sim.step(0)
    sim.trajectory_pub.publish(trajectory_to_msg(line(START, (1.0, 3.0, 1.5), 10.0),
                                                 seconds_to_stamp(0.002)))
    assert sim.wait_for_status(lambda s: 'trajectory received' in s.message)
    bad = trajectory_to_msg(line(START, (9.0, 9.0, 9.0), 1.0), seconds_to_stamp(0.002))
    bad.x = bad.x[:-1]
    sim.trajectory_pub.publish(bad)
    assert sim.wait_for_status(lambda s: 'rejected' in s.message and 'x has 1' in s.message)
    wrong_frame = trajectory_to_msg(line(START, (9.0, 9.0, 9.0), 1.0), seconds_to_stamp(0.002),
                                    frame_id='odom')
    sim.trajectory_pub.publish(wrong_frame)
    assert sim.wait_for_status(lambda s: 'rejected' in s.message and 'odom' in s.message)
    sim.step(5 * PERIOD_NS)
    assert spin_until(sim.executor, lambda: len(sim.references) >= 2)
    assert sim.references[-1].pose.pose.position.y == pytest.approx(2.0 + 0.008 / 10.0)
    assert controller.schedule.active.end_time == pytest.approx(10.002)


def test_bad_odometry_gets_no_command_and_a_warning(rig):
    controller, sim = rig
    assert not sim.step(0, frame_id='odom')
    assert sim.wait_for_status(lambda s: 'no command' in s.message and 'odom' in s.message)
    assert sim.step(PERIOD_NS)


def test_bad_parameters_are_named(ros_context):
    with pytest.raises(ParameterError, match='attitude_gain'):
        ControllerNode(context=ros_context, parameter_overrides=[
            Parameter('attitude_gain', value=[1.0, 2.0])])
    with pytest.raises(ParameterError, match='law'):
        ControllerNode(context=ros_context, parameter_overrides=[Parameter('law', value='pid')])
    with pytest.raises(ParameterError, match='view_rate_hz must be a finite number >= 0'):
        ControllerNode(context=ros_context, parameter_overrides=[
            Parameter('view_rate_hz', value=float('inf'))])
    with pytest.raises(ParameterError,
                       match='disturbance_observer_bandwidth must be a finite number > 0'):
        ControllerNode(context=ros_context, parameter_overrides=[
            Parameter('disturbance_observer_bandwidth', value=0.0)])
    with pytest.raises(ConfigError, match='missing.yaml'):
        ControllerNode(context=ros_context, parameter_overrides=[
            Parameter('vehicle', value='/nonexistent/missing.yaml')])
    with pytest.raises(ConfigError, match="'falcon' is not a file and not a shipped vehicle"):
        ControllerNode(context=ros_context, parameter_overrides=[
            Parameter('vehicle', value='falcon')])


def test_a_simulator_flying_another_vehicle_gets_no_command_and_a_fault_naming_it(
        ros_context, ros_executor):
    controller = ControllerNode(context=ros_context)
    ros_executor.add_node(controller)
    sim = FakeSimulator(ros_context, ros_executor, vehicle=load_vehicle('crazyflie'))
    assert sim.connected(controller)
    assert not sim.step(0)
    assert sim.wait_for_status(lambda s: s.state == ControlStatus.FAULT)
    message = sim.statuses[-1].message
    assert 'vehicle mismatch' in message and 'meam620' in message and 'crazyflie' in message
    assert 'arm_length: 0.046 vs 0.043' in message and 'mass' not in message
    assert not sim.commands


@pytest.mark.parametrize('required', [True, False])
def test_without_a_description_the_controller_flies_only_when_told_to(
        ros_context, ros_executor, required):
    controller = ControllerNode(context=ros_context, parameter_overrides=[
        Parameter('require_vehicle_description', value=required)])
    ros_executor.add_node(controller)
    sim = FakeSimulator(ros_context, ros_executor, vehicle=None)
    assert sim.connected(controller, described=False)
    assert sim.step(0) is not required
    if required:
        assert sim.wait_for_status(lambda s: s.state == ControlStatus.WAITING
                                   and names.VEHICLE_DESCRIPTION in s.message)
        # It comes late: the controller flies from then on.
        sim.description_pub.publish(String(data=MEAM620.description))
        assert spin_until(ros_executor, lambda: controller.vehicle_check.received)
        assert sim.step(PERIOD_NS)


def test_a_controller_started_mid_flight_joins_the_trajectory_the_vehicle_is_on(rig):
    """quad-fly restarts a controller that died: the new one may hover for a period before the
    latched trajectory in force reaches it. The vehicle is on that trajectory, so it is joined
    where the vehicle flies it (from its stamp), not started again from its beginning."""
    controller, sim = rig
    trajectory = line(START, (3.0, 2.0, 1.5), 2.0)
    now_s = 1.0
    on_it = VehicleState(position=tuple(trajectory.evaluate(now_s - 0.004, 0)[:3]),
                         velocity=tuple(trajectory.evaluate(now_s - 0.004, 1)[:3]))
    assert sim.step(round(now_s * 1e9), on_it)  # a hover command before the trajectory
    sim.trajectory_pub.publish(trajectory_to_msg(trajectory, seconds_to_stamp(0.004)))
    assert sim.wait_for_status(lambda s: 'joined in flight' in s.message)
    assert controller.late_trajectories == 0
    assert sim.step(round(now_s * 1e9) + PERIOD_NS, on_it)
    assert sim.wait_for_status(lambda s: s.state == ControlStatus.TRACKING)
    assert sim.statuses[-1].trajectory_start_s == pytest.approx(0.004)


def continuation(trajectory, t: float, goal):
    """A min-snap trajectory from `trajectory`'s reference at t [s] (position to jerk) to `goal`:
    what the trajectory server builds for a replan switching then."""
    start = [trajectory.evaluate(t, order)[:3] for order in range(4)]
    return build_trajectory(np.array([start[0], goal]), TrajectoryConfig(time_budget_s=1e9),
                            start_velocity=start[1], start_acceleration=start[2],
                            start_jerk=start[3]).trajectory


def test_a_replan_takes_over_exactly_at_its_switch_time(rig):
    controller, sim = rig
    first = line(START, (2.0, 2.0, 1.5), 2.0)  # 0.5 m/s along x
    sim.step(0)
    sim.trajectory_pub.publish(trajectory_to_msg(first, nanoseconds_to_stamp(2 * PERIOD_NS)))
    assert sim.wait_for_status(lambda s: 'trajectory received' in s.message)
    switch_ns = 2 * PERIOD_NS + 201_000_000  # 0.201 s in: between two odometry stamps
    second = continuation(first, 0.201, (2.0, 2.5, 1.5))
    sim.trajectory_pub.publish(trajectory_to_msg(second, nanoseconds_to_stamp(switch_ns)))
    assert sim.wait_for_status(lambda s: s.accepted_stamp.nanosec == switch_ns)
    assert sim.statuses[-1].accepted_start_s == pytest.approx(switch_ns * 1e-9, abs=1e-12)
    for stamp in (switch_ns - 1_000_000, switch_ns, switch_ns + 1_000_000):
        sim.step(stamp)
        assert spin_until(sim.executor, lambda: stamp_ns(sim.references[-1]) == stamp)
        in_force = second if stamp >= switch_ns else first
        start_ns = switch_ns if stamp >= switch_ns else 2 * PERIOD_NS
        expected = in_force.evaluate((stamp - start_ns) * 1e-9)[:3]
        p = sim.references[-1].pose.pose.position
        np.testing.assert_allclose((p.x, p.y, p.z), expected, atol=1e-12)
        assert sim.wait_for_status(lambda s: s.trajectory_stamp.nanosec == start_ns)
    assert controller.dropped_trajectories == 0


def test_replans_that_come_late_or_do_not_continue_the_reference_are_dropped(rig):
    controller, sim = rig
    first = line(START, (3.0, 2.0, 1.5), 1.0)
    sim.step(0)
    sim.trajectory_pub.publish(trajectory_to_msg(first, nanoseconds_to_stamp(PERIOD_NS)))
    assert sim.wait_for_status(lambda s: 'trajectory received' in s.message)
    sim.step(50 * PERIOD_NS)  # t = 0.1 s, tracking
    late = continuation(first, 0.05, (2.0, 3.0, 1.5))
    sim.trajectory_pub.publish(trajectory_to_msg(late, seconds_to_stamp(0.05 + 0.002)))
    assert sim.wait_for_status(lambda s: s.dropped_trajectories == 1)
    assert stamp_ns(sim.statuses[-1]) == 50 * PERIOD_NS
    assert sim.statuses[-1].last_dropped_stamp.nanosec == 52_000_000
    assert 'after its switch time' in sim.statuses[-1].message
    jump = line((1.5, 2.0, 1.5), (2.0, 3.0, 1.5), 1.0)  # 0.3 m off the reference at 0.2 s
    sim.trajectory_pub.publish(trajectory_to_msg(jump, seconds_to_stamp(0.2 + 0.002)))
    assert sim.wait_for_status(lambda s: s.dropped_trajectories == 2)
    assert 'starts 0.100 m' in sim.statuses[-1].message, sim.statuses[-1].message
    sim.step(150 * PERIOD_NS)  # t = 0.3 s: still the first trajectory
    assert spin_until(sim.executor, lambda: stamp_ns(sim.references[-1]) == 150 * PERIOD_NS)
    assert sim.references[-1].pose.pose.position.x == pytest.approx(1.0 + 2.0 * 0.298)
    assert controller.schedule.active.stamp_ns == PERIOD_NS
