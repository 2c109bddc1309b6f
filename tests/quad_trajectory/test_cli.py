"""quad-traj: output, files, options and the errors (exit code 2, one line on stderr)."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from quad_trajectory.cli import main
from quad_crazyflie.export import read_uav_csv
from quad_trajectory.trajectory_io import read_json
from tests.fixtures import BLOCK_FIELD

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
WORLD = str(BLOCK_FIELD)
# quad_planner's pruned A* path from the fixture world's start to its goal.
WAYPOINTS = [[0.4, 0.4, 1.0], [1.35, 0.65, 1.25], [2.75, 1.95, 2.45], [3.65, 2.65, 2.45],
             [4.25, 3.35, 2.45], [4.55, 3.55, 2.55], [4.6, 4.6, 2.5]]


@pytest.fixture
def waypoint_file(tmp_path):
    path = tmp_path / 'waypoints.json'
    path.write_text(json.dumps(WAYPOINTS))
    return str(path)


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_prints_the_figures_and_writes_both_files(capsys, tmp_path, waypoint_file):
    code, out, err = run(capsys, '--waypoints', waypoint_file, '--optimize-durations',
                         '--world', WORLD, '--output', str(tmp_path / 't.json'),
                         '--csv', str(tmp_path / 't.csv'))
    assert (code, err) == (0, '')
    summary = json.loads(out)
    for key in ('segment_durations', 'cost', 'total_time', 'iterations', 'solve_time_s'):
        assert key in summary
    assert summary['iterations'] > 0
    assert summary['total_time'] == pytest.approx(sum(summary['segment_durations']))
    written = read_json(tmp_path / 't.json')
    np.testing.assert_allclose(written.segment_durations, summary['segment_durations'])
    np.testing.assert_array_equal(read_uav_csv(tmp_path / 't.csv').coefficients,
                                  written.coefficients)


def test_total_time_without_optimisation(capsys, waypoint_file):
    code, out, _ = run(capsys, '--waypoints', waypoint_file, '--total-time', '30',
                       '--gradient', 'finite-difference')
    summary = json.loads(out)
    assert code == 0 and summary['iterations'] == 0
    assert summary['total_time'] == pytest.approx(30.0)  # slow enough: no stretch
    assert summary['time_scale'] == 1.0


def test_config_file_sets_defaults_and_flags_override(capsys, tmp_path, waypoint_file):
    config = tmp_path / 'trajectory.yaml'
    config.write_text('quad_trajectory:\n  ros__parameters:\n    optimize_durations: true\n'
                      '    max_speed_mps: 0.5\n')
    code, out, _ = run(capsys, '--waypoints', waypoint_file, '--config', str(config))
    summary = json.loads(out)
    assert code == 0 and summary['iterations'] > 0
    assert summary['max_speed_mps'] == pytest.approx(0.5)
    code, out, _ = run(capsys, '--waypoints', waypoint_file, '--config', str(config),
                       '--no-optimize-durations', '--max-speed', '1.0')
    summary = json.loads(out)
    assert summary['iterations'] == 0 and summary['max_speed_mps'] == pytest.approx(1.0)


@pytest.mark.parametrize('content, extra, message', [
    ([[0.0, 0.0, 1.0]], [], 'at least two waypoints'),
    ([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]], [], 'same point'),
    ([[0.0, 0.0, 1.0], [1.0, float('nan'), 1.0]], [], 'not finite'),
    ({'waypoints': []}, [], 'expected a JSON list'),
    (WAYPOINTS, ['--total-time', '0'], '--total-time must be'),
    (WAYPOINTS, ['--total-time', '-3'], '--total-time must be'),
    (WAYPOINTS, ['--max-speed', '-1'], 'max_speed_mps'),
    (WAYPOINTS, ['--gradient', 'secant'], 'invalid choice'),
    (WAYPOINTS, ['--world', '/nonexistent/world.json'], 'world.json'),
    ([[0.4, 0.4, 1.0], [4.6, 4.6, 2.5]], ['--world', WORLD], 'touches the inflated map'),
])
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, content, extra, message):
    path = tmp_path / 'waypoints.json'
    path.write_text(json.dumps(content))
    code, out, err = run(capsys, '--waypoints', str(path), *extra)
    assert code == 2 and out == ''
    assert err.count('\n') == 1 and err.startswith('quad-traj: ') and message in err


def test_unreadable_and_malformed_waypoint_files(capsys, tmp_path):
    code, _, err = run(capsys, '--waypoints', str(tmp_path / 'missing.json'))
    assert code == 2 and 'cannot read' in err
    (tmp_path / 'bad.json').write_text('[[0, 0')
    code, _, err = run(capsys, '--waypoints', str(tmp_path / 'bad.json'))
    assert code == 2 and 'not valid JSON' in err


def test_console_script_exit_code(tmp_path):
    path = tmp_path / 'waypoints.json'
    path.write_text('[[0, 0, 1]]')
    script = pathlib.Path(sys.executable).parent / 'quad-traj'
    completed = subprocess.run([str(script), '--waypoints', str(path)], capture_output=True,
                               text=True, timeout=60)
    assert completed.returncode == 2
    assert completed.stderr.strip() == 'quad-traj: a trajectory needs at least two waypoints, '\
        'got 1'
