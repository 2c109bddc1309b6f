"""The batch's small parts: ROS domain ids, the progress line, and that importing the package
neither imports nor starts Ray (only the command does)."""
import json
import subprocess
import sys

from quad_batch.domains import VALID_DOMAIN_IDS, DomainPool
from quad_batch.progress import BatchProgress


def test_concurrent_missions_get_distinct_valid_domains_and_give_them_back():
    pool = DomainPool(offset=100)
    taken = [pool.take() for _ in range(len(VALID_DOMAIN_IDS))]
    assert sorted(taken) == sorted(VALID_DOMAIN_IDS)
    assert all(0 <= d <= 101 or 215 <= d <= 232 for d in taken)
    assert len(pool) == 0
    pool.give_back(taken[3])
    assert pool.take() == taken[3]


def test_two_pools_side_by_side_start_apart():
    assert DomainPool(offset=1).take() != DomainPool(offset=2).take()


def test_the_progress_line_counts_and_estimates_the_time_left():
    progress = BatchProgress(total=10, skipped=2, started_at=100.0)
    assert 'ETA ?' in progress.line(now=100.0)
    progress.finished(True)
    progress.finished(False)
    progress.running = 2
    line = progress.line(now=160.0)  # 2 missions in 60 s, 6 left
    assert '4/10 done (2 from before), 1 failed, 2 running, ETA 3m00s' in line
    assert line.count('#') == int(24 * 4 / 10)


IMPORT_ALL = '''
import json, sys
import quad_batch.cli, quad_batch.spec, quad_batch.table, quad_batch.summary
import quad_batch.runner, quad_batch.core_engine, quad_batch.progress, quad_batch.domains
print(json.dumps(sorted({m.split('.')[0] for m in sys.modules} & {'ray', 'rclpy'})))
'''


def test_importing_the_package_imports_neither_ray_nor_rclpy():
    # Ray is started by the command only; the core engine flies without ROS.
    done = subprocess.run([sys.executable, '-c', IMPORT_ALL], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == []
