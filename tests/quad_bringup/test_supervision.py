"""quad-fly's restart rules (quad_bringup.mission.supervision), without ROS: which nodes come
back, how often, what the report says of each restart, and which heartbeat is too old."""
import pytest

from quad_bringup.mission.supervision import Heartbeats, Supervisor


def test_the_three_nodes_of_the_chain_are_restarted_up_to_the_limit_and_the_sim_never():
    supervisor = Supervisor(restart_limit=2)
    assert supervisor.may_restart('quad_control') and supervisor.may_restart('quad_planner')
    assert supervisor.may_restart('quad_trajectory') and not supervisor.may_restart('quad_sim')
    for attempt in range(2):
        supervisor.restarted('quad_control', 'exited with code -9', 10.0 + attempt, 1.0, 100)
    assert supervisor.count('quad_control') == 2 and not supervisor.may_restart('quad_control')
    assert supervisor.may_restart('quad_planner'), 'the limit is per node'
    assert supervisor.why_not('quad_control', 'exited with code -9') == (
        'quad_control exited with code -9 after 2 restarts (limit 2, quad-fly --restarts)')
    assert supervisor.why_not('quad_sim', 'exited with code -9') == 'quad_sim exited with code -9'
    assert not Supervisor(restart_limit=0).may_restart('quad_control')
    with pytest.raises(ValueError):
        Supervisor(restart_limit=-1)


def test_a_restart_reports_its_downtime_in_wall_and_sim_time_once_the_node_is_back():
    supervisor = Supervisor()
    supervisor.killed('quad_planner', 'hung (no heartbeat for 10.2 s): killed')
    reason = supervisor.reason('quad_planner', -9)
    assert reason == 'hung (no heartbeat for 10.2 s): killed'
    assert supervisor.reason('quad_planner', -9) == 'exited with code -9', 'told once'
    record = supervisor.restarted('quad_planner', reason, 100.0, 3.5, 4242)
    assert supervisor.pending() == [record]
    assert record.as_dict()['downtime_s'] is None
    supervisor.back(record, 102.5, 3.5)
    assert supervisor.pending() == []
    assert record.as_dict() == {
        'node': 'quad_planner', 'reason': reason, 'pid': 4242, 'died_sim_time_s': 3.5,
        'back_sim_time_s': 3.5, 'downtime_s': 2.5, 'sim_time_down_s': 0.0}


def test_a_node_that_stops_beating_is_hung_and_one_never_heard_is_not():
    heartbeats = Heartbeats(timeout_s=5.0)
    heartbeats.beat('quad_control', 0.0)
    heartbeats.beat('quad_sim', 0.0)
    heartbeats.beat('quad_sim', 4.0)
    assert heartbeats.hung(3.0) == []
    assert heartbeats.hung(6.0) == [('quad_control', 6.0)]
    heartbeats.forget('quad_control')  # restarted: watched again once it beats
    assert heartbeats.hung(100.0) == [('quad_sim', 96.0)]
