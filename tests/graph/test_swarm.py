"""A swarm in one graph: the shipped 4-vehicle world flies in both control modes (in process,
lock-step, recorded), every vehicle reaches its goals on its own namespace, and the bag holds
each vehicle's topics."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader

from quad_bringup.mission.flight import EXIT_OK, run_flight
from quad_bringup.mission.mission import build_mission, write_parameters
from quad_bringup.view.foxglove_layout import layout_topics, swarm_layout
from quad_common import names
from quad_tools.messages import message_class
from quad_world.world import load_world
from tests.graph.flights import report_of

pytestmark = pytest.mark.graph
WORLD = load_world('swarm4')
VEHICLES = [spec.name for spec in WORLD.vehicles]
# Each vehicle's topics that a recorded swarm flight holds, in both modes.
VEHICLE_TOPICS = (names.GOAL_POSE, names.PLANNED_PATH, names.TRAJECTORY, names.ODOM, names.POSE,
                  names.GROUND_TRUTH, names.PLANNER_STATUS, names.TRAJECTORY_STATUS,
                  names.SIM_STATUS, names.CONTROL_STATUS)
# [m] the settle tolerance of quad-fly (mission_criteria.SettleCriteria's goal_tolerance_m):
# a goal counts as reached within it.
GOAL_TOLERANCE_M = 0.05


def bag_contents(bag_path) -> tuple:
    """(topic -> message count, vehicle -> its last /cfN/odom message, the last /tf)."""
    counts, last_odom, last_tf = {}, {}, None
    odometry = {names.vehicle_topic(v, names.ODOM): v for v in VEHICLES}
    with Reader(bag_path) as reader:
        for connection in reader.connections:
            counts[connection.topic] = connection.msgcount
        wanted = [c for c in reader.connections if c.topic in odometry or c.topic == names.TF]
        for connection, _, data in reader.messages(connections=wanted):
            msg = deserialize_message(data, message_class(connection.msgtype))
            if connection.topic == names.TF:
                last_tf = msg
            else:
                last_odom[odometry[connection.topic]] = msg
    return counts, last_odom, last_tf


@pytest.fixture(scope='module', params=['onboard', 'offboard'])
def swarm_flight(request, tmp_path_factory):
    out_dir = tmp_path_factory.mktemp(f'swarm-{request.param}')
    mission = build_mission('swarm4', out_dir=out_dir, record=True, in_process=True,
                            control=request.param)
    code = run_flight(mission, write_parameters(mission))
    return request.param, code, report_of(out_dir), bag_contents(mission.bag_path), out_dir


def test_every_vehicle_reaches_its_goals(swarm_flight):
    control, code, report, _, out_dir = swarm_flight
    assert code == EXIT_OK, report['failure']
    assert report['reached_goal'] and not report['crashed'] and not report['failure']
    swarm = report['swarm']
    assert (swarm['vehicles'], swarm['reached'], swarm['control']) == (4, 4, control)
    assert set(report['vehicles']) == set(VEHICLES)
    for spec in WORLD.vehicles:
        vehicle = report['vehicles'][spec.name]
        assert vehicle['reached_goal'], (spec.name, vehicle['failure'])
        assert [g['outcome'] for g in vehicle['goals']] == ['reached'] * len(spec.goals)
        np.testing.assert_allclose(vehicle['goal'], spec.goals[-1])
    # The shipped world's tracks do not cross: no pair comes within the ellipsoid.
    closest = swarm['min_separation']
    assert closest['normalised_distance'] > 1.0 and set(closest['pair']) <= set(VEHICLES)
    last_reached = max(v['goals'][-1]['reached_time_s'] for v in report['vehicles'].values())
    assert 0 < swarm['makespan_s'] <= last_reached
    assert report['real_time_factor'] > 0 and report['flight_sim_time_s'] >= swarm['makespan_s']
    assert (out_dir / 'flight_3d.png').exists() and (out_dir / 'separation.png').exists()


def test_the_bag_holds_every_vehicles_topics(swarm_flight):
    control, _, _, (counts, last_odom, last_tf), _ = swarm_flight
    wanted = [names.vehicle_topic(v, t) for v in VEHICLES for t in VEHICLE_TOPICS]
    if control == 'offboard':
        wanted += [names.vehicle_topic(v, names.CMD_ROTOR_SPEEDS) for v in VEHICLES]
    missing = [topic for topic in wanted if not counts.get(topic)]
    assert not missing, f'not in the bag: {missing}'
    # One vehicle's global names are not the swarm's.
    assert not {names.ODOM, names.PLANNED_PATH, names.GOAL_POSE} & set(counts)
    if control == 'onboard':  # what a radio carries: no rotor commands on the graph
        assert not any(topic.endswith(names.CMD_ROTOR_SPEEDS) for topic in counts)
    for spec in WORLD.vehicles:
        pose = last_odom[spec.name].pose.pose.position
        assert np.linalg.norm(np.array([pose.x, pose.y, pose.z]) - spec.goals[-1]) <= \
            GOAL_TOLERANCE_M, spec.name
    # What the swarm's Foxglove layout shows, the graph publishes (the 3-D panel would read
    # /tf_static too: a swarm has no static frames, its map -> cfN are on /tf).
    shown = layout_topics(swarm_layout(VEHICLES)) - {names.TF_STATIC}
    assert not shown - set(counts), f'shown, never published: {shown - set(counts)}'
    frames = {t.child_frame_id for t in last_tf.transforms}
    assert frames == {names.vehicle_frame(v) for v in VEHICLES}
