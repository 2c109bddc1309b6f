"""The quad_trajectory node on a private Context, fed by a test node playing the planner."""
# Tolerances: trajectories through PolynomialTrajectory messages are float64 coefficients, and a
# replan starts from the old reference's end values, met to ~30 eps of the segment's terms (below
# 1e3 here): atol 1e-9.
import pathlib

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from quad_msgs.msg import OccupancyMap as OccupancyMapMsg
from quad_msgs.msg import PolynomialTrajectory, TrajectoryStatus, WorldUpdate
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from quad_common import names
from quad_common.occupancy_maps import occupancy_map_to_msg
from quad_common.parameters import ParameterError
from quad_common.qos import LATCHED, STREAM
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.stamps import stamp_to_nanoseconds, stamp_to_seconds
from quad_common.trajectories import trajectory_from_msg
from quad_common.world_updates import world_update_to_msg
from quad_config.fields import ConfigError
from quad_model.vehicle import load_vehicle
from quad_trajectory.node import TrajectoryNode
from quad_world.occupancy import load_occupancy_map
from quad_world.updates import WorldUpdate as WorldUpdateCore
from quad_world.world import Block
from tests.fixtures import BLOCK_FIELD
from tests.ros_helpers import spin_until

pytestmark = pytest.mark.ros

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
MAP = load_occupancy_map(BLOCK_FIELD)
ANSWERS = (TrajectoryStatus.SUCCEEDED, TrajectoryStatus.FAILED)
# quad_planner's pruned A* path from the fixture world's start to its goal.
WAYPOINTS = [(0.4, 0.4, 1.0), (1.35, 0.65, 1.25), (2.75, 1.95, 2.45), (3.65, 2.65, 2.45),
             (4.25, 3.35, 2.45), (4.55, 3.55, 2.55), (4.6, 4.6, 2.5)]


def path_msg(points, frame_id='map'):
    msg = Path()
    msg.header.frame_id = frame_id
    for x, y, z in points:
        pose = PoseStamped()
        pose.header.frame_id = frame_id
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = map(float, (x, y, z))
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


class FakePlanner:
    """Publishes /planned_path and the fixture world's /occupancy_map (unless `with_map` is
    false), and records what the trajectory node publishes."""

    def __init__(self, ros_context, ros_executor, with_map=True):
        self.node = rclpy.create_node('fake_planner', context=ros_context)
        self.executor = ros_executor
        self.map_pub = self.node.create_publisher(OccupancyMapMsg, names.OCCUPANCY_MAP, LATCHED)
        if with_map:
            self.map_pub.publish(occupancy_map_to_msg(MAP, 0, source=str(BLOCK_FIELD)))
        self.vehicle_pub = self.node.create_publisher(String, names.VEHICLE_DESCRIPTION, LATCHED)
        self.path_pub = self.node.create_publisher(Path, names.PLANNED_PATH, LATCHED)
        self.clock_pub = self.node.create_publisher(Clock, names.CLOCK, 10)
        self.trajectories, self.paths, self.statuses = [], [], []
        for msg_type, topic, sink in ((PolynomialTrajectory, names.TRAJECTORY, self.trajectories),
                                      (Path, names.TRAJECTORY_PATH, self.paths),
                                      (TrajectoryStatus, names.TRAJECTORY_STATUS, self.statuses)):
            self.node.create_subscription(msg_type, topic, sink.append, LATCHED)
        ros_executor.add_node(self.node)

    def wait(self, predicate, timeout_s=10.0):
        return spin_until(self.executor, predicate, timeout_s)

    def answers(self) -> int:
        return sum(s.state in ANSWERS for s in self.statuses)

    def send(self, msg):
        """Publish a path and wait for the status that answers it (SUCCEEDED or FAILED)."""
        done = self.answers()
        self.path_pub.publish(msg)
        assert self.wait(lambda: self.answers() > done)
        return self.statuses[-1]


def start_node(ros_context, ros_executor, *parameters):
    node = TrajectoryNode(context=ros_context, parameter_overrides=list(parameters))
    ros_executor.add_node(node)
    return node


@pytest.fixture
def planner(ros_context, ros_executor):
    return FakePlanner(ros_context, ros_executor)


