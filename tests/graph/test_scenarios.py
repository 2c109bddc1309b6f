"""Whole-graph scenarios of a live world, flown in one process: obstacles that appear ahead and
doors that close and open, goals changed mid-flight, a sequence of goals, and bad input from
another node during a flight."""
# Tolerances: the old and the new trajectory meet at the switch time, the new one's start values
# being the old one's end values, met to ~30 eps of the segment's terms (below 1e3 on these
# flights): atol 1e-9.
import math
import threading
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from quad_msgs.msg import ControlStatus, PolynomialTrajectory, WorldUpdate
from rclpy.executors import SingleThreadedExecutor

from quad_bringup.mission.flight import EXIT_FAILED, EXIT_OK, run_flight
from quad_bringup.mission.mission import build_mission, write_parameters
from quad_common import names
from quad_common.qos import LATCHED, STREAM
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import trajectory_from_msg
from quad_model.vehicle import load_vehicle
from tests.graph import scenes
from tests.graph.flights import bag_messages, report_of

pytestmark = [pytest.mark.ros, pytest.mark.graph]

ARM_LENGTH_M = load_vehicle('meam620').arm_length


def fly(tmp_path, world, **options):
    mission = build_mission(world, out_dir=tmp_path / 'out', in_process=True, **options)
    code = run_flight(mission, write_parameters(mission))
    return code, report_of(mission.out_dir), mission


def odometry_velocities(messages) -> tuple:
    """(stamps [ns], velocities (n, 3) [m/s]) of nav_msgs/Odometry messages."""
    stamps = np.array([stamp_to_nanoseconds(m.header.stamp) for _, m in messages])
    velocities = np.array([[m.twist.twist.linear.x, m.twist.twist.linear.y,
                            m.twist.twist.linear.z] for _, m in messages])
    return stamps, velocities


def triggers(report) -> list:
    return [(replan['trigger'], replan['kind']) for replan in report['replans']]


def test_a_block_appearing_on_the_path_ahead_is_flown_around(tmp_path):
    crate = {'name': 'crate', 'extents': [4.0, 4.6, 1.3, 2.7, 0.0, 3.0]}
    scene = scenes.write_scene(tmp_path, 'crate', scenes.field(
        [{'time': 2.5, 'add_blocks': [crate]}]))
    code, report, _ = fly(tmp_path, scene)
    assert code == EXIT_OK, report['failure']
    assert report['events'][0]['outcome'] == 'applied'
    # Around the crate from where the vehicle is; or, when that way cannot be built from the
    # moving start (it depends on where the latency puts the switch), a stop and then the way
    # around from rest.
    replans = report['replans']
    assert triggers(report)[0] == ('goal', 'plan') and replans[1]['trigger'] == 'map'
    assert replans[-1]['kind'] == 'plan' and replans[-1]['outcome'] == 'in force'
    if len(replans) > 2:
        assert 'stop' in [replan['kind'] for replan in replans], triggers(report)
    else:
        assert replans[1]['outcome'] == 'in force'
    # The replan starts ahead of the event, and the crate lay on the first trajectory's rest.
    assert report['replans'][1]['switch_time_s'] > report['events'][0]['published_time_s']
    assert report['min_clearance_m'] >= ARM_LENGTH_M, 'clearance to the crate once it was there'
    assert report['final_distance_to_goal_m'] <= 0.05


