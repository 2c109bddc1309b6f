"""One mission of a batch, in whatever process runs it (a Ray worker): its outcome as a small
dict, and its report (no Ray, no rclpy here).

graph engine: `quad-fly --in-process` in a child process of its own process group, on its own
ROS_DOMAIN_ID with localhost discovery, its output in the mission's folder; past the wall-time
limit the group gets SIGINT (quad-fly then stops its nodes and still writes its report), and
SIGKILL if it has not ended a grace period later. The child also gets SIGKILL if the worker
dies (PR_SET_PDEATHSIG), so that a killed worker or a stopped batch leaves no process behind.
core engine: quad_batch.core_engine in this process.
"""
from __future__ import annotations

import ctypes
import dataclasses
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time
import typing

REPORT_FILE = 'report.json'
OUTCOME_FILE = 'outcome.json'
LOG_FILE = 'quad-fly.log'
GRACE_S = 15.0  # [s] after SIGINT for quad-fly to stop its nodes and write its report
PR_SET_PDEATHSIG = 1  # linux/prctl.h

SUCCEEDED, FAILED, TIMEOUT, REFUSED, INTERRUPTED = (
    'succeeded', 'failed', 'timeout', 'refused', 'interrupted')


@dataclasses.dataclass(frozen=True)
class MissionTask:
    """What a worker needs to fly one mission."""

    mission_id: str
    argv: typing.Tuple[str, ...]
    out_dir: str
    """the mission's folder (missions/<id> of the batch)"""
    timeout_s: float
    engine: str = 'graph'
    domain_id: int = 0


def _die_with_parent() -> None:
    """In the child before exec: SIGKILL when the parent dies (Linux; elsewhere nothing)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def _signal_group(process: subprocess.Popen, sig: int) -> None:
    try:
        os.killpg(process.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def stop_group(process: subprocess.Popen, grace_s: float = GRACE_S) -> None:
    """SIGINT the process group, then SIGKILL what is left after `grace_s`."""
    _signal_group(process, signal.SIGINT)
    try:
        process.wait(grace_s)
    except subprocess.TimeoutExpired:
        pass
    _signal_group(process, signal.SIGKILL)
    process.wait()


def mission_environment(domain_id: int) -> dict:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    env.pop('RAY_ADDRESS', None)
    return env


def _last_line(path: pathlib.Path) -> str:
    try:
        lines = [line for line in path.read_text(errors='replace').splitlines() if line.strip()]
    except OSError:
        return ''
    return lines[-1].strip() if lines else ''


def _run_graph(task: MissionTask, folder: pathlib.Path) -> tuple:
    """(exit code, timed out) of quad-fly --in-process."""
    command = [sys.executable, '-m', 'quad_bringup.mission.fly', *task.argv, '--in-process',
               '--out', str(folder)]
    with open(folder / LOG_FILE, 'w') as log:
        # In the mission's folder: `-m` puts the working directory first on sys.path, and the
        # worker's is the driver's (a folder holding a foxglove.py would shadow the SDK).
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, start_new_session=True, cwd=folder,
                                   env=mission_environment(task.domain_id),
                                   preexec_fn=_die_with_parent)
        try:
            return process.wait(task.timeout_s), False
        except subprocess.TimeoutExpired:
            stop_group(process)
            return process.returncode, True
        except BaseException:  # cancelled (KeyboardInterrupt from ray.cancel) or dying
            stop_group(process, grace_s=2.0)
            raise


def _run_core(task: MissionTask, folder: pathlib.Path) -> tuple:
    from quad_batch.core_engine import CoreEngineError, fly_core
    from quad_bringup.mission.mission import MissionError
    from quad_common.cli import UsageError
    try:
        code = fly_core(task.argv, folder, timeout_s=task.timeout_s)
    except (CoreEngineError, MissionError, UsageError) as error:
        (folder / LOG_FILE).write_text(f'quad-batch core engine: {error}\n')
        return 2, False
    report = json.loads((folder / REPORT_FILE).read_text())
    return code, report.get('failure') == 'wall-time limit reached'


def outcome_of(code: int, timed_out: bool, report: typing.Optional[dict], log_line: str) -> dict:
    """status and reason of a finished mission from its exit code and report."""
    if timed_out:
        status, reason = TIMEOUT, 'wall-time limit reached'
    elif code == 0 and report is not None and report.get('reached_goal'):
        status, reason = SUCCEEDED, ''
    elif code == 2:
        status, reason = REFUSED, log_line or 'quad-fly refused the mission'
    elif code == 130 or code == -signal.SIGINT:
        status, reason = INTERRUPTED, 'interrupted'
    else:
        status = FAILED
        reason = (report or {}).get('failure') or log_line or f'exit code {code}'
    return {'status': status, 'reason': reason, 'exit_code': code}


def run_mission(task: MissionTask) -> dict:
    """Fly one mission; {'outcome': ..., 'report': report.json or None}. The mission's folder
    is emptied first: a retried task starts afresh."""
    folder = pathlib.Path(task.out_dir)
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    began = time.monotonic()
    runner = _run_core if task.engine == 'core' else _run_graph
    code, timed_out = runner(task, folder)
    wall_s = time.monotonic() - began
    report_path = folder / REPORT_FILE
    report = json.loads(report_path.read_text()) if report_path.exists() else None
    outcome = outcome_of(code, timed_out, report, _last_line(folder / LOG_FILE))
    outcome.update(mission_id=task.mission_id, wall_time_s=wall_s, engine=task.engine,
                   host=os.uname().nodename)
    return {'outcome': outcome, 'report': report}


def write_outcome(folder, result: dict) -> None:
    """The mission's report (if the worker's folder was elsewhere) and its outcome: a mission
    with an outcome file is done (quad-batch --resume skips it)."""
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if result['report'] is not None and not (folder / REPORT_FILE).exists():
        (folder / REPORT_FILE).write_text(json.dumps(result['report'], indent=2) + '\n')
    (folder / OUTCOME_FILE).write_text(json.dumps(result['outcome'], indent=2) + '\n')


def is_done(folder) -> bool:
    path = pathlib.Path(folder) / OUTCOME_FILE
    if not path.exists():
        return False
    try:
        return json.loads(path.read_text()).get('status') != INTERRUPTED
    except (OSError, ValueError):
        return False
