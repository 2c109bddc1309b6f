"""The quad_planner node on a private rclpy Context: goals in, a latched Path and a status out;
bad goals get a failure status and the node keeps serving."""
# Tolerances: a replan starts at the reference's position at the switch time, evaluated from the
# same float64 coefficients on both sides of a message: atol 1e-9 m, far above the ~1e-13 m of
# rounding and far below a wrong switch time's millimetres.
import math

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from nav_msgs.srv import GetPlan
from quad_msgs.msg import (ControlStatus, PlannerStatus, PolynomialTrajectory, TrajectoryStatus,
                           WorldUpdate)
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import MarkerArray

from quad_common import names
from quad_common.parameters import ParameterError
from quad_common.qos import LATCHED, STREAM
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import trajectory_to_msg
from quad_common.world_updates import world_update_to_msg
from quad_config.fields import ConfigError
from quad_model.schedule import ScheduledTrajectory
from quad_planner.conversions import path_from_msg
from quad_planner.node import PlannerNode
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_world.updates import WorldUpdate as WorldUpdate_
from quad_world.world import Block, load_world
from tests.fixtures import BLOCK_FIELD
from tests.ros_helpers import spin_until

pytestmark = pytest.mark.ros
WORLD = load_world(BLOCK_FIELD)
TIMEOUT_S = 15.0


class Probe:
    """The test's side of the graph: publishes odometry and goals, records what comes back."""

    def __init__(self, context, executor):
        self.node = rclpy.create_node('planner_probe', context=context)
        executor.add_node(self.node)
        self.executor = executor
        self.statuses, self.paths, self.grid_paths, self.markers = [], [], [], []
        self.node.create_subscription(PlannerStatus, names.PLANNER_STATUS,
                                      self.statuses.append, LATCHED)
        self.node.create_subscription(Path, names.PLANNED_PATH, self.paths.append, LATCHED)
        self.node.create_subscription(Path, names.GRID_PATH, self.grid_paths.append, LATCHED)
        self.node.create_subscription(MarkerArray, names.WORLD_MARKERS, self.markers.append,
                                      LATCHED)
        self.odometry = self.node.create_publisher(Odometry, names.ODOM, STREAM)
        self.goals = self.node.create_publisher(PoseStamped, names.GOAL_POSE, STREAM)

    def spin_until(self, predicate):
        assert spin_until(self.executor, predicate, TIMEOUT_S)

    def connect(self):
        self.spin_until(lambda: self.goals.get_subscription_count() > 0
                        and self.statuses and self.markers)

    def stream_odometry(self, position, frame='map'):
        """Publish odometry at `position` at 100 Hz from now on, as a simulator would."""
        msg = Odometry()
        msg.header.frame_id = frame
        msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = position
        msg.pose.pose.orientation.w = 1.0
        self.node.create_timer(0.01, lambda: self.odometry.publish(msg))

    def request(self, goal, frame='map'):
        """Publish a goal; return the terminal status it got."""
        count = len(self.statuses)
        msg = PoseStamped()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = goal
        msg.pose.orientation.w = 1.0
        self.goals.publish(msg)
        return self.next_status(count, (PlannerStatus.SUCCEEDED, PlannerStatus.FAILED))

    def next_status(self, count: int, states=(PlannerStatus.SUCCEEDED,)):
        """The first status after the first `count` in one of `states` (spun for)."""
        self.spin_until(lambda: any(s.state in states for s in self.statuses[count:]))
        return next(s for s in self.statuses[count:] if s.state in states)


@pytest.fixture
def planner(ros_context, ros_executor):
    node = PlannerNode(context=ros_context, parameter_overrides=[
        Parameter('world_file', value=str(BLOCK_FIELD)),
        Parameter('odometry_timeout_s', value=0.5)])
    ros_executor.add_node(node)
    return node