def test_a_goal_changed_mid_flight_takes_over_without_a_jump(tmp_path):
    scene = scenes.write_scene(tmp_path, 'new_goal', scenes.field(
        [{'time': 2.5, 'goal': [4.0, 3.3, 2.0]}]))
    code, report, mission = fly(tmp_path, scene, record=True)
    assert code == EXIT_OK, report['failure']
    assert [g['outcome'] for g in report['goals']] == ['replaced', 'reached']
    assert report['goal'] == [4.0, 3.3, 2.0]
    messages = bag_messages(mission.bag_path)
    first, second = (msg for _, msg in messages['/trajectory'][-2:])
    switch_ns = stamp_to_nanoseconds(second.header.stamp)
    old_start_ns = stamp_to_nanoseconds(first.header.stamp)
    old, new = trajectory_from_msg(first), trajectory_from_msg(second)
    local = (switch_ns - old_start_ns) * 1e-9
    for order in range(4):  # position, velocity, acceleration, jerk at the switch time
        np.testing.assert_allclose(new.evaluate(0.0, order)[:3], old.evaluate(local, order)[:3],
                                   atol=1e-9, err_msg=f'derivative {order}')
    # The controller's reference as recorded: no step between two samples beyond what its
    # speed explains, at the switch or anywhere.
    reference = [msg for _, msg in messages['/reference']]
    stamps = np.array([stamp_to_nanoseconds(m.header.stamp) for m in reference]) * 1e-9
    positions = np.array([[m.pose.pose.position.x, m.pose.pose.position.y,
                           m.pose.pose.position.z] for m in reference])
    speeds = np.linalg.norm([[m.twist.twist.linear.x, m.twist.twist.linear.y,
                              m.twist.twist.linear.z] for m in reference], axis=1)
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    assert np.all(steps <= np.maximum(speeds[:-1], speeds[1:]) * np.diff(stamps) + 1e-6)
    assert stamps[0] < switch_ns * 1e-9 < stamps[-1]


def test_a_goal_inside_an_obstacle_1_s_into_the_flight_is_refused_and_the_mission_succeeds(
        tmp_path):
    """A refused goal never replaces the goal in force: the vehicle reaches the first goal, and
    the mission's outcome is that goal's (exit 0, the refusal in the report)."""
    scene = scenes.write_scene(tmp_path, 'refused', scenes.field(
        [{'time': 1.0, 'goal': list(scenes.IN_THE_PILLAR)}]))
    code, report, _ = fly(tmp_path, scene)
    assert code == EXIT_OK, report['failure']
    assert [g['outcome'] for g in report['goals']] == ['reached', 'refused']
    refused, = report['refused_goals']
    assert refused['source'] == 'event' and 'obstacle' in refused['reason'], refused
    assert report['goal'] == list(scenes.FIELD_GOAL) and report['reached_goal']
    assert report['failure'] == ''


def test_five_goals_are_flown_in_order_and_a_goal_at_the_vehicle_is_held(tmp_path):
    goals = [(2.5, 2.0, 1.5), (4.0, 1.0, 1.0), (4.0, 1.0, 1.0), (6.5, 2.5, 2.0), (7.5, 1.0, 1.0)]
    scene = scenes.write_scene(tmp_path, 'field', scenes.field())
    code, report, _ = fly(tmp_path, scene, goals=goals)
    assert code == EXIT_OK, report['failure']
    assert [tuple(g['position']) for g in report['goals']] == goals
    assert [g['outcome'] for g in report['goals']] == ['reached'] * 5
    reached = [g['reached_time_s'] for g in report['goals']]
    assert reached == sorted(reached) and len(set(reached)) == 5
    assert triggers(report) == [('goal', 'plan'), ('goal', 'plan'), ('goal', 'hold'),
                                ('goal', 'plan'), ('goal', 'plan')]
    assert report['final_distance_to_goal_m'] <= 0.05


def test_a_door_that_closes_and_opens_again_brakes_then_flies_through(tmp_path):
    code, report, _ = fly(tmp_path, 'door')
    assert code == EXIT_OK, report['failure']
    assert [e['outcome'] for e in report['events']] == ['applied', 'applied']
    assert triggers(report) == [('goal', 'plan'), ('map', 'stop'), ('map', 'plan')]
    closed, opened = (e['published_time_s'] for e in report['events'])
    stop, through = report['replans'][1:]
    assert closed < stop['switch_time_s'] < opened < through['switch_time_s']
    assert report['min_clearance_m'] >= ARM_LENGTH_M and not report['crashed']
    assert report['goals'][0]['outcome'] == 'reached'