def test_idle_then_a_trajectory_for_a_path(ros_context, ros_executor, planner):
    node = start_node(ros_context, ros_executor)
    assert planner.wait(lambda: planner.statuses)
    assert planner.statuses[0].state == TrajectoryStatus.IDLE
    assert planner.wait(lambda: node.occupancy_map is not None)
    assert node.occupancy_map.occupied.tolist() == MAP.occupied.tolist()
    assert planner.wait(lambda: planner.path_pub.get_subscription_count() > 0)
    before = stamp_to_seconds(node.get_clock().now().to_msg())
    status = planner.send(path_msg(WAYPOINTS))
    assert status.state == TrajectoryStatus.SUCCEEDED, status.message
    # (BUILDING, published just before, is usually overwritten in the depth-1 latched queue.)
    assert planner.wait(lambda: planner.trajectories and planner.paths)
    msg = planner.trajectories[-1]
    assert msg.header.frame_id == 'map' and msg.order == 7
    start = stamp_to_seconds(msg.header.stamp)
    # The start lies start_delay_s (0.5 s) after the build, on the node's clock.
    assert before + 0.5 <= start <= stamp_to_seconds(node.get_clock().now().to_msg()) + 0.5
    trajectory = trajectory_from_msg(msg)
    positions = trajectory.evaluate(trajectory.breakpoints)[:, :3]
    for point in WAYPOINTS:
        assert np.linalg.norm(positions - point, axis=1).min() < 1e-9
    assert status.num_waypoints == trajectory.num_segments + 1
    assert status.total_time_s == pytest.approx(trajectory.duration)
    np.testing.assert_allclose(status.segment_times_s, trajectory.segment_durations)
    assert status.cost_mean > 0 and status.iterations > 0 and status.time_scale >= 1.0
    dense = planner.paths[-1]
    assert len(dense.poses) > 50 and stamp_to_seconds(dense.poses[0].header.stamp) == start
    end = dense.poses[-1].pose.position
    assert (end.x, end.y, end.z) == pytest.approx(WAYPOINTS[-1])


@pytest.mark.parametrize('msg, code', [
    (path_msg([WAYPOINTS[0], WAYPOINTS[0], WAYPOINTS[1]]), TrajectoryStatus.ERROR_INVALID_PATH),
    (path_msg(WAYPOINTS, frame_id='odom'), TrajectoryStatus.ERROR_INVALID_PATH),
    (path_msg([(0.4, 0.4, 1.0), (float('nan'), 1.0, 1.0)]),
     TrajectoryStatus.ERROR_INVALID_PATH),
    (path_msg([WAYPOINTS[0], WAYPOINTS[-1]]), TrajectoryStatus.ERROR_COLLISION),
])
def test_a_bad_path_fails_publishes_nothing_and_the_node_lives_on(
        ros_context, ros_executor, planner, msg, code):
    node = start_node(ros_context, ros_executor)
    assert planner.wait(lambda: planner.path_pub.get_subscription_count() > 0
                        and node.occupancy_map is not None)
    status = planner.send(msg)
    assert (status.state, status.error_code) == (TrajectoryStatus.FAILED, code)
    assert status.message
    assert not planner.trajectories and not planner.paths
    assert planner.send(path_msg(WAYPOINTS)).state == TrajectoryStatus.SUCCEEDED
    assert planner.wait(lambda: planner.trajectories)


def test_the_start_stamp_is_sim_time(ros_context, ros_executor, planner):
    node = start_node(ros_context, ros_executor, Parameter('use_sim_time', value=True),
                      Parameter('start_delay_s', value=1.25))
    assert planner.wait(lambda: node.count_publishers(names.CLOCK) > 0
                        and planner.path_pub.get_subscription_count() > 0
                        and node.occupancy_map is not None)
    clock = Clock()
    clock.clock.sec = 100
    assert planner.wait(lambda: (planner.clock_pub.publish(clock)
                                 or node.get_clock().now().nanoseconds == 100_000_000_000))
    assert planner.send(path_msg(WAYPOINTS)).state == TrajectoryStatus.SUCCEEDED
    assert planner.wait(lambda: planner.trajectories)
    assert stamp_to_seconds(planner.trajectories[-1].header.stamp) == pytest.approx(101.25)


