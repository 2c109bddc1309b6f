"""One quad_planner node serving a swarm (a world with vehicles) on a private rclpy Context: each
vehicle's goal, odometry, paths and statuses on its own namespace, one map; a goal replans its
vehicle alone and a world update replans exactly the vehicles whose trajectories in force it
blocks."""
# Tolerances: a replan starts at the reference's position at the switch time, evaluated from the
# same float64 coefficients on both sides of a message: atol 1e-9 m (tests/quad_planner/
# test_node.py explains it).
import json

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from quad_msgs.msg import PlannerStatus, PolynomialTrajectory, WorldUpdate
from rclpy.parameter import Parameter

from quad_common import names
from quad_common.qos import LATCHED, STREAM
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import trajectory_to_msg
from quad_common.world_updates import world_update_to_msg
from quad_model.schedule import ScheduledTrajectory
from quad_planner.conversions import path_from_msg
from quad_planner.node import PlannerNode
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_world.updates import WorldUpdate as WorldUpdateCore
from quad_world.world import Block
from tests.fixtures import BLOCK_FIELD
from tests.ros_helpers import spin_until

pytestmark = pytest.mark.ros
TIMEOUT_S = 15.0
# Free starts and goals of the fixture world, one per vehicle.
STARTS = {'cf1': (0.4, 0.4, 1.0), 'cf2': (0.4, 4.6, 1.0), 'cf3': (4.6, 0.4, 1.0)}
GOALS = {'cf1': (4.6, 4.6, 2.5), 'cf2': (4.6, 4.6, 1.0), 'cf3': (4.6, 4.6, 4.0)}
ANSWERS = (PlannerStatus.SUCCEEDED, PlannerStatus.FAILED, PlannerStatus.BLOCKED,
           PlannerStatus.UPDATED)


class VehicleProbe:
    """The rest of the graph for one vehicle: its sim's odometry, its goals and its trajectory
    server's /trajectory, under its namespace; records the planner's answers there."""

    def __init__(self, node, vehicle):
        def topic(name):
            return names.vehicle_topic(vehicle, name)
        self.vehicle, self.statuses, self.paths = vehicle, [], []
        node.create_subscription(PlannerStatus, topic(names.PLANNER_STATUS),
                                 self.statuses.append, LATCHED)
        node.create_subscription(Path, topic(names.PLANNED_PATH), self.paths.append, LATCHED)
        self.goals = node.create_publisher(PoseStamped, topic(names.GOAL_POSE), STREAM)
        self.trajectories = node.create_publisher(PolynomialTrajectory, topic(names.TRAJECTORY),
                                                  LATCHED)
        odometry = node.create_publisher(Odometry, topic(names.ODOM), STREAM)
        msg = Odometry()
        msg.header.frame_id = 'map'
        msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = \
            STARTS[vehicle]
        msg.pose.pose.orientation.w = 1.0
        node.create_timer(0.01, lambda: odometry.publish(msg))

    def send_goal(self, goal) -> int:
        count = len(self.statuses)
        msg = PoseStamped()
        msg.header.frame_id = 'map'
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = goal
        self.goals.publish(msg)
        return count

    def answer(self, count: int):
        return next((s for s in self.statuses[count:] if s.state in ANSWERS), None)

    def fly(self, path_msg) -> ScheduledTrajectory:
        """Smooth the planner's path as the trajectory server would and put it in force."""
        stamp_ns = stamp_to_nanoseconds(path_msg.header.stamp)
        trajectory = build_trajectory(path_from_msg(path_msg),
                                      TrajectoryConfig(time_budget_s=1e9)).trajectory
        self.trajectories.publish(trajectory_to_msg(trajectory, nanoseconds_to_stamp(stamp_ns)))
        return ScheduledTrajectory(trajectory, stamp_ns * 1e-9, stamp_ns)


@pytest.fixture
def swarm(ros_context, ros_executor, tmp_path):
    world = json.loads(BLOCK_FIELD.read_text())
    del world['start'], world['goal']
    world['vehicles'] = [{'name': name, 'start': list(start), 'goal': list(GOALS[name])}
                         for name, start in STARTS.items()]
    world_file = tmp_path / 'swarm.json'
    world_file.write_text(json.dumps(world))
    planner = PlannerNode(context=ros_context, parameter_overrides=[
        Parameter('world_file', value=str(world_file))])
    ros_executor.add_node(planner)
    node = rclpy.create_node('swarm_probe', context=ros_context)
    ros_executor.add_node(node)
    probes = {vehicle: VehicleProbe(node, vehicle) for vehicle in STARTS}
    updates = node.create_publisher(WorldUpdate, names.WORLD_UPDATES, STREAM)
    global_paths = []
    node.create_subscription(Path, names.PLANNED_PATH, global_paths.append, LATCHED)

    def ready():
        return all(p.goals.get_subscription_count() and p.statuses for p in probes.values())
    assert spin_until(ros_executor, ready, TIMEOUT_S)
    return planner, probes, updates, global_paths