def test_goal_gives_a_latched_path_and_status(planner, ros_context, ros_executor):
    probe = Probe(ros_context, ros_executor)
    probe.connect()
    idle = probe.statuses[0]
    assert idle.state == PlannerStatus.IDLE and idle.map_time_s > 0
    assert len(probe.markers[-1].markers) == len(WORLD.blocks) + 2

    failed = probe.request(WORLD.goal)
    assert failed.error_code == PlannerStatus.ERROR_NO_ODOMETRY and not probe.paths

    assert 'no /odom within 0.5 s' in failed.message
    probe.stream_odometry(WORLD.start)
    done = probe.request(WORLD.goal)
    assert done.state == PlannerStatus.SUCCEEDED, done.message
    assert done.error_code == PlannerStatus.ERROR_NONE
    assert (done.start.x, done.start.y, done.start.z) == tuple(WORLD.start)
    assert 0 < done.waypoints_length_m <= done.path_length_m
    assert done.search_time_s > 0 and done.expanded_nodes > 0
    probe.spin_until(lambda: probe.paths)
    path = probe.paths[-1]
    assert path.header.frame_id == 'map' and len(path.poses) == done.num_waypoints
    waypoints = path_from_msg(path)
    np.testing.assert_allclose(waypoints[0], WORLD.start)
    np.testing.assert_allclose(waypoints[-1], WORLD.goal)
    probe.spin_until(lambda: probe.grid_paths)
    grid = path_from_msg(probe.grid_paths[-1])
    assert len(grid) >= done.num_path_cells >= len(waypoints)
    np.testing.assert_allclose(grid[[0, -1]], waypoints[[0, -1]])

    # A late joiner still gets the path: /planned_path is latched.
    late = []
    probe.node.create_subscription(Path, names.PLANNED_PATH, late.append, LATCHED)
    probe.spin_until(lambda: late)
    np.testing.assert_allclose(path_from_msg(late[0]), waypoints)


@pytest.mark.parametrize('goal, frame, code', [
    ((math.nan, 1.0, 1.0), 'map', PlannerStatus.ERROR_INVALID_GOAL),
    ((4.6, 4.6, 2.5), 'base_link', PlannerStatus.ERROR_INVALID_GOAL),
    ((9.0, 1.0, 1.0), 'map', PlannerStatus.ERROR_GOAL_OUT_OF_BOUNDS),
    ((1.0, 1.2, 1.0), 'map', PlannerStatus.ERROR_GOAL_OCCUPIED),
])
def test_bad_goal_fails_and_the_node_keeps_planning(planner, ros_context, ros_executor, goal,
                                                    frame, code):
    probe = Probe(ros_context, ros_executor)
    probe.connect()
    probe.stream_odometry(WORLD.start)
    failed = probe.request(goal, frame)
    assert failed.state == PlannerStatus.FAILED and failed.error_code == code, failed.message
    assert failed.message
    assert not probe.paths
    done = probe.request(WORLD.goal)
    assert done.state == PlannerStatus.SUCCEEDED


def test_odometry_in_another_frame_is_not_a_start(planner, ros_context, ros_executor):
    probe = Probe(ros_context, ros_executor)
    probe.connect()
    probe.stream_odometry(WORLD.start, frame='odom')
    failed = probe.request(WORLD.goal)
    assert failed.error_code == PlannerStatus.ERROR_NO_ODOMETRY and "'odom'" in failed.message


def test_odometry_is_listened_to_only_while_a_goal_waits(planner, ros_context, ros_executor):
    probe = Probe(ros_context, ros_executor)
    probe.connect()
    probe.stream_odometry(WORLD.start)
    probe.spin_until(lambda: True)
    assert probe.odometry.get_subscription_count() == 0
    assert probe.request(WORLD.goal).state == PlannerStatus.SUCCEEDED
    probe.spin_until(lambda: probe.odometry.get_subscription_count() == 0)


def test_get_plan_service(planner, ros_context, ros_executor):
    probe = Probe(ros_context, ros_executor)
    client = probe.node.create_client(GetPlan, '/quad_planner/plan')
    probe.spin_until(client.service_is_ready)

    def call(start, goal, frame='map'):
        request = GetPlan.Request()
        for pose, point in ((request.start, start), (request.goal, goal)):
            pose.header.frame_id = frame
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = point
        future = client.call_async(request)
        probe.spin_until(future.done)
        return future.result().plan

    plan = call([0.4, 0.4, 1.0], [0.4, 4.6, 1.0])
    points = path_from_msg(plan)
    assert plan.header.frame_id == 'map' and len(points) >= 2
    np.testing.assert_allclose(points[[0, -1]], [[0.4, 0.4, 1.0], [0.4, 4.6, 1.0]])
    probe.spin_until(lambda: probe.statuses
                     and probe.statuses[-1].state == PlannerStatus.SUCCEEDED)
    assert not probe.paths, 'a service answer is not published on /planned_path'
    assert not call([0.4, 0.4, 1.0], [1.0, 1.2, 1.0]).poses
    probe.spin_until(lambda: probe.statuses[-1].error_code == PlannerStatus.ERROR_GOAL_OCCUPIED)