def test_a_late_subscriber_gets_the_latched_results(ros_context, ros_executor, planner):
    node = start_node(ros_context, ros_executor)
    assert planner.wait(lambda: planner.path_pub.get_subscription_count() > 0
                        and node.occupancy_map is not None)
    assert planner.send(path_msg(WAYPOINTS)).state == TrajectoryStatus.SUCCEEDED
    late = rclpy.create_node('late_listener', context=ros_context)
    received = []
    late.create_subscription(PolynomialTrajectory, names.TRAJECTORY, received.append, LATCHED)
    ros_executor.add_node(late)
    assert planner.wait(lambda: received)


def test_bad_parameters_are_refused_at_start_up(ros_context):
    with pytest.raises(ParameterError, match='solver'):
        TrajectoryNode(context=ros_context,
                       parameter_overrides=[Parameter('solver', value='cvxopt')])
    with pytest.raises(ConfigError, match='vehicle.yaml'):
        TrajectoryNode(context=ros_context,
                       parameter_overrides=[Parameter('vehicle', value='/no/vehicle.yaml')])


def test_a_path_before_the_planners_map_waits_for_it_and_is_built_when_it_comes(
        ros_context, ros_executor):
    """A restarted node may get the latched /planned_path before the latched map."""
    planner = FakePlanner(ros_context, ros_executor, with_map=False)
    node = start_node(ros_context, ros_executor, Parameter('recovery_wait_s', value=0.0))
    assert planner.wait(lambda: planner.path_pub.get_subscription_count() > 0)
    # No IDLE before the map: quad-fly waits for a status before it sends the first goal.
    assert not planner.statuses
    planner.path_pub.publish(path_msg(WAYPOINTS))
    assert planner.wait(lambda: node.vehicles[None].held_path is not None)
    assert not planner.statuses and not planner.trajectories, 'built without the map'
    planner.map_pub.publish(occupancy_map_to_msg(MAP, 0))
    assert planner.wait(lambda: planner.answers() > 0)
    assert planner.statuses[-1].state == TrajectoryStatus.SUCCEEDED and planner.trajectories


def test_without_the_planners_map_a_path_fails_after_map_wait_s(ros_context, ros_executor):
    planner = FakePlanner(ros_context, ros_executor, with_map=False)
    start_node(ros_context, ros_executor, Parameter('recovery_wait_s', value=0.0),
               Parameter('map_wait_s', value=0.3))
    assert planner.wait(lambda: planner.path_pub.get_subscription_count() > 0)
    status = planner.send(path_msg(WAYPOINTS))
    assert (status.state, status.error_code) == (TrajectoryStatus.FAILED,
                                                 TrajectoryStatus.ERROR_NO_MAP)
    assert names.OCCUPANCY_MAP in status.message and not planner.trajectories
    planner.map_pub.publish(occupancy_map_to_msg(MAP, 0))
    assert planner.wait(lambda: planner.statuses[-1].state == TrajectoryStatus.IDLE)
    assert planner.send(path_msg(WAYPOINTS)).state == TrajectoryStatus.SUCCEEDED


def test_without_the_collision_check_no_map_is_needed(ros_context, ros_executor):
    planner = FakePlanner(ros_context, ros_executor, with_map=False)
    node = start_node(ros_context, ros_executor, Parameter('collision_check', value=False))
    assert planner.wait(lambda: planner.path_pub.get_subscription_count() > 0)
    # The straight line crosses blocks: unchecked, it is smoothed anyway.
    assert planner.send(path_msg([WAYPOINTS[0], WAYPOINTS[-1]])).state == \
        TrajectoryStatus.SUCCEEDED
    assert node.occupancy_map is None


def test_a_simulator_flying_another_vehicle_fails_every_build(ros_context, ros_executor,
                                                              planner):
    node = start_node(ros_context, ros_executor)
    planner.vehicle_pub.publish(String(data=load_vehicle('crazyflie').description))
    assert planner.wait(lambda: node.vehicle_check.received and node.occupancy_map is not None)
    status = planner.send(path_msg(WAYPOINTS))
    assert (status.state, status.error_code) == (TrajectoryStatus.FAILED,
                                                 TrajectoryStatus.ERROR_VEHICLE_MISMATCH)
    assert 'rotor_layout' in status.message and not planner.trajectories
    planner.vehicle_pub.publish(String(data=load_vehicle('meam620').description))
    assert planner.wait(lambda: not node.vehicle_check.problem)
    assert planner.send(path_msg(WAYPOINTS)).state == TrajectoryStatus.SUCCEEDED


