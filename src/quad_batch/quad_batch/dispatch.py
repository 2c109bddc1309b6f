"""Missions as Ray tasks: Ray is imported and started here only, by the command (importing
quad_batch starts nothing).

Local by default: `ray.init` starts Ray embedded in this process's session, with num_cpus the
missions flown at once, a small object store (a task returns a report of a few kB, never
arrays) and no dashboard. With an address (--address or RAY_ADDRESS) the same code joins an
existing cluster; every node then needs the same quadflight install.

A task is one mission (quad_batch.runner). Ray retries a task whose worker died (max_retries);
a mission that fails is a result like any other, recorded and not retried (retry_exceptions
off). At most `parallel` missions are in flight, each on a ROS domain of its own from the pool.
Ctrl-C (or SIGTERM) cancels the running tasks (each stops its quad-fly's process group), waits
for them a moment, forces what is left, and shuts Ray down; finished missions are kept.
"""
from __future__ import annotations

import collections
import os
import signal
import sys
import time
import typing

from quad_batch.domains import DomainPool
from quad_batch.progress import BatchProgress
from quad_batch.runner import SUCCEEDED, MissionTask, run_mission

OBJECT_STORE_BYTES = 100 * 1024 * 1024  # Ray refuses less than 75 MiB
MAX_RETRIES = 2       # re-runs of a task whose worker process died
PROGRESS_PERIOD_S = 5.0   # [s] between progress lines while nothing finishes
CANCEL_WAIT_S = 20.0  # [s] for cancelled tasks to stop their missions before they are forced


class Stopped(KeyboardInterrupt):
    """SIGTERM: stop the batch as Ctrl-C does."""


def _stop(signum, frame):
    raise Stopped(signal.Signals(signum).name)


def start_ray(address: typing.Optional[str], num_cpus: typing.Optional[int]):
    """Join the cluster at `address` (RAY_ADDRESS when None and set), else start Ray locally."""
    import ray
    address = address or os.environ.get('RAY_ADDRESS') or None
    if address:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(num_cpus=num_cpus, object_store_memory=OBJECT_STORE_BYTES,
                 include_dashboard=False, log_to_driver=False)
    return ray


def _crash_outcome(task: MissionTask, error: BaseException) -> dict:
    """The outcome of a task that returned nothing: its function raised (RayTaskError: the
    exception it raised, its `cause`), or its worker died more often than it was retried."""
    error = getattr(error, 'cause', None) or error
    reason = str(error).strip().splitlines()
    return {'outcome': {'status': 'error', 'reason': f'{type(error).__name__}: '
                        f'{reason[0] if reason else ""}', 'exit_code': None,
                        'mission_id': task.mission_id, 'engine': task.engine,
                        'wall_time_s': None},
            'report': None}


def _cancel(ray, running: dict) -> list:
    """Cancel every running task, give them CANCEL_WAIT_S to stop their missions, then force;
    returns the refs that ended by themselves meanwhile (a mission may have finished)."""
    refs, ended = list(running), []
    for ref in refs:
        ray.cancel(ref, force=False)
    deadline = time.monotonic() + CANCEL_WAIT_S
    while refs and time.monotonic() < deadline:
        ready, refs = ray.wait(refs, num_returns=len(refs), timeout=1.0)
        ended += ready
    for ref in refs:
        ray.cancel(ref, force=True)
    return ended


def _result(ray, ref, task: MissionTask) -> dict:
    try:
        return ray.get(ref)
    except ray.exceptions.TaskCancelledError:
        return None
    except ray.exceptions.RayError as error:  # retries used up, or unschedulable
        return _crash_outcome(task, error)


def run_batch(tasks: typing.Sequence[MissionTask], on_result: typing.Callable,
              parallel: typing.Optional[int], address: typing.Optional[str] = None,
              num_cpus: typing.Optional[int] = None, progress: BatchProgress | None = None,
              function=run_mission, stream=sys.stderr) -> bool:
    """Fly `tasks` on Ray, at most `parallel` at once (None: the cluster's CPUs; never more
    than the pool has domains), calling on_result(task, result) as each finishes; False when
    interrupted (the finished ones were all handed to on_result)."""
    ray = start_ray(address, num_cpus)
    # Ctrl-C and SIGTERM stop the batch. SIGINT is set here, not inherited: a process started in
    # the background of a script (nohup, `cmd &`, many CI runners) inherits it ignored, and the
    # batch then ran to its end through a Ctrl-C.
    previous = {sig: signal.signal(sig, handler) for sig, handler in (
        (signal.SIGTERM, _stop), (signal.SIGINT, signal.default_int_handler))}
    remote = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(function)
    progress = progress or BatchProgress(len(tasks))
    pool, pending, running = DomainPool(), collections.deque(tasks), {}
    parallel = min(parallel or max(1, int(ray.cluster_resources().get('CPU', 1))), len(pool))
    try:
        while pending or running:
            while pending and len(running) < parallel:
                task = pending.popleft()
                task = MissionTask(**{**task.__dict__, 'domain_id': pool.take()})
                running[remote.remote(task)] = task
            progress.running = len(running)
            ready, _ = ray.wait(list(running), num_returns=1, timeout=PROGRESS_PERIOD_S)
            for ref in ready:
                task = running.pop(ref)
                pool.give_back(task.domain_id)
                result = _result(ray, ref, task) or _crash_outcome(
                    task, RuntimeError('cancelled from outside the batch'))
                on_result(task, result)
                progress.finished(result['outcome']['status'] == SUCCEEDED)
            progress.running = len(running)
            print(progress.line(), file=stream, flush=True)
        return True
    except KeyboardInterrupt:
        print(f'quad-batch: stopping {len(running)} running missions', file=stream, flush=True)
        for ref in _cancel(ray, running):
            result = _result(ray, ref, running[ref])
            if result is not None and result['outcome']['status'] != 'interrupted':
                on_result(running[ref], result)
        return False
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        ray.shutdown()