def test_path_is_stamped_with_sim_time(ros_context, ros_executor):
    planner = PlannerNode(context=ros_context, parameter_overrides=[
        Parameter('world_file', value=str(BLOCK_FIELD)), Parameter('use_sim_time', value=True)])
    ros_executor.add_node(planner)
    probe = Probe(ros_context, ros_executor)
    clock = probe.node.create_publisher(Clock, names.CLOCK, 10)
    probe.connect()
    probe.spin_until(lambda: clock.get_subscription_count() > 0)
    clock.publish(Clock(clock=rclpy.time.Time(seconds=42).to_msg()))
    probe.spin_until(lambda: planner.get_clock().now().nanoseconds == 42_000_000_000)
    probe.stream_odometry(WORLD.start)
    assert probe.request(WORLD.goal).header.stamp.sec == 42
    probe.spin_until(lambda: probe.paths)
    assert probe.paths[-1].header.stamp.sec == 42


@pytest.mark.parametrize('overrides, error, words', [
    ([], ConfigError, 'world_file: required'),
    ([Parameter('world_file', value='/nonexistent/world.json')], ConfigError, 'cannot read'),
    ([Parameter('world_file', value=str(BLOCK_FIELD)), Parameter('pruning', value='spline')],
     ParameterError, 'pruning'),
    ([Parameter('world_file', value=str(BLOCK_FIELD)), Parameter('resolution', value=1e-4)],
     ConfigError, 'voxels'),
])
def test_bad_parameters_are_rejected_at_start_up(ros_context, overrides, error, words):
    with pytest.raises(error, match=words):
        PlannerNode(context=ros_context, parameter_overrides=overrides)


class Graph(Probe):
    """The probe playing the rest of the graph as well: the trajectory server's /trajectory and
    status, and /world_updates."""

    def __init__(self, context, executor):
        super().__init__(context, executor)
        self.trajectories = self.node.create_publisher(PolynomialTrajectory, names.TRAJECTORY,
                                                       LATCHED)
        self.trajectory_status = self.node.create_publisher(
            TrajectoryStatus, names.TRAJECTORY_STATUS, LATCHED)
        self.updates = self.node.create_publisher(WorldUpdate, names.WORLD_UPDATES, STREAM)
        self.control_status = self.node.create_publisher(ControlStatus, names.CONTROL_STATUS,
                                                         LATCHED)

    def fly(self, path_msg):
        """Smooth the planner's path as the trajectory server would and put it in force."""
        stamp_ns = stamp_to_nanoseconds(path_msg.header.stamp)
        waypoints = path_from_msg(path_msg)
        trajectory = build_trajectory(waypoints, TrajectoryConfig(time_budget_s=1e9)).trajectory
        self.trajectories.publish(trajectory_to_msg(trajectory, nanoseconds_to_stamp(stamp_ns)))
        return ScheduledTrajectory(trajectory, stamp_ns * 1e-9, stamp_ns)

    def update(self, add=(), remove=()):
        """Publish a world update; return the planner's answer (a status with a newer stamp)."""
        count = len(self.statuses)
        blocks = tuple(Block(extents=np.array(e, dtype=float), name=n) for n, e in add)
        self.updates.publish(world_update_to_msg(WorldUpdate_(0, blocks, tuple(remove))))
        return self.next_status(count, (PlannerStatus.SUCCEEDED, PlannerStatus.FAILED,
                                        PlannerStatus.BLOCKED, PlannerStatus.UPDATED))

    def report_failed(self, switch_time, error_code=TrajectoryStatus.ERROR_LATE,
                      message='ready 0.01 s after its switch time') -> int:
        """Publish the trajectory server's failure of the plan for `switch_time`; the count of
        statuses before it (for next_status)."""
        count = len(self.statuses)
        self.trajectory_status.publish(TrajectoryStatus(
            state=TrajectoryStatus.FAILED, error_code=error_code, switch_time=switch_time,
            message=message))
        return count


