"""The table and the summary from fake mission outputs: one row per mission with its factors and
the outcomes read from its outcome.json and report.json, CSV and Parquet alike, figures per
factor level, the worst missions first, and a self-contained HTML page."""
import base64
import csv
import json
import math

import pyarrow.parquet
import pytest
import yaml

from quad_batch.runner import OUTCOME_FILE, REPORT_FILE, outcome_of
from quad_batch.spec import load_spec
from quad_batch.summary import level_rows, worst_missions, write_summary
from quad_batch.table import TIMING_COLUMNS, build_rows, write_tables


def fake_report(rms, reached=True, crashed=False, failure='', replans=0):
    return {'reached_goal': reached, 'crashed': crashed, 'failure': failure,
            'tracking_error_rms_m': rms, 'tracking_error_max_m': 2 * rms,
            'min_clearance_m': 0.5 - rms, 'replans': [{}] * replans,
            'final_distance_to_goal_m': 0.01, 'flight_sim_time_s': 7.1234567}


@pytest.fixture()
def batch(tmp_path):
    spec_path = tmp_path / 'spec.yaml'
    spec_path.write_text(yaml.safe_dump({'factors': {'vehicle': ['meam620', 'crazyflie'],
                                                     'seed': [1, 2]}}))
    spec = load_spec(spec_path)
    missions = tmp_path / 'missions'
    for index, mission in enumerate(spec.missions):
        folder = missions / mission.mission_id
        folder.mkdir(parents=True)
        failed = mission.factors == {'vehicle': 'crazyflie', 'seed': 2}
        report = fake_report(0.001 * (index + 1), reached=not failed,
                             failure='goal refused: occupied' if failed else '', replans=index)
        outcome = outcome_of(1 if failed else 0, False, report, '')
        outcome.update(wall_time_s=10.0 + index, engine='graph')
        (folder / REPORT_FILE).write_text(json.dumps(report))
        (folder / OUTCOME_FILE).write_text(json.dumps(outcome))
    return spec, tmp_path


def test_one_row_per_mission_with_its_factors_and_outcomes(batch):
    spec, folder = batch
    rows = build_rows(spec, folder / 'missions')
    assert [row['mission_id'] for row in rows] == [m.mission_id for m in spec.missions]
    first, last = rows[0], rows[-1]
    assert (first['vehicle'], first['seed'], first['status'], first['reached']) == (
        'meam620', 1, 'succeeded', True)
    assert first['tracking_rms_m'] == 0.001 and first['tracking_max_m'] == 0.002
    assert first['flight_sim_time_s'] == 7.123457  # rounded to 1 us
    assert (last['status'], last['reason'], last['reached'], last['replans']) == (
        'failed', 'goal refused: occupied', False, 3)


def test_a_mission_that_left_nothing_is_a_row_too(batch):
    spec, folder = batch
    gone = folder / 'missions' / spec.missions[1].mission_id
    for path in gone.iterdir():
        path.unlink()
    row = build_rows(spec, folder / 'missions')[1]
    assert row['status'] == 'not run' and row['tracking_rms_m'] is None


def test_csv_and_parquet_hold_the_same_table(batch):
    spec, folder = batch
    rows = build_rows(spec, folder / 'missions')
    csv_path, parquet_path = write_tables(rows, folder)
    table = pyarrow.parquet.read_table(parquet_path).to_pylist()
    assert table == rows
    with open(csv_path) as stream:
        read = list(csv.DictReader(stream))
    assert [r['mission_id'] for r in read] == [r['mission_id'] for r in rows]
    assert float(read[2]['tracking_rms_m']) == rows[2]['tracking_rms_m']
    assert 'wall_time_s' in TIMING_COLUMNS


def test_figures_per_factor_level_and_the_worst_missions(batch):
    spec, folder = batch
    rows = build_rows(spec, folder / 'missions')
    by_vehicle = {level[0]: level for level in level_rows(rows, 'vehicle')}
    assert by_vehicle['meam620'][1:4] == (2, 2, 1.0)
    assert by_vehicle['crazyflie'][1:4] == (2, 1, 0.5)
    assert by_vehicle['crazyflie'][4] == pytest.approx((0.003 + 0.004) / 2)
    worst = worst_missions(rows)
    assert worst[0]['status'] == 'failed'
    rms = [row['tracking_rms_m'] for row in worst[1:]]
    assert rms == sorted(rms, reverse=True)


def test_the_summary_is_self_contained(batch):
    spec, folder = batch
    rows = build_rows(spec, folder / 'missions')
    markdown, page = write_summary(rows, spec.factor_names, folder)
    text = page.read_text()
    assert 'src="http' not in text and '<link' not in text
    images = text.count('src="data:image/png;base64,')
    assert images == len(spec.factor_names)
    start = text.index('base64,') + len('base64,')
    assert base64.b64decode(text[start:text.index('"', start)])[:8] == b'\x89PNG\r\n\x1a\n'
    md = markdown.read_text()
    assert '4 missions: 3 succeeded, 1 did not (success rate 75.0%)' in md
    assert '## By vehicle' in md and '## Worst missions' in md
    for factor in spec.factor_names:
        assert (folder / 'plots' / f'{factor}.png').exists()
    assert 'goal refused: occupied' in md


@pytest.mark.parametrize('code, timed_out, report, status', [
    (0, False, {'reached_goal': True}, 'succeeded'),
    (1, False, {'reached_goal': False, 'failure': 'crashed into block 2'}, 'failed'),
    (1, True, None, 'timeout'),
    (2, False, None, 'refused'),
    (130, False, {'reached_goal': False}, 'interrupted'),
    (-9, False, None, 'failed'),
])
def test_the_outcome_of_an_exit_code_and_a_report(code, timed_out, report, status):
    outcome = outcome_of(code, timed_out, report, 'quad-fly: last line')
    assert outcome['status'] == status
    assert outcome['reason'] or status == 'succeeded'
    if status == 'failed' and report:
        assert outcome['reason'] == report['failure']
    assert not math.isnan(outcome['exit_code'])


def test_a_factor_an_included_mission_leaves_out_is_its_default_level(tmp_path):
    spec_path = tmp_path / 'spec.yaml'
    spec_path.write_text(yaml.safe_dump({'factors': {'seed': [1]},
                                         'include': [{'vehicle': 'crazyflie'}]}))
    spec = load_spec(spec_path)
    rows = build_rows(spec, tmp_path / 'missions')
    assert [row['vehicle'] for row in rows] == [None, 'crazyflie']
    assert [level[0] for level in level_rows(rows, 'seed')] == ['1', '(default)']