def test_the_only_passage_closing_brakes_to_a_hover_without_a_collision(tmp_path):
    door = scenes.shipped('door')
    door['events'] = door['events'][:1]
    code, report, mission = fly(tmp_path, scenes.write_scene(tmp_path, 'closed', door),
                                record=True)
    assert code == EXIT_FAILED
    assert report['goals'][0]['outcome'] == 'blocked' and 'blocked' in report['failure']
    assert triggers(report) == [('goal', 'plan'), ('map', 'stop')]
    assert not report['crashed'] and report['min_clearance_m'] >= ARM_LENGTH_M
    stop = report['trajectories'][-1]
    assert stop['start_time_s'] == report['replans'][-1]['switch_time_s']
    assert report['final_position'][0] < 4.8 - 0.2, 'stopped short of the door and its margin'
    stamps, velocities = odometry_velocities(bag_messages(mission.bag_path)['/odom'])
    braking = stamps >= round(stop['start_time_s'] * 1e9)
    assert np.linalg.norm(velocities[braking][0]) > 0.3, 'the door closed on a moving vehicle'
    assert np.linalg.norm(velocities[-1]) < 0.05, 'hovering at the end'


class Heckler(threading.Thread):
    """Another node on the graph: once the vehicle tracks its trajectory it publishes bad
    goals, a bad world update and a malformed trajectory, a wall period apart."""

    PERIOD_S = 0.3

    def __init__(self):
        super().__init__(daemon=True)
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('heckler', context=self.context)
        self.goals = self.node.create_publisher(PoseStamped, names.GOAL_POSE, STREAM)
        self.updates = self.node.create_publisher(WorldUpdate, names.WORLD_UPDATES, STREAM)
        self.trajectories = self.node.create_publisher(PolynomialTrajectory, names.TRAJECTORY,
                                                       LATCHED)
        self.tracking = threading.Event()
        self.node.create_subscription(ControlStatus, names.CONTROL_STATUS, self._on_status,
                                      LATCHED)
        self.sent = threading.Event()
        self.stopped = False

    def _on_status(self, msg) -> None:
        if msg.state == ControlStatus.TRACKING:
            self.tracking.set()

    def _goal(self, position, frame=names.MAP_FRAME) -> PoseStamped:
        msg = PoseStamped()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = position
        return msg

    def messages(self):
        yield self.goals, self._goal((math.nan, 1.0, 1.0))
        yield self.goals, self._goal((20.0, 1.0, 1.0))
        yield self.goals, self._goal(scenes.IN_THE_PILLAR)
        yield self.goals, self._goal(scenes.IN_THE_VAULT)
        yield self.goals, self._goal((4.0, 2.0, 1.0), frame='odom')
        yield self.updates, WorldUpdate(remove_blocks=['no_such_block'])
        yield self.trajectories, PolynomialTrajectory(segment_durations=[1.0])

    def run(self) -> None:
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self.node)
        while not self.tracking.is_set() and not self.stopped:
            executor.spin_once(timeout_sec=0.05)
        for publisher, msg in self.messages():
            publisher.publish(msg)
            end = time.monotonic() + self.PERIOD_S
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
        self.sent.set()

    def close(self) -> None:
        self.stopped = True
        self.join(timeout=10)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.mark.wall_clock
def test_bad_input_from_another_node_mid_flight_is_refused_and_the_flight_goes_on(tmp_path):
    heckler = Heckler()
    heckler.start()
    try:
        scene = scenes.write_scene(tmp_path, 'field', scenes.field())
        code, report, _ = fly(tmp_path, scene, real_time_factor=2.0)
    finally:
        heckler.close()
    assert heckler.sent.is_set(), 'the flight ended before the heckler was done'
    assert code == EXIT_OK, report['failure']
    mission_goal, *refused = report['goals']
    assert mission_goal['outcome'] == 'reached' and mission_goal['source'] == 'mission'
    reasons = [goal['reason'] for goal in refused]
    assert [goal['outcome'] for goal in refused] == ['refused'] * 5, reasons
    for reason, words in zip(reasons, ('finite', 'outside the world bounds', 'inside an obstacle',
                                       'no collision-free path', "frame 'odom'")):
        assert words in reason, reason
    assert triggers(report) == [('goal', 'plan')]
    assert report['ignored_messages']['count'] >= 2, 'the bad update and trajectory are noted'