def stamped(msg, stamp_ns: int):
    msg.header.stamp = nanoseconds_to_stamp(stamp_ns)
    return msg


def derivatives_at(trajectory, t: float) -> np.ndarray:
    """(4, 3) position, velocity, acceleration and jerk at time t [s] of a trajectory."""
    return np.array([trajectory.evaluate(t, order)[:3] for order in range(4)])


def test_replans_continue_the_trajectory_in_force_at_their_switch_time(
        ros_context, ros_executor, planner):
    node = start_node(ros_context, ros_executor)
    assert planner.wait(lambda: planner.path_pub.get_subscription_count() > 0
                        and node.occupancy_map is not None)
    assert planner.send(path_msg(WAYPOINTS)).state == TrajectoryStatus.SUCCEEDED
    assert planner.wait(lambda: planner.trajectories)
    first_ns = stamp_to_nanoseconds(planner.trajectories[-1].header.stamp)
    first = trajectory_from_msg(planner.trajectories[-1])
    # A new goal taking over 2 s into the first trajectory, in the future of the node's clock:
    # its first waypoint is where the planner saw the reference; the build starts at the
    # reference itself, with its velocity, acceleration and jerk.
    switch_ns = first_ns + 2_000_000_000
    status = planner.send(stamped(path_msg([(1.5, 1.0, 1.5), (2.75, 1.95, 2.45)]), switch_ns))
    assert status.state == TrajectoryStatus.SUCCEEDED, status.message
    assert status.kind == TrajectoryStatus.KIND_PLAN
    assert stamp_to_nanoseconds(status.switch_time) == switch_ns
    assert planner.wait(lambda: len(planner.trajectories) == 2)
    second = trajectory_from_msg(planner.trajectories[-1])
    assert stamp_to_nanoseconds(planner.trajectories[-1].header.stamp) == switch_ns
    np.testing.assert_allclose(derivatives_at(second, 0.0), derivatives_at(first, 2.0),
                               atol=1e-9)
    np.testing.assert_allclose(second.evaluate(second.duration)[:3], (2.75, 1.95, 2.45))
    # An empty path: brake along the trajectory in force, from its reference, to rest.
    stop_ns = switch_ns + 1_000_000_000
    status = planner.send(stamped(path_msg([]), stop_ns))
    assert (status.state, status.kind) == (TrajectoryStatus.SUCCEEDED,
                                           TrajectoryStatus.KIND_STOP), status.message
    assert planner.wait(lambda: len(planner.trajectories) == 3)
    stop = trajectory_from_msg(planner.trajectories[-1])
    np.testing.assert_allclose(derivatives_at(stop, 0.0), derivatives_at(second, 1.0),
                               atol=1e-9)
    np.testing.assert_allclose(derivatives_at(stop, stop.duration)[1:], 0.0, atol=1e-9)
    # A goal where the reference is: hold there.
    hold_ns = stop_ns + 2_000_000_000
    here = stop.evaluate(stop.duration)[:3]
    status = planner.send(stamped(path_msg([here, here]), hold_ns))
    assert (status.state, status.kind) == (TrajectoryStatus.SUCCEEDED,
                                           TrajectoryStatus.KIND_HOLD), status.message


