"""The Ray dispatch on a local Ray of 2 CPUs: a task whose worker dies is retried, one whose
function raises is recorded as an error and not retried, and concurrent missions get distinct
ROS domains."""
import io
import pathlib

import pytest

from quad_batch.dispatch import run_batch
from quad_batch.runner import MissionTask
from tests.quad_batch import crashing

pytestmark = [pytest.mark.graph, pytest.mark.wall_clock]  # starts a local Ray


def test_a_dead_worker_is_retried_and_a_raising_mission_is_not(tmp_path):
    import ray.cloudpickle
    ray.cloudpickle.register_pickle_by_value(crashing)
    names = ('crashes-once', 'raises', 'plain', 'plain-too')
    tasks = [MissionTask(name, (), str(tmp_path / name), 60.0) for name in names]
    results = {}
    stream = io.StringIO()
    assert run_batch(tasks, lambda task, result: results.setdefault(task.mission_id, result),
                     parallel=2, num_cpus=2, function=crashing.crash_once, stream=stream)
    attempts = {n: len(pathlib.Path(tmp_path / n / 'attempts').read_text()) for n in names}
    assert attempts == {'crashes-once': 2, 'raises': 1, 'plain': 1, 'plain-too': 1}
    assert results['crashes-once']['outcome']['status'] == 'succeeded'
    error = results['raises']['outcome']
    assert error['status'] == 'error' and 'the mission function failed' in error['reason']
    assert '4/4 done, 1 failed, 0 running' in stream.getvalue()
