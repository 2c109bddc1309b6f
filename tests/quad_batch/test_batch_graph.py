"""One small real batch on a local Ray with 2 CPUs: four short default-world missions of the
graph engine, one of them failing (its goal lies inside a block). The first run is stopped with
SIGINT once a mission has succeeded (one mission at a time, so that some are still to fly): the
finished missions are kept and no process is left. The
second run resumes: it flies only the missions not done (one that succeeded before is made
undone, and flies to the same row apart from its timings and the micrometres of its switch
phase), and the table and summary cover all
four."""
import csv
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest
import yaml

from quad_batch.table import TIMING_COLUMNS

pytestmark = [pytest.mark.graph, pytest.mark.wall_clock]

HOP = '--goal 0.4 1.0 1.0 --total-time 2'  # [m], [s]: half a metre from the default start
INSIDE_A_BLOCK = '--goal 1.6 1.5 1.0'       # block 0 of the default world spans it
# The time optimisation's wall-time budget (30 ms) is met at another iterate under load, and the
# re-flown mission would then track another trajectory: with a budget it never reaches, its
# step tolerance stops it (docs/batch.md, reproducibility).
NO_WALL_BUDGET = {'quad_trajectory': {'ros__parameters': {'time_budget_s': 30.0}}}
SPEC = {'factors': {'seed': [1, 2], 'options': [HOP, INSIDE_A_BLOCK],
                    'params': ['no_wall_budget.yaml']},
        'exclude': [{'seed': 2, 'options': INSIDE_A_BLOCK}],
        'include': [{'seed': 3, 'options': HOP, 'params': 'no_wall_budget.yaml'}],
        'timeout_s': 240}
RUN_TIMEOUT_S = 420
# A graph mission flown again gives the same row but for its timings and, in its figures, the
# phase of its switch time within the 2 ms control period: the planner switches its latency
# budget ahead at the measured sim rate, a wall-clock figure, so the trajectory starts between
# control ticks at another offset each run and the controller samples its reference at other
# points of it (docs/batch.md). On this hop that spread 2 um of tracking error over three runs;
# 10 um bounds it with margin and still fails a flight that tracks or ends differently.
FIGURES = ('tracking_rms_m', 'tracking_max_m', 'min_clearance_m', 'final_distance_m')
SWITCH_PHASE_SPREAD_M = 1e-5


def quad_batch(*args):
    """quad-batch started as from the background of a script (nohup, `cmd &`, CI runners),
    which starts it with SIGINT ignored: it must stop on Ctrl-C all the same."""
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    return subprocess.Popen([sys.executable, '-m', 'quad_batch.cli', *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))


def outcomes(missions: pathlib.Path) -> dict:
    found = {}
    for path in missions.glob('*/outcome.json'):
        found[path.parent.name] = json.loads(path.read_text())
    return found


def wait_for_success(process, missions: pathlib.Path, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and process.poll() is None:
        if any(o['status'] == 'succeeded' for o in outcomes(missions).values()):
            return
        time.sleep(0.5)
    pytest.fail(f'no mission succeeded in {timeout_s} s: {process.communicate()[0][-3000:]}')


def processes_naming(text: str) -> list:
    """Command lines of live processes that mention `text` (our out dir, in each quad-fly's
    --out), this test's own processes aside."""
    found = []
    for proc in pathlib.Path('/proc').iterdir():
        if not proc.name.isdigit() or int(proc.name) == os.getpid():
            continue
        try:
            line = (proc / 'cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
        except OSError:
            continue
        if text in line:
            found.append(f'{proc.name}: {line[:200]}')
    return found


def rows(out: pathlib.Path) -> dict:
    with open(out / 'missions.csv') as stream:
        return {row['mission_id']: row for row in csv.DictReader(stream)}


def test_a_small_batch_stops_on_sigint_and_resumes(tmp_path):
    spec = tmp_path / 'spec.yaml'
    spec.write_text(yaml.safe_dump(SPEC))
    (tmp_path / 'no_wall_budget.yaml').write_text(yaml.safe_dump(NO_WALL_BUDGET))
    out = tmp_path / 'batch'
    missions = out / 'missions'
    # One mission at a time, so that the SIGINT (at most half a second after the first success)
    # comes while the next is flying and before the last.
    first = quad_batch(str(spec), '--out', str(out), '--max-parallel', '1')
    wait_for_success(first, missions, RUN_TIMEOUT_S)
    first.send_signal(signal.SIGINT)
    log = first.communicate(timeout=120)[0]
    assert first.returncode == 130, log[-3000:]
    assert processes_naming(str(out)) == []
    kept = outcomes(missions)
    assert kept and all(o['status'] in ('succeeded', 'failed') for o in kept.values())
    before = rows(out)
    assert len(before) == 4
    assert sum(row['status'] == 'not run' for row in before.values()) == 4 - len(kept)

    redo = next(mid for mid, o in kept.items() if o['status'] == 'succeeded')
    (missions / redo / 'outcome.json').unlink()
    second = quad_batch(str(spec), '--out', str(out), '--max-parallel', '2', '--resume')
    log = second.communicate(timeout=RUN_TIMEOUT_S)[0]
    assert second.returncode == 1, log[-3000:]  # one mission failed
    assert f'4 missions, {4 - len(kept) + 1} to fly' in log
    after = rows(out)
    assert [row['status'] for row in after.values()].count('succeeded') == 3
    failed, = (row for row in after.values() if row['status'] == 'failed')
    assert json.loads(failed['options'] if failed['options'].startswith('"') else
                      json.dumps(failed['options'])) == INSIDE_A_BLOCK
    assert failed['reason'] and failed['reached'] == 'False'
    again, first_time = after[redo], before[redo]
    exact = [k for k in again if k not in TIMING_COLUMNS + FIGURES]
    assert {k: again[k] for k in exact} == {k: first_time[k] for k in exact}
    for key in FIGURES:
        assert abs(float(again[key]) - float(first_time[key])) <= SWITCH_PHASE_SPREAD_M, key
    assert float(again['tracking_rms_m']) < 0.01
    for name in ('missions.parquet', 'summary.md', 'summary.html'):
        assert (out / name).exists()
    assert 'quad-batch: [' in log and 'ETA' in log
