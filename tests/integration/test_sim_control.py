"""quad_sim and quad_control nodes in one process on a private Context, in lock-step: the
controller without a trajectory hovers; a trajectory published on /trajectory is tracked."""
import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry
from quad_msgs.msg import ControlStatus, PolynomialTrajectory, SimStatus, TrackingError
from rclpy.parameter import Parameter

from quad_common import names
from quad_common.qos import LATCHED, STREAM
from quad_common.stamp_messages import seconds_to_stamp
from quad_common.trajectories import trajectory_to_msg
from quad_control.node import ControllerNode
from quad_sim.node import SimulatorNode
from tests.quad_control.references import min_snap_through
from tests.ros_helpers import spin_until

pytestmark = pytest.mark.ros

START = (0.5, 0.5, 1.0)


class Observer:
    """Records the errors and statuses and publishes trajectories."""

    def __init__(self, ros_context, ros_executor):
        self.node = rclpy.create_node('observer', context=ros_context)
        self.errors, self.control, self.sim, self.odometry = [], [], [], []
        self.node.create_subscription(TrackingError, names.TRACKING_ERROR, self.errors.append,
                                      STREAM)
        self.node.create_subscription(Odometry, names.ODOM, self.odometry.append, STREAM)
        self.node.create_subscription(ControlStatus, names.CONTROL_STATUS, self.control.append,
                                      LATCHED)
        self.node.create_subscription(SimStatus, names.SIM_STATUS, self.sim.append, LATCHED)
        self.trajectory_pub = self.node.create_publisher(PolynomialTrajectory, names.TRAJECTORY,
                                                         LATCHED)
        ros_executor.add_node(self.node)

    def sim_time(self):
        if not self.odometry:
            return 0.0
        stamp = self.odometry[-1].header.stamp
        return stamp.sec + stamp.nanosec * 1e-9


@pytest.fixture
def graph(ros_context, ros_executor):
    observer = Observer(ros_context, ros_executor)
    sim = SimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('initial_position', value=list(START)),
        Parameter('command_timeout_s', value=1.0)])
    controller = ControllerNode(context=ros_context, parameter_overrides=[
        Parameter('status_period_s', value=0.5)])
    ros_executor.add_node(sim)
    ros_executor.add_node(controller)
    yield observer, sim, controller
    sim.close()


def test_without_a_trajectory_the_controller_hovers(graph, ros_executor):
    observer, sim, controller = graph
    assert spin_until(ros_executor, lambda: observer.sim_time() >= 1.0, timeout_s=60)
    assert spin_until(ros_executor, lambda: observer.control
                      and observer.control[-1].state == ControlStatus.HOVERING, timeout_s=5)
    p = observer.odometry[-1].pose.pose.position
    np.testing.assert_allclose([p.x, p.y, p.z], START, atol=1e-6)
    assert max(e.position_error_norm for e in observer.errors) < 1e-6
    assert sim.loop.command_timeouts == 0
    # Lock-step: one command per period, each answering its own odometry stamp.
    assert controller.commands == sim.loop.steps or controller.commands == sim.loop.steps + 1


def test_tracks_a_trajectory_published_on_the_topic(graph, ros_executor):
    observer, sim, controller = graph
    assert spin_until(ros_executor, lambda: observer.sim_time() >= 0.1, timeout_s=30)
    waypoints = (START, (1.5, 0.5, 1.5), (1.5, 1.5, 1.0))
    trajectory = min_snap_through(waypoints, (1.0, 1.0))
    start = 0.2
    observer.trajectory_pub.publish(trajectory_to_msg(trajectory, seconds_to_stamp(start)))
    assert spin_until(ros_executor, lambda: observer.control
                      and observer.control[-1].state == ControlStatus.HOLDING, timeout_s=60)
    status = observer.control[-1]
    assert status.trajectory_start_s == pytest.approx(start)
    assert status.trajectory_end_s == pytest.approx(start + 2.0)
    assert status.position_error_rms < 0.01 and status.position_error_max < 0.03
    assert spin_until(ros_executor, lambda: observer.sim_time() >= start + 2.5, timeout_s=30)
    p = observer.odometry[-1].pose.pose.position
    np.testing.assert_allclose([p.x, p.y, p.z], waypoints[-1], atol=0.01)
    assert sim.loop.command_timeouts == 0
    assert any(s.state == ControlStatus.TRACKING for s in observer.control)