def test_a_path_ready_after_its_switch_time_is_late_while_moving_not_at_rest(
        ros_context, ros_executor, planner):
    node = start_node(ros_context, ros_executor)
    assert planner.wait(lambda: planner.path_pub.get_subscription_count() > 0
                        and node.occupancy_map is not None)
    # At rest (nothing in force): the controller starts a late trajectory on arrival.
    past_ns = node.get_clock().now().nanoseconds - 1_000_000_000
    status = planner.send(stamped(path_msg(WAYPOINTS), past_ns))
    assert status.state == TrajectoryStatus.SUCCEEDED, status.message
    assert planner.wait(lambda: planner.trajectories)
    # Once that one flies, a replan for a switch time already past is late: nothing is sent.
    past_ns = node.get_clock().now().nanoseconds - 50_000_000
    status = planner.send(stamped(path_msg([(0.5, 0.5, 1.0), (1.35, 0.65, 1.25)]), past_ns))
    assert (status.state, status.error_code) == (TrajectoryStatus.FAILED,
                                                 TrajectoryStatus.ERROR_LATE)
    assert stamp_to_nanoseconds(status.switch_time) == past_ns and 'after its switch' in \
        status.message
    assert len(planner.trajectories) == 1


def test_world_updates_reach_the_map_the_paths_are_checked_against(
        ros_context, ros_executor, planner):
    node = start_node(ros_context, ros_executor)
    updates = planner.node.create_publisher(WorldUpdate, names.WORLD_UPDATES, STREAM)
    assert planner.wait(lambda: node.occupancy_map is not None
                        and updates.get_subscription_count() > 0)
    # On the straight segment from the 3rd to the 4th waypoint.
    x, y, z = np.mean([WAYPOINTS[2], WAYPOINTS[3]], axis=0)
    rock = Block(extents=np.array([x - 0.1, x + 0.1, y - 0.1, y + 0.1, z - 0.1, z + 0.1]),
                 name='rock')
    now_ns = node.get_clock().now().nanoseconds
    updates.publish(world_update_to_msg(WorldUpdateCore(now_ns, add_blocks=(rock,))))
    assert planner.wait(lambda: node.map_version == 1)
    assert node.occupancy_map.is_occupied([(x, y, z)])[0]
    status = planner.send(path_msg(WAYPOINTS))
    assert (status.state, status.error_code) == (TrajectoryStatus.FAILED,
                                                 TrajectoryStatus.ERROR_COLLISION)
    updates.publish(world_update_to_msg(WorldUpdateCore(now_ns + 1, remove_blocks=('rock',))))
    assert planner.wait(lambda: node.map_version == 2)
    assert planner.send(path_msg(WAYPOINTS)).state == TrajectoryStatus.SUCCEEDED


def test_a_restarted_node_does_not_build_again_the_latched_path_its_predecessor_answered(
        ros_context, ros_executor, planner):
    """quad-fly restarts a trajectory server that died: the planner's latched /planned_path
    reaches the new one, which builds it only if the controller's latched status does not name
    its switch time (the trajectory would be sent twice, and dropped as late)."""
    from quad_msgs.msg import ControlStatus
    answered_ns, new_ns = 1_000_000_000, 2_000_000_000
    controller = planner.node.create_publisher(ControlStatus, names.CONTROL_STATUS, LATCHED)
    controller.publish(ControlStatus(accepted_stamp=nanoseconds_to_stamp(answered_ns),
                                     trajectory_stamp=nanoseconds_to_stamp(answered_ns)))
    old = path_msg(WAYPOINTS)
    old.header.stamp = nanoseconds_to_stamp(answered_ns)
    planner.path_pub.publish(old)  # latched before the node starts, as after a death
    node = start_node(ros_context, ros_executor)
    assert planner.wait(lambda: node._controller_heard and node.occupancy_map is not None)
    planner.wait(lambda: False, timeout_s=1.5)  # longer than recovery_wait_s
    assert planner.trajectories == [] and planner.answers() == 0, 'built again'
    new = path_msg(WAYPOINTS)
    new.header.stamp = nanoseconds_to_stamp(new_ns)
    status = planner.send(new)
    assert status.state == TrajectoryStatus.SUCCEEDED, status.message
    assert stamp_to_nanoseconds(planner.trajectories[-1].header.stamp) == new_ns


def test_a_path_waits_at_most_recovery_wait_s_for_a_controller(ros_context, ros_executor,
                                                               planner):
    planner.path_pub.publish(path_msg(WAYPOINTS))
    node = start_node(ros_context, ros_executor, Parameter('recovery_wait_s', value=0.3))
    assert planner.wait(lambda: planner.answers() > 0)
    assert planner.statuses[-1].state == TrajectoryStatus.SUCCEEDED
    assert not node._controller_heard
