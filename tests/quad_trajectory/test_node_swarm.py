"""One quad_trajectory node serving a swarm on a private Context: each vehicle's path in and
trajectory out on its own namespace, with the one map; a replan starts from that vehicle's own
trajectory in force."""
# Tolerances: a replan starts from the old reference's end values, met to ~30 eps of the
# segment's terms (below 1e3 here): atol 1e-9 (tests/quad_trajectory/test_node.py).
import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Path
from quad_msgs.msg import OccupancyMap as OccupancyMapMsg
from quad_msgs.msg import PolynomialTrajectory, TrajectoryStatus
from rclpy.parameter import Parameter
from std_msgs.msg import String

from quad_common import names
from quad_common.occupancy_maps import occupancy_map_to_msg
from quad_common.parameters import ParameterError
from quad_common.qos import LATCHED
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import trajectory_from_msg
from quad_model.vehicle import load_vehicle
from quad_trajectory.node import TrajectoryNode
from quad_world.occupancy import load_occupancy_map
from tests.fixtures import BLOCK_FIELD
from tests.quad_trajectory.test_node import WAYPOINTS, path_msg
from tests.ros_helpers import spin_until

pytestmark = pytest.mark.ros
MAP = load_occupancy_map(BLOCK_FIELD)
VEHICLES = ('cf1', 'cf2')
ANSWERS = (TrajectoryStatus.SUCCEEDED, TrajectoryStatus.FAILED)
# Each vehicle built on its own (issue 17's swarm): test_node_deconfliction.py tests the default.
INDEPENDENT = Parameter('deconfliction', value=False)
# cf2's straight flight along the free x = 4.6 side of the fixture world, high up.
SIDE = [(4.6, 0.4, 4.0), (4.6, 4.6, 4.0)]


class Planner:
    """Publishes the map and each vehicle's /cfN/planned_path; records what comes back."""

    def __init__(self, context, executor):
        self.node = rclpy.create_node('fake_swarm_planner', context=context)
        self.executor = executor
        self.map = self.node.create_publisher(OccupancyMapMsg, names.OCCUPANCY_MAP, LATCHED)
        self.map.publish(occupancy_map_to_msg(MAP, 0, source=str(BLOCK_FIELD)))
        self.paths, self.trajectories, self.statuses = {}, {}, {}
        for vehicle in VEHICLES:
            def topic(name, vehicle=vehicle):
                return names.vehicle_topic(vehicle, name)
            self.paths[vehicle] = self.node.create_publisher(Path, topic(names.PLANNED_PATH),
                                                             LATCHED)
            self.trajectories[vehicle], self.statuses[vehicle] = [], []
            self.node.create_subscription(PolynomialTrajectory, topic(names.TRAJECTORY),
                                          self.trajectories[vehicle].append, LATCHED)
            self.node.create_subscription(TrajectoryStatus, topic(names.TRAJECTORY_STATUS),
                                          self.statuses[vehicle].append, LATCHED)
        self.global_trajectories = []
        self.node.create_subscription(PolynomialTrajectory, names.TRAJECTORY,
                                      self.global_trajectories.append, LATCHED)
        executor.add_node(self.node)

    def wait(self, predicate):
        assert spin_until(self.executor, predicate, 15.0)

    def send(self, vehicle, msg):
        """Publish `vehicle`'s path; the status that answers it."""
        statuses = self.statuses[vehicle]
        count = sum(s.state in ANSWERS for s in statuses)
        self.paths[vehicle].publish(msg)
        self.wait(lambda: sum(s.state in ANSWERS for s in statuses) > count)
        return statuses[-1]