def flying_to_the_goal(ros_context, ros_executor):
    """(the Graph, the trajectory in force): the world's goal planned from its start and put in
    force as the trajectory server would."""
    graph = Graph(ros_context, ros_executor)
    graph.connect()
    graph.stream_odometry(WORLD.start)
    assert graph.request(WORLD.goal).state == PlannerStatus.SUCCEEDED
    graph.spin_until(lambda: graph.paths)
    return graph, graph.fly(graph.paths[-1])


def box_ahead(flown) -> list:
    """[m] the extents of a 0.2 m cube on the trajectory in force, 70 % of the way along."""
    ahead = flown.reference_at(flown.start_time + 0.7 * flown.trajectory.duration).position
    return [v for c in ahead for v in (c - 0.1, c + 0.1)]


def test_the_world_changing_under_the_trajectory_replans_stops_and_frees(
        planner, ros_context, ros_executor):
    graph, flown = flying_to_the_goal(ros_context, ros_executor)
    graph.spin_until(lambda: graph.odometry.get_subscription_count() == 0
                     and planner.flown.schedule.latest is not None)

    far = graph.update(add=[('crate', (0.0, 0.2, 4.8, 5.0, 0.0, 0.2))])
    assert (far.state, far.world_version) == (PlannerStatus.UPDATED, 1), far.message
    # A block on the rest of the trajectory: planned again from the reference at a switch time
    # ahead, around the block.
    box = box_ahead(flown)
    count = len(graph.paths)
    replan = graph.update(add=[('rock', box)])
    assert replan.state == PlannerStatus.SUCCEEDED, replan.message
    assert (replan.trigger, replan.world_version) == (PlannerStatus.TRIGGER_MAP, 2)
    switch_ns = stamp_to_nanoseconds(replan.switch_time)
    assert switch_ns > stamp_to_nanoseconds(replan.header.stamp)
    graph.spin_until(lambda: len(graph.paths) > count)
    path = graph.paths[-1]
    assert stamp_to_nanoseconds(path.header.stamp) == switch_ns
    np.testing.assert_allclose(path_from_msg(path)[0],
                               flown.reference_at(switch_ns * 1e-9).position, atol=1e-9)
    flown = graph.fly(path)
    # A wall across the room: no path remains, so the node asks for a stop (an empty path at a
    # switch time) and says BLOCKED; a bad update changes nothing; the wall's removal frees it.
    count = len(graph.paths)
    blocked = graph.update(add=[('wall', (3.9, 4.0, 0.0, 5.0, 0.0, 5.0))])
    assert (blocked.state, blocked.error_code) == (PlannerStatus.BLOCKED,
                                                   PlannerStatus.ERROR_UNREACHABLE)
    graph.spin_until(lambda: len(graph.paths) > count)
    assert not graph.paths[-1].poses
    assert stamp_to_nanoseconds(graph.paths[-1].header.stamp) == stamp_to_nanoseconds(
        blocked.switch_time)
    bad = graph.update(remove=['no_such_block'])
    assert bad.error_code == PlannerStatus.ERROR_INVALID_UPDATE and 'no_such_block' in bad.message
    assert bad.world_version == 3
    freed = graph.update(remove=['wall'])
    assert (freed.state, freed.trigger) == (PlannerStatus.SUCCEEDED, PlannerStatus.TRIGGER_MAP)
    assert freed.world_version == 4


def test_a_plan_the_graph_reports_late_is_tried_again_with_a_longer_budget(
        planner, ros_context, ros_executor):
    graph = Graph(ros_context, ros_executor)
    graph.connect()
    graph.stream_odometry(WORLD.start)
    first = graph.request(WORLD.goal)
    assert first.state == PlannerStatus.SUCCEEDED
    retry = graph.next_status(graph.report_failed(first.switch_time))
    assert retry.trigger == PlannerStatus.TRIGGER_RETRY
    budget = [stamp_to_nanoseconds(s.switch_time) - stamp_to_nanoseconds(s.header.stamp)
              for s in (first, retry)]
    assert budget[1] > budget[0]


@pytest.mark.parametrize('first_word', ['trajectory server', 'controller'])
def test_a_retry_after_a_late_plan_starts_from_the_trajectory_still_in_force(
        planner, ros_context, ros_executor, first_word):
    # Whichever says first that the late trajectory, published already, is not flown
    # (/trajectory/status LATE or /control/status's drop), it is out of the planner's schedule
    # at once, so the retry starts where the trajectory server and the controller are.
    graph, flown = flying_to_the_goal(ros_context, ros_executor)
    graph.spin_until(lambda: planner.flown.schedule.latest is not None)
    late = graph.request((0.4, 4.6, 1.0))
    assert late.state == PlannerStatus.SUCCEEDED, late.message
    graph.spin_until(lambda: stamp_to_nanoseconds(graph.paths[-1].header.stamp)
                     == stamp_to_nanoseconds(late.switch_time))
    graph.fly(graph.paths[-1])   # published, then reported late
    graph.spin_until(lambda: planner.flown.schedule.latest.stamp_ns
                     == stamp_to_nanoseconds(late.switch_time))
    if first_word == 'controller':
        count = len(graph.statuses)
        graph.control_status.publish(ControlStatus(
            dropped_trajectories=1, last_dropped_stamp=late.switch_time, message='late'))
    else:
        count = graph.report_failed(late.switch_time, message='the controller dropped it')
    retry = graph.next_status(count)
    assert retry.trigger == PlannerStatus.TRIGGER_RETRY
    expected = flown.reference_at(stamp_to_nanoseconds(retry.switch_time) * 1e-9).position
    np.testing.assert_allclose([retry.start.x, retry.start.y, retry.start.z], expected,
                               atol=1e-9)


@pytest.mark.parametrize('error_code, planner_code', [
    (TrajectoryStatus.ERROR_LATE, PlannerStatus.ERROR_LATE),
    (TrajectoryStatus.ERROR_COLLISION, PlannerStatus.ERROR_UNREACHABLE),
], ids=['late', 'not-flyable-from-the-moving-start'])
def test_a_replan_around_a_new_obstacle_that_fails_brakes_then_plans_again(
        planner, ros_context, ros_executor, error_code, planner_code):
    graph, flown = flying_to_the_goal(ros_context, ros_executor)
    graph.spin_until(lambda: planner.flown.schedule.latest is not None)
    status = graph.update(add=[('rock', box_ahead(flown))])
    # Failed once (late, or not flyable from where the vehicle is): a later switch would fly
    # on towards the rock, so it brakes at once.
    assert status.state == PlannerStatus.SUCCEEDED, status.message
    count = graph.report_failed(status.switch_time, error_code, 'it failed')
    status = graph.next_status(count, (PlannerStatus.SUCCEEDED, PlannerStatus.BLOCKED))
    assert (status.state, status.error_code) == (PlannerStatus.BLOCKED, planner_code)
    assert 'braking to a hover, then planning again' in status.message
    graph.spin_until(lambda: not graph.paths[-1].poses)
    stop = graph.paths[-1]
    assert stamp_to_nanoseconds(stop.header.stamp) == stamp_to_nanoseconds(status.switch_time)
    # The stop in force, the goal is planned again from it.
    count = len(graph.statuses)
    stopped = build_trajectory(np.array([flown.reference_at(
        stamp_to_nanoseconds(stop.header.stamp) * 1e-9).position, (0.5, 0.5, 1.0)]),
        TrajectoryConfig(time_budget_s=1e9)).trajectory
    graph.trajectories.publish(trajectory_to_msg(stopped, stop.header.stamp))
    again = graph.next_status(count)
    assert again.trigger == PlannerStatus.TRIGGER_RETRY


