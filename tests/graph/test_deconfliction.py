"""A deconflicted swarm in the graph: the shipped 8-vehicle antipodal swap (every straight line
through the centre) flies in process, lock-step and recorded, with two vehicles' goals exchanged
mid-flight (each replanned from its switch time against the others in force), and no two
vehicles ever come within the downwash ellipsoid: checked on the bag's ground truth, every pair
at every sample."""
import json

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader

from quad_bringup.mission.flight import EXIT_OK, run_flight
from quad_bringup.mission.mission import build_mission, write_parameters
from quad_common import names
from quad_model.separation import SeparationModel
from quad_tools.messages import message_class
from quad_world.world import load_world
from tests.graph.flights import report_of

pytestmark = pytest.mark.graph
WORLD = load_world('swap8')
VEHICLES = [spec.name for spec in WORLD.vehicles]
GOALS = {spec.name: spec.goals[-1] for spec in WORLD.vehicles}
# cf1 and cf3 exchange goals this long [s] after the first goal is sent: mid-flight (the swap's
# plan takes about 15 s).
EXCHANGE_TIME_S = 4.0
EXCHANGED = {'cf1': GOALS['cf3'], 'cf3': GOALS['cf1']}
# [m] quad-fly's settle tolerance (mission_criteria.SettleCriteria's goal_tolerance_m).
GOAL_TOLERANCE_M = 0.05


def ground_truths(bag_path) -> dict:
    """vehicle -> (stamps [ns] (k,), positions [m] (k, 3)) of its /cfN/sim/ground_truth."""
    topics = {names.vehicle_topic(v, names.GROUND_TRUTH): v for v in VEHICLES}
    samples = {v: ([], []) for v in VEHICLES}
    with Reader(bag_path) as reader:
        wanted = [c for c in reader.connections if c.topic in topics]
        for connection, _, data in reader.messages(connections=wanted):
            msg = deserialize_message(data, message_class(connection.msgtype))
            stamps, positions = samples[topics[connection.topic]]
            stamps.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
            p = msg.pose.pose.position
            positions.append((p.x, p.y, p.z))
    return {v: (np.array(s, dtype=np.int64), np.array(p)) for v, (s, p) in samples.items()}


@pytest.fixture(scope='module')
def swap_flight(tmp_path_factory):
    out_dir = tmp_path_factory.mktemp('swap8')
    world = WORLD.to_dict() | {'events': [
        {'time': EXCHANGE_TIME_S, 'vehicle': name, 'goal': goal.tolist()}
        for name, goal in EXCHANGED.items()]}
    world_file = out_dir / 'swap8_exchange.json'
    world_file.write_text(json.dumps(world))
    mission = build_mission(str(world_file), out_dir=out_dir, record=True, in_process=True)
    code = run_flight(mission, write_parameters(mission))
    return code, report_of(out_dir), ground_truths(mission.bag_path)


def test_the_swap_reaches_every_goal_with_two_exchanged(swap_flight):
    code, report, truths = swap_flight
    assert code == EXIT_OK, report['failure']
    assert report['reached_goal'] and not report['crashed']
    for name in VEHICLES:
        goal = EXCHANGED.get(name, GOALS[name])
        assert np.linalg.norm(truths[name][1][-1] - goal) <= GOAL_TOLERANCE_M, name
    planned = report['swarm']['planned_min_separation']
    assert planned['proven_lower_bound'] >= 1.0 and not planned['conflict'], planned


def test_no_two_vehicles_ever_come_within_the_ellipsoid(swap_flight):
    _, report, truths = swap_flight
    model = SeparationModel(**{k.removesuffix('_m'): v for k, v in
                               report['swarm']['separation_model'].items()})
    # The simulator steps every vehicle at once: their ground truths share stamps.
    common = truths[VEHICLES[0]][0]
    for _, (stamps, _) in truths.items():
        common = np.intersect1d(common, stamps)
    assert len(common) > 1000  # more than 10 s at 100 Hz
    positions = np.stack([truths[v][1][np.searchsorted(truths[v][0], common)]
                          for v in VEHICLES])  # (vehicles, samples, 3)
    closest = np.inf
    for i in range(len(VEHICLES)):
        for j in range(i + 1, len(VEHICLES)):
            distance = model.normalised_distance(positions[j] - positions[i]).min()
            assert distance >= 1.0, (VEHICLES[i], VEHICLES[j], distance)
            closest = min(closest, distance)
    # The report's flown closest approach is the same ground truth's.
    assert report['swarm']['min_separation']['normalised_distance'] == pytest.approx(
        closest, abs=0.05)
