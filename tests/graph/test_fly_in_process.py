"""Whole graph in one process on a private Context and this run's domain: the default world is
flown, and the report agrees with the recorded bag."""
import math

import numpy as np
import pytest

from quad_bringup.flight import EXIT_OK, run_flight
from quad_bringup.mission import build_mission, write_parameters
from quad_bringup.report import StreamSamples, paired_tracking_errors
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import trajectory_from_msg
from tests.fixtures import default_world as pinned
from tests.graph.flights import GRAPH_TOPICS, bag_messages, odometry_arrays, report_of

pytestmark = [pytest.mark.ros, pytest.mark.graph]


@pytest.fixture(scope='module')
def flight(tmp_path_factory):
    """One recorded in-process flight of the default world, shared by the tests below."""
    out_dir = tmp_path_factory.mktemp('flight')
    mission = build_mission(out_dir=out_dir, record=True, in_process=True)
    code = run_flight(mission, write_parameters(mission))
    return code, report_of(out_dir), bag_messages(mission.bag_path)


def test_default_world_reaches_the_goal(flight):
    code, report, _ = flight
    assert code == EXIT_OK, report['failure']
    assert report['reached_goal'] and not report['crashed']
    assert report['final_distance_to_goal_m'] <= 0.05
    rms, maximum = pinned.TRACKING_ERROR_M
    assert report['tracking_error_rms_m'] <= 10 * rms
    assert report['tracking_error_max_m'] <= 10 * maximum
    # The flown track stays in free voxels, whose centres lie farther than the margin from every
    # block: clearance of at least the margin less half a voxel diagonal (0.113 m here).
    assert report['min_clearance_m'] >= 0.2 - 0.5 * math.sqrt(3.0) * 0.1
    assert report['trajectory_duration_s'] >= 14.0 - 1e-9, 'the default world flies 14 s'
    assert report['tracking_samples'] > 0.9 * 500 * report['trajectory_duration_s']


def test_the_flight_plans_the_pinned_figures(flight):
    _, report, _ = flight
    assert report['vehicle'] == 'meam620'
    assert report['path_length_m'] == pytest.approx(pinned.PATH_LENGTH_M, rel=pinned.RELATIVE)
    counts = (report['num_path_cells'], report['num_waypoints'])
    assert counts == (pinned.NUM_PATH_CELLS, pinned.NUM_WAYPOINTS)
    np.testing.assert_allclose(report['segment_durations'], pinned.SEGMENT_DURATIONS_S,
                               rtol=pinned.RELATIVE)
    for axis, cost in pinned.SNAP_COST.items():
        assert report['snap_cost'][axis] == pytest.approx(cost, rel=pinned.RELATIVE), axis


def test_report_agrees_with_the_recorded_odometry(flight):
    _, report, messages = flight
    stamps, positions = odometry_arrays(messages['/odom'])
    np.testing.assert_allclose(positions[-1], report['final_position'], atol=1e-6)
    trajectory_msg = messages['/trajectory'][-1][1]
    # The controller starts a trajectory at its stamp, or on arrival if it came late.
    start = round(report['trajectory_start_time_s'] * 1e9)
    assert start >= stamp_to_nanoseconds(trajectory_msg.header.stamp)
    end = start + round(trajectory_from_msg(trajectory_msg).duration * 1e9)
    ref_stamps, ref_positions = odometry_arrays(messages['/reference'])
    zeros = np.zeros_like(positions)
    odom = StreamSamples(stamps, positions, zeros).between(start, end)
    reference = StreamSamples(ref_stamps, ref_positions, np.zeros_like(ref_positions))
    _, errors = paired_tracking_errors(odom, reference)
    assert errors.size == report['tracking_samples']
    assert np.sqrt(np.mean(errors ** 2)) == pytest.approx(report['tracking_error_rms_m'])
    assert errors.max() == pytest.approx(report['tracking_error_max_m'])


def test_bag_holds_every_topic_of_the_graph(flight):
    _, report, messages = flight
    missing = [topic for topic in GRAPH_TOPICS if not messages.get(topic)]
    assert not missing, f'not in the bag: {missing}'
    planned = messages['/planned_path'][-1][1]
    assert len(planned.poses) == report['num_waypoints']
    goal = messages['/goal_pose'][-1][1].pose.position
    assert [goal.x, goal.y, goal.z] == report['goal']