def test_each_vehicle_gets_its_trajectory_on_its_namespace(ros_context, ros_executor):
    planner = Planner(ros_context, ros_executor)
    node = TrajectoryNode(context=ros_context, parameter_overrides=[
        Parameter('vehicles', value=list(VEHICLES)), INDEPENDENT])
    ros_executor.add_node(node)
    planner.wait(lambda: node.occupancy_map is not None and all(
        planner.statuses[v] and planner.paths[v].get_subscription_count() for v in VEHICLES))
    assert all(planner.statuses[v][0].state == TrajectoryStatus.IDLE for v in VEHICLES)
    first = planner.send('cf1', path_msg(WAYPOINTS))
    assert first.state == TrajectoryStatus.SUCCEEDED, first.message
    planner.wait(lambda: planner.trajectories['cf1'])
    assert not planner.trajectories['cf2'] and not planner.global_trajectories
    cf1 = trajectory_from_msg(planner.trajectories['cf1'][-1])
    cf1_start = stamp_to_nanoseconds(planner.trajectories['cf1'][-1].header.stamp)
    side = planner.send('cf2', path_msg(SIDE))
    assert side.state == TrajectoryStatus.SUCCEEDED, side.message
    planner.wait(lambda: planner.trajectories['cf2'])
    cf2 = trajectory_from_msg(planner.trajectories['cf2'][-1])
    np.testing.assert_allclose(cf2.evaluate(0.0)[:3], SIDE[0])
    # A replan of cf2 at a switch time during its flight starts from cf2's reference then, not
    # from cf1's (each vehicle's trajectories in force are its own).
    cf2_start = stamp_to_nanoseconds(planner.trajectories['cf2'][-1].header.stamp)
    switch_ns = cf2_start + round(0.5 * cf2.duration * 1e9)
    expected = cf2.evaluate(0.5 * cf2.duration)[:3]
    mid = path_msg([expected, (4.6, 4.6, 4.5)])
    mid.header.stamp = nanoseconds_to_stamp(switch_ns)
    replan = planner.send('cf2', mid)
    assert replan.state == TrajectoryStatus.SUCCEEDED, replan.message
    planner.wait(lambda: len(planner.trajectories['cf2']) == 2)
    again = trajectory_from_msg(planner.trajectories['cf2'][-1])
    np.testing.assert_allclose(again.evaluate(0.0, 1)[:3], cf2.evaluate(0.5 * cf2.duration, 1)
                               [:3], atol=1e-9)
    assert np.linalg.norm(again.evaluate(0.0, 1)[:3]) > 0.1  # moving: a start not at rest
    assert stamp_to_nanoseconds(planner.trajectories['cf1'][-1].header.stamp) == cf1_start
    assert node.vehicles['cf1'].flown.schedule.latest.trajectory.duration == pytest.approx(
        cf1.duration)


def test_each_vehicle_is_checked_against_its_own_description(ros_context, ros_executor):
    planner = Planner(ros_context, ros_executor)
    described = planner.node.create_publisher(
        String, names.vehicle_topic('cf2', names.VEHICLE_DESCRIPTION), LATCHED)
    described.publish(String(data=load_vehicle('crazyflie').description))
    node = TrajectoryNode(context=ros_context, parameter_overrides=[
        Parameter('vehicles', value=list(VEHICLES)), INDEPENDENT])
    ros_executor.add_node(node)
    planner.wait(lambda: node.occupancy_map is not None
                 and node.vehicles['cf2'].vehicle_check.problem and all(
                     planner.paths[v].get_subscription_count() for v in VEHICLES))
    assert not node.vehicles['cf1'].vehicle_check.problem
    refused = planner.send('cf2', path_msg(SIDE))
    assert refused.error_code == TrajectoryStatus.ERROR_VEHICLE_MISMATCH
    assert planner.send('cf1', path_msg(WAYPOINTS)).state == TrajectoryStatus.SUCCEEDED


def test_bad_vehicle_names_are_refused_at_start_up(ros_context):
    with pytest.raises(ParameterError, match='cf1 named more than once'):
        TrajectoryNode(context=ros_context,
                       parameter_overrides=[Parameter('vehicles', value=['cf1', 'cf1'])])
