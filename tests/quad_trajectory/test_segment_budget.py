"""quad-traj's Crazyflie exports: a two-waypoint trajectory Crazyswarm2 can read, the raw upload,
the 31-piece refusal and --max-pieces (segment_budget)."""
import json

import numpy as np
import pytest

from quad_crazyflie.export import read_poly4d, read_uav_csv
from quad_trajectory.cli import main
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.errors import TrajectoryError
from quad_trajectory.segment_budget import build_within_segments, chord_distance, drop_waypoints
from quad_world.collision import colliding_segments
from quad_world.occupancy import load_occupancy_map
from tests.fixtures import BLOCK_FIELD
from tests.quad_crazyflie.firmware import uav_trajectory
from tests.quad_trajectory.test_cli import WAYPOINTS


def zigzag(count: int) -> list:
    """`count` waypoints on a gentle zigzag in free space."""
    return [[0.25 * i, 0.3 * (i % 2), 1.0 + 0.05 * (i % 3)] for i in range(count)]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_two_waypoints_export_two_pieces_crazyswarm2_can_read(capsys, tmp_path):
    (tmp_path / 'w.json').write_text(json.dumps([[0, 0, 0.5], [1, 0.5, 1]]))
    code, out, err = run(capsys, '--waypoints', str(tmp_path / 'w.json'), '--csv',
                         str(tmp_path / 't.csv'), '--poly4d', str(tmp_path / 't.poly4d'))
    assert (code, err) == (0, '')
    report = json.loads(out)['crazyflie']
    assert (report['pieces'], report['size_bytes'], report['memory_bytes']) == (2, 264, 4096)
    assert 0 < report['max_position_error_m'] < 1e-5
    theirs = uav_trajectory().Trajectory()
    theirs.loadcsv(str(tmp_path / 't.csv'))   # IndexError on a one-row file (issue #746)
    assert theirs.n_pieces() == 2
    np.testing.assert_allclose(read_poly4d(tmp_path / 't.poly4d').durations,
                               read_uav_csv(tmp_path / 't.csv').segment_durations, rtol=1e-7)


def test_more_than_31_pieces_is_refused_before_any_file(capsys, tmp_path):
    (tmp_path / 'w.json').write_text(json.dumps(zigzag(41)))
    code, out, err = run(capsys, '--waypoints', str(tmp_path / 'w.json'), '--csv',
                         str(tmp_path / 't.csv'), '--output', str(tmp_path / 't.json'))
    assert code == 2 and out == ''
    assert err.count('\n') == 1 and 'needs 40 pieces (5280 bytes)' in err
    assert 'at most 31 pieces' in err and '--max-pieces' in err
    assert not (tmp_path / 't.csv').exists() and not (tmp_path / 't.json').exists()


def test_max_pieces_plans_into_fewer_segments(capsys, tmp_path):
    (tmp_path / 'w.json').write_text(json.dumps(zigzag(41)))
    code, out, err = run(capsys, '--waypoints', str(tmp_path / 'w.json'), '--max-pieces', '31',
                         '--csv', str(tmp_path / 't.csv'))
    assert (code, err) == (0, '')
    summary = json.loads(out)
    assert summary['crazyflie']['pieces'] == len(summary['segment_durations']) == 31
    assert summary['waypoints_dropped'] == 9 and summary['num_waypoints'] == 32
    assert read_uav_csv(tmp_path / 't.csv').num_segments == 31


@pytest.mark.parametrize('value', ['1', '32'])
def test_max_pieces_out_of_range_is_a_usage_error(capsys, tmp_path, value):
    (tmp_path / 'w.json').write_text(json.dumps(zigzag(3)))
    code, _, err = run(capsys, '--waypoints', str(tmp_path / 'w.json'), '--max-pieces', value)
    assert code == 2 and '--max-pieces must be in 2..31' in err


def test_dropping_keeps_the_ends_and_removes_the_flattest_first():
    points = np.array([[0, 0, 1], [1, 0, 1], [2, 1, 1], [3, 1, 1], [4, 1, 1]], dtype=float)
    assert chord_distance(points, 3) == 0.0    # on its neighbours' chord: dropped first
    assert chord_distance(points, 1) == pytest.approx(1 / np.sqrt(5))
    assert chord_distance(points, 2) == pytest.approx(1 / np.sqrt(5))
    fewer = drop_waypoints(points, 2)
    np.testing.assert_array_equal(fewer, points[[0, 2, 4]])
    np.testing.assert_array_equal(drop_waypoints(points, 3), points[[0, 4]])
    with pytest.raises(TrajectoryError, match='only the start and the goal'):
        drop_waypoints(points, 4)


def test_with_a_world_the_fewer_segments_stay_collision_free():
    occupancy_map = load_occupancy_map(str(BLOCK_FIELD))
    config = TrajectoryConfig(optimize_durations=False)
    # the planner's pruned path with each segment cut in three: 18 segments along free chords
    points = np.array(WAYPOINTS)
    dense = [points[0]]
    for a, b in zip(points[:-1], points[1:]):
        dense += [a + (b - a) / 3, a + 2 * (b - a) / 3, b]
    result, dropped = build_within_segments(dense, 12, config, occupancy_map)
    assert result.trajectory.num_segments <= 12 and dropped >= 6
    # the build's own collision check and repair ran: it is clear of the inflated map
    assert colliding_segments(result.trajectory, occupancy_map,
                              config.collision_sample_fraction).size == 0


def test_a_pruned_path_that_cannot_lose_a_waypoint_is_refused_with_the_reason():
    occupancy_map = load_occupancy_map(str(BLOCK_FIELD))
    with pytest.raises(TrajectoryError, match="at most 3 segments.*shortcut crosses"):
        build_within_segments(WAYPOINTS, 3, TrajectoryConfig(optimize_durations=False),
                              occupancy_map)
