"""The children of quad-fly: the lock-step loop's processes run below the planner's priority."""
import os
import subprocess

import pytest

from quad_bringup.mission import launch
from quad_bringup.mission.mission import build_mission
from quad_bringup.mission.processes import _child_setup
from quad_common import names


def test_a_child_starts_at_the_given_niceness_below_its_parent():
    child = subprocess.Popen(['sleep', '10'], preexec_fn=_child_setup(7))
    try:
        assert os.getpriority(os.PRIO_PROCESS, child.pid) == min(os.nice(0) + 7, 19)
    finally:
        child.kill()
        child.wait()


@pytest.mark.parametrize('real_time_factor, lowered', [(None, True), (1.0, False)],
                         ids=['lock-step', 'real-time'])
def test_only_the_lock_step_loop_runs_lowered(tmp_path, monkeypatch, real_time_factor, lowered):
    started = {}

    class Recorded:
        def __init__(self, name, package, script, arguments, log_path, env=None, niceness=0):
            started[name] = niceness

    monkeypatch.setattr(launch, 'NodeProcess', Recorded)
    mission = build_mission(out_dir=tmp_path, real_time_factor=real_time_factor)
    launch.ProcessGraph(mission, tmp_path)
    loop = {names.SIM_NODE, names.CONTROLLER_NODE}
    assert set(started) == set(mission.node_names)
    for name, niceness in started.items():
        expected = launch.LOOP_NICENESS if lowered and name in loop else 0
        assert niceness == expected, name