def test_each_goal_replans_its_vehicle_alone_on_its_namespace(swarm, ros_executor):
    planner, probes, _, global_paths = swarm
    assert set(planner.vehicles) == set(STARTS)
    assert all(p.statuses[0].state == PlannerStatus.IDLE for p in probes.values())
    cf2 = probes['cf2']
    count = cf2.send_goal(GOALS['cf2'])
    assert spin_until(ros_executor, lambda: cf2.answer(count) and cf2.paths, TIMEOUT_S)
    done = cf2.answer(count)
    assert done.state == PlannerStatus.SUCCEEDED, done.message
    # Planned from cf2's own odometry, to its goal, on its topics only.
    assert (done.start.x, done.start.y, done.start.z) == STARTS['cf2']
    waypoints = path_from_msg(cf2.paths[-1])
    np.testing.assert_allclose(waypoints[[0, -1]], [STARTS['cf2'], GOALS['cf2']])
    for _ in range(20):
        ros_executor.spin_once(timeout_sec=0.01)
    assert not probes['cf1'].paths and not probes['cf3'].paths and not global_paths
    assert [s.state for s in probes['cf1'].statuses] == [PlannerStatus.IDLE]
    # A bad goal for cf1 is cf1's failure; cf2's plan stands.
    count = probes['cf1'].send_goal((9.0, 1.0, 1.0))
    assert spin_until(ros_executor, lambda: probes['cf1'].answer(count), TIMEOUT_S)
    assert probes['cf1'].answer(count).error_code == PlannerStatus.ERROR_GOAL_OUT_OF_BOUNDS
    assert planner.vehicles['cf2'].goal.tolist() == list(GOALS['cf2'])
    assert planner.vehicles['cf1'].goal is None


def test_a_world_update_replans_the_vehicles_it_blocks_and_no_other(swarm, ros_executor):
    planner, probes, updates, _ = swarm
    flown = {}
    for vehicle in ('cf1', 'cf2'):
        probe = probes[vehicle]
        count = probe.send_goal(GOALS[vehicle])
        assert spin_until(ros_executor, lambda: probe.answer(count) and probe.paths, TIMEOUT_S)
        flown[vehicle] = probe.fly(probe.paths[-1])
    assert spin_until(ros_executor, lambda: all(
        planner.vehicles[v].flown.schedule.latest is not None for v in flown), TIMEOUT_S)
    counts = {vehicle: len(probe.statuses) for vehicle, probe in probes.items()}
    paths = {vehicle: len(probe.paths) for vehicle, probe in probes.items()}
    # A rock on the rest of cf1's trajectory only (cf2 flies the y = 4.6 side, far from it).
    cf1 = flown['cf1']
    ahead = cf1.reference_at(cf1.start_time + 0.7 * cf1.trajectory.duration).position
    box = [v for c in ahead for v in (c - 0.1, c + 0.1)]
    assert planner.live.first_collision(planner.vehicles['cf2'].flown.schedule, 0.0) is None
    updates.publish(world_update_to_msg(WorldUpdateCore(0, (
        Block(extents=np.array(box), name='rock'),), ())))
    assert spin_until(ros_executor, lambda: all(
        probe.answer(counts[v]) for v, probe in probes.items()), TIMEOUT_S)
    replan = probes['cf1'].answer(counts['cf1'])
    assert (replan.state, replan.trigger) == (PlannerStatus.SUCCEEDED, PlannerStatus.TRIGGER_MAP)
    assert spin_until(ros_executor, lambda: len(probes['cf1'].paths) > paths['cf1'], TIMEOUT_S)
    switch_ns = stamp_to_nanoseconds(replan.switch_time)
    np.testing.assert_allclose(path_from_msg(probes['cf1'].paths[-1])[0],
                               cf1.reference_at(switch_ns * 1e-9).position, atol=1e-9)
    for vehicle in ('cf2', 'cf3'):
        answer = probes[vehicle].answer(counts[vehicle])
        assert (answer.state, answer.world_version) == (PlannerStatus.UPDATED, 1), answer.message
        assert len(probes[vehicle].paths) == paths[vehicle]
