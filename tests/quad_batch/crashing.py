"""Stand-ins for quad_batch.runner.run_mission in the Ray tests (sent to the workers by value):
a worker that dies on a mission's first attempt, and a mission whose function raises."""
import os
import pathlib


def crash_once(task):
    attempts = pathlib.Path(task.out_dir) / 'attempts'
    attempts.parent.mkdir(parents=True, exist_ok=True)
    count = len(attempts.read_text()) if attempts.exists() else 0
    attempts.write_text('x' * (count + 1))
    if task.mission_id == 'crashes-once' and count == 0:
        os._exit(9)  # the worker process dies: Ray retries the task
    if task.mission_id == 'raises':
        raise RuntimeError('the mission function failed')
    return {'outcome': {'status': 'succeeded', 'reason': '', 'exit_code': 0,
                        'mission_id': task.mission_id, 'domain_id': task.domain_id},
            'report': None}
