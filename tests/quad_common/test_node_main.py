"""run_node ends a node cleanly on SIGINT and SIGTERM: exit code 0, close() called, no traceback
(rclpy's own handler would shut the context down under a running callback)."""
import pathlib
import signal
import subprocess
import sys
import time

import pytest

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]


@pytest.mark.ros
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_a_busy_node_cleanly(sig):
    child = subprocess.Popen([sys.executable, '-m', 'tests.quad_common.busy_node'],
                             cwd=REPOSITORY, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True)
    assert child.stdout.readline().strip() == 'busy_node: ready'
    time.sleep(1.0)
    child.send_signal(sig)
    output, _ = child.communicate(timeout=20)
    assert child.returncode == 0, output
    assert 'busy_node: closed' in output
    for word in ('Traceback', 'FATAL', 'Exception'):
        assert word not in output, output
