"""quad-plan: the JSON it prints and writes, defaults from the world file, and exit code 2 with
one line on stderr for every kind of bad input."""
# Tolerances: a voxel centre is (index + 0.5) * resolution, one product: 1e-9 of a whole number
# is far above its rounding and far below the 0.5 that a misplaced centre would show.
import json
import subprocess
import sys

import numpy as np
import pytest

from quad_planner.cli import main
from tests.fixtures import BLOCK_FIELD

WORLD = str(BLOCK_FIELD)
KEYS = {'path', 'waypoints', 'length_m', 'expanded_nodes', 'planning_time_s'}


def run_cli(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_plans_the_default_world_from_its_start_to_its_goal(capsys, tmp_path):
    output = tmp_path / 'plan.json'
    code, out, err = run_cli(capsys, WORLD, '--output', str(output))
    assert code == 0 and err == ''
    document = json.loads(out)
    assert KEYS <= set(document)
    assert json.loads(output.read_text()) == document
    path, waypoints = np.array(document['path']), np.array(document['waypoints'])
    np.testing.assert_allclose(path[[0, -1]], [[0.4, 0.4, 1.0], [4.6, 4.6, 2.5]])
    np.testing.assert_allclose(waypoints[[0, -1]], path[[0, -1]])
    # The straight line is blocked: the path has to turn, and pruning keeps the turns only.
    assert 2 < len(waypoints) < len(path)
    length = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
    assert document['length_m'] == pytest.approx(length, abs=1e-6)
    assert document['length_m'] > np.linalg.norm(path[-1] - path[0])
    assert document['expanded_nodes'] > 0 and document['planning_time_s'] > 0


def test_options_are_used(capsys):
    code, out, _ = run_cli(capsys, WORLD, '--start', '0.4', '0.4', '1', '--goal', '0.4', '4.6',
                           '1', '--resolution', '0.2', '--margin', '0.25', '--algorithm',
                           'dijkstra', '--pruning', 'none')
    assert code == 0
    document = json.loads(out)
    assert document['algorithm'] == 'dijkstra' and document['pruning'] == 'none'
    assert document['waypoints'] == document['path']
    assert document['goal'] == [0.4, 4.6, 1.0]
    centres = np.array(document['path'][1:-1])
    offsets = centres / 0.2 - 0.5  # whole numbers for the centres of 0.2 m voxels
    np.testing.assert_allclose(offsets, np.round(offsets), atol=1e-9)


def test_world_without_start_needs_the_flag(capsys, tmp_path):
    world = tmp_path / 'bare.json'
    world.write_text(json.dumps({'bounds': {'extents': [0, 2, 0, 2, 0, 2]}, 'blocks': []}))
    code, _, err = run_cli(capsys, str(world), '--goal', '1', '1', '1')
    assert code == 2 and 'has no "start"; give --start' in err
    code, out, _ = run_cli(capsys, str(world), '--start', '0.5', '0.5', '0.5', '--goal', '1.5',
                           '1.5', '1.5')
    assert code == 0 and len(json.loads(out)['waypoints']) == 2


@pytest.mark.parametrize('args, words', [
    ([], 'required'),
    (['/nonexistent.json'], 'cannot read'),
    ([WORLD, '--goal', '9', '9', '9'], 'outside the world bounds'),
    ([WORLD, '--goal', '1', '1.2', '1'], 'inside an obstacle'),
    ([WORLD, '--start', 'nan', '1', '1'], 'not a finite point'),
    ([WORLD, '--goal', '1', '1'], 'expected 3 arguments'),
    ([WORLD, '--goal', '1', 'x', '1'], 'invalid float'),
    ([WORLD, '--algorithm', 'bfs'], 'invalid choice'),
    ([WORLD, '--resolution', '0'], 'resolution must be a finite number > 0'),
    ([WORLD, '--margin', '-0.1'], 'margin must be a finite number >= 0'),
    ([WORLD, '--resolution', '0.0001'], 'voxels'),
    ([WORLD, '--output', '/nonexistent/dir/out.json'], 'cannot write'),
])
def test_errors_exit_2_with_one_line(capsys, args, words):
    code, out, err = run_cli(capsys, *args)
    assert code == 2 and out == ''
    assert err.count('\n') == 1 and err.startswith('quad-plan: ') and words in err


def test_bad_world_file_and_unreachable_goal(capsys, tmp_path):
    broken = tmp_path / 'broken.json'
    broken.write_text(json.dumps({'bounds': {'extents': [0, 1, 0, 1, 1, 0]}}))
    code, _, err = run_cli(capsys, str(broken))
    assert code == 2 and 'broken.json: bounds.extents: zmin' in err
    walled = tmp_path / 'walled.json'
    walled.write_text(json.dumps({'bounds': {'extents': [0, 2, 0, 1, 0, 1]},
                                  'blocks': [{'extents': [0.9, 1.1, 0, 1, 0, 1]}],
                                  'start': [0.3, 0.5, 0.5], 'goal': [1.7, 0.5, 0.5]}))
    code, _, err = run_cli(capsys, str(walled))
    assert code == 2 and 'no collision-free path' in err


def test_console_script_runs():
    result = subprocess.run([sys.executable, '-m', 'quad_planner.cli', WORLD, '--pruning',
                             'every-third'], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)['pruning'] == 'every-third'