def test_a_planner_restarted_mid_flight_takes_the_goal_in_flight_from_the_trajectory(
        planner, ros_context, ros_executor):
    """quad-fly restarts a planner that died: the new one has no goal of its own, so it takes
    the end of the latched trajectory in force as the goal in flight, and a block appearing on
    the rest of the trajectory is planned around, to that goal."""
    graph, flown = flying_to_the_goal(ros_context, ros_executor)
    ros_executor.remove_node(planner)
    planner.destroy_node()  # it died; a new one starts, with the trajectory still in force
    restarted = PlannerNode(context=ros_context, parameter_overrides=[
        Parameter('world_file', value=str(BLOCK_FIELD))])
    ros_executor.add_node(restarted)
    graph.spin_until(lambda: restarted.goal is not None)
    np.testing.assert_allclose(restarted.goal, WORLD.goal, atol=1e-9)
    replan = graph.update(add=[('rock', box_ahead(flown))])
    assert (replan.state, replan.trigger) == (PlannerStatus.SUCCEEDED,
                                              PlannerStatus.TRIGGER_MAP), replan.message
    assert (replan.goal.x, replan.goal.y, replan.goal.z) == pytest.approx(tuple(WORLD.goal))


@pytest.mark.parametrize('order', ['update-then-refusal', 'refusal-then-update',
                                   'update-then-same-goal-refused'])
def test_a_refused_plan_never_leaves_the_vehicle_flying_into_a_known_block(
        planner, ros_context, ros_executor, order):
    """Whatever the order of a refused plan and the world update that blocks the trajectory in
    force, the planner ends up braking along it (a stop) or replanning around the block: it
    never lets the trajectory in force fly on into a block in its map."""
    graph, flown = flying_to_the_goal(ros_context, ros_executor)
    graph.spin_until(lambda: graph.odometry.get_subscription_count() == 0
                     and planner.flown.schedule.latest is not None)
    rock = [('rock', box_ahead(flown))]
    refused = TrajectoryStatus.ERROR_COLLISION
    if order == 'update-then-refusal':
        # A new goal, then the block: the planner replans the new goal around it (its goal is
        # not flown yet), and the trajectory server refuses that replan.
        assert graph.request((0.4, 4.6, 1.0)).state == PlannerStatus.SUCCEEDED
        # A slow graph (budget 2 s): the refusal comes well before the replan's switch time.
        planner.budget.observe(1.0)
        replan = graph.update(add=rock)
        assert (replan.state, replan.trigger) == (PlannerStatus.SUCCEEDED,
                                                  PlannerStatus.TRIGGER_MAP), replan.message
        count = graph.report_failed(replan.switch_time, refused, 'touches the inflated map')
        failed_switch = replan.switch_time
    elif order == 'update-then-same-goal-refused':
        # The block, then the goal in flight sent again (the soak's goals repeat): the goal's
        # plan (trigger GOAL) is refused, and the replan around the block is superseded by it.
        assert graph.update(add=rock).state == PlannerStatus.SUCCEEDED
        again = graph.request(WORLD.goal)
        assert (again.state, again.trigger) == (PlannerStatus.SUCCEEDED,
                                                PlannerStatus.TRIGGER_GOAL), again.message
        count = graph.report_failed(again.switch_time, refused, 'touches the inflated map')
    else:
        # The refusal first (the old goal goes on, clear of everything known), then the block:
        # the goal in force is replanned around it.
        new_goal = graph.request((0.4, 4.6, 1.0))
        graph.report_failed(new_goal.switch_time, refused, 'touches the inflated map')
        graph.spin_until(lambda: np.array_equal(planner.goal, WORLD.goal))
        replan = graph.update(add=rock)
        assert (replan.state, replan.trigger) == (PlannerStatus.SUCCEEDED,
                                                  PlannerStatus.TRIGGER_MAP), replan.message
        assert (replan.goal.x, replan.goal.y, replan.goal.z) == pytest.approx(tuple(WORLD.goal))
        return
    status = graph.next_status(count, (PlannerStatus.SUCCEEDED, PlannerStatus.BLOCKED))
    assert status.state == PlannerStatus.BLOCKED, status.message
    assert 'braking to a hover, then planning again' in status.message
    graph.spin_until(lambda: not graph.paths[-1].poses)
    assert stamp_to_nanoseconds(graph.paths[-1].header.stamp) == stamp_to_nanoseconds(
        status.switch_time)
    if order == 'update-then-refusal':
        # The stop takes the refused plan's switch time, still ahead: not a budget later.
        assert stamp_to_nanoseconds(status.switch_time) == stamp_to_nanoseconds(failed_switch)
    # The goal planned again from the stop is the one flown (a refused new goal is dropped).
    np.testing.assert_array_equal(planner.goal, WORLD.goal)
