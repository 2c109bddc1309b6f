"""The core engine: the pure cores in one loop fly quad-fly's mission with the graph's
parameters and quad-fly's report. It reproduces the lock-step graph's sequence: the same static
mission flies the same trajectory in both engines, and tracking agrees to 1e-6 m."""
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from quad_batch.core_engine import CoreEngineError, core_mission, fly_core
from quad_batch.runner import MissionTask, run_mission, write_outcome
from quad_batch.spec import load_spec
from quad_batch.table import TIMING_COLUMNS, build_rows

HOP = ['--goal', '0.4', '1.0', '1.0', '--total-time', '2']  # [m], [s] on the default world
# The time optimisation stops on a wall-time budget (config/trajectory.yaml: 30 ms): under load
# it can stop at another iterate in either engine. With a budget it never reaches, its step
# tolerance stops it, and both engines build the same trajectory.
NO_WALL_BUDGET = {'quad_trajectory': {'ros__parameters': {'time_budget_s': 30.0}}}
# The agreement target. What differs by construction is rounding only: the plan's start
# (the graph plans from the /odom of the hovering vehicle, the core from the start) and the
# trajectory's clock origin (the graph's switch time follows the wall clock; the core takes the
# graph's, so both evaluate the trajectory at the same times).
TRACKING_AGREEMENT_M = 1e-6
SETTLE_TOLERANCE_M = 0.05  # quad-fly's: a goal is reached once the vehicle settles within it


def report(folder):
    return json.loads((folder / 'report.json').read_text())


def test_the_core_engine_flies_a_mission_and_writes_quad_fly_s_report(tmp_path):
    code = fly_core(HOP, tmp_path / 'core')
    result = report(tmp_path / 'core')
    assert code == 0 and result['reached_goal'] and not result['crashed']
    assert result['final_distance_to_goal_m'] < 0.05  # quad-fly's goal tolerance
    assert result['tracking_error_rms_m'] < 1e-3
    assert result['mode'].startswith('core engine')
    span, = result['trajectories']
    # goal at 0.1 s (quad-fly's settle before the goal), plus the planner's budget of 50 ms
    assert span['start_time_s'] == pytest.approx(0.15)
    # The same mission again: the same figures, bit for bit (no wall clock in the loop).
    fly_core(HOP, tmp_path / 'again')
    again = report(tmp_path / 'again')
    for key in ('tracking_error_rms_m', 'tracking_error_max_m', 'min_clearance_m',
                'segment_durations', 'final_position'):
        assert again[key] == result[key]


def test_a_goal_inside_a_block_fails_with_the_planner_s_reason(tmp_path):
    assert fly_core(['--goal', '1.6', '1.5', '1.0'], tmp_path / 'core') == 1
    result = report(tmp_path / 'core')
    assert not result['reached_goal'] and 'no trajectory' in result['failure']


@pytest.mark.parametrize('options, refused', [
    (['--odom-noise', 'mocap'], '--odom-noise'), (['--record'], '--record'),
    (['--realtime'], '--realtime'), (['--world', 'door'], 'scripted events'),
    (['--world', 'window'], None)])
def test_what_the_core_engine_cannot_fly_is_refused(tmp_path, options, refused):
    if refused is None:
        core_mission(options, tmp_path / 'out')  # a world without events flies
        return
    with pytest.raises(CoreEngineError, match=refused):
        core_mission(options, tmp_path / 'out')


@pytest.mark.graph
@pytest.mark.wall_clock
def test_the_same_static_mission_flies_the_same_in_both_engines(tmp_path):
    params = tmp_path / 'no_wall_budget.yaml'
    params.write_text(yaml.safe_dump(NO_WALL_BUDGET))
    options = [*HOP, '--params', str(params)]
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    done = subprocess.run([sys.executable, '-m', 'quad_bringup.mission.fly', *options,
                           '--in-process', '--out', str(tmp_path / 'graph')],
                          capture_output=True, text=True,
                          timeout=300, env=env)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    graph = report(tmp_path / 'graph')
    span, = graph['trajectories']
    assert fly_core(options, tmp_path / 'core', switch_time_s=span['switch_time_s'],
                    start_time_s=span['start_time_s']) == 0
    core = report(tmp_path / 'core')
    assert core['trajectories'][0]['start_time_s'] == span['start_time_s']
    # The same trajectory: the planner's waypoints and the builder's segment times and costs.
    assert core['num_waypoints'] == graph['num_waypoints']
    np.testing.assert_allclose(core['segment_durations'], graph['segment_durations'],
                               rtol=1e-9)
    assert core['snap_cost']['mean'] == pytest.approx(graph['snap_cost']['mean'], rel=1e-6)
    # The same flight: tracking paired at the same stamps, agreeing to the target.
    assert core['tracking_samples'] == graph['tracking_samples']
    for key in ('tracking_error_rms_m', 'tracking_error_max_m'):
        assert math.isclose(core[key], graph[key], rel_tol=0, abs_tol=TRACKING_AGREEMENT_M), key
    # The final position is where each engine stopped once the settle test passed, which the
    # graph checks on its monitor's wall-clock ticks: a few um apart while the vehicle creeps in.
    # Both hold the goal within the settle tolerance.
    goal = np.asarray(HOP[HOP.index('--goal') + 1:HOP.index('--goal') + 4], dtype=float)
    for engine in (core, graph):
        assert np.linalg.norm(np.asarray(engine['final_position']) - goal) <= SETTLE_TOLERANCE_M
    print('tracking RMS graph', graph['tracking_error_rms_m'], 'core',
          core['tracking_error_rms_m'])


def test_the_same_spec_and_seeds_give_the_same_table_with_the_core_engine(tmp_path):
    spec_path = tmp_path / 'spec.yaml'
    spec_path.write_text(yaml.safe_dump({'factors': {
        'seed': [1, 2], 'turbulence': [0.3], 'vehicle': ['crazyflie'],
        'options': [' '.join(HOP)]}}))
    spec = load_spec(spec_path)
    tables = []
    for run in ('first', 'second'):
        missions = tmp_path / run / 'missions'
        for mission in spec.missions:
            folder = missions / mission.mission_id
            task = MissionTask(mission.mission_id, mission.argv, str(folder), 120.0, 'core')
            write_outcome(folder, run_mission(task))
        tables.append([{k: v for k, v in row.items() if k not in TIMING_COLUMNS}
                       for row in build_rows(spec, missions)])
    assert tables[0] == tables[1]
    assert all(row['status'] == 'succeeded' for row in tables[0])
    # The seed is the turbulence's: the two missions meet other gusts (the crazyflie feels the
    # wind through its rotor drag; meam620 has no aerodynamics). Compared in the reports: on
    # this short hop the figures may differ below the table's 1 um rounding.
    first, second = (report(tmp_path / 'first' / 'missions' / m.mission_id)
                     for m in spec.missions)
    assert first['tracking_error_rms_m'] != second['tracking_error_rms_m']
