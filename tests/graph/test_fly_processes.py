"""quad-fly with every node in its own process: the exit code, the report, the bag, no orphans,
and the failure paths ending cleanly with a report saying why."""
import os
import pathlib
import signal
import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import trajectory_from_msg
from tests.fixtures import SEALED_GOAL
from tests.graph import scenes
from tests.graph.flights import (GRAPH_TOPICS, assert_no_survivors, bag_messages, read_until,
                                 report_of, start_quad_fly)

pytestmark = [pytest.mark.ros, pytest.mark.graph]
FLIGHT_TIMEOUT_S = 240


def test_separate_processes_fly_record_and_leave_no_orphans(tmp_path):
    process = start_quad_fly('--record', '--out', tmp_path)
    output, _ = process.communicate(timeout=FLIGHT_TIMEOUT_S)
    assert process.returncode == 0, output
    report = report_of(tmp_path)
    assert report['reached_goal'] and report['mode'] == 'separate processes, lock-step'
    assert set(report['processes']) == {'quad_planner', 'quad_trajectory', 'quad_control',
                                        'quad_sim', 'quad_recorder'}
    assert_no_survivors(report)
    assert report['bag']['lost_messages'] == {}, 'the recorder lost messages'
    assert report['odom_messages_lost'] == 0
    messages = bag_messages(tmp_path / 'bag')
    assert not [topic for topic in GRAPH_TOPICS if not messages.get(topic)]
    trajectory = messages['/trajectory'][-1][1]
    assert trajectory_from_msg(trajectory).duration == pytest.approx(
        report['trajectory_duration_s'])
    assert len(messages['/planned_path'][-1][1].poses) == report['num_waypoints']
    # Lock-step: one command per odometry stamp, none lost while both were recorded (each topic
    # is recorded from the moment its subscription matched), in order.
    odom = [stamp_to_nanoseconds(m.header.stamp) for _, m in messages['/odom']]
    commands = [stamp_to_nanoseconds(m.header.stamp) for _, m in messages['/cmd_rotor_speeds']]
    assert odom == sorted(odom) and commands == sorted(commands)
    assert set(np.diff(odom)) == {2_000_000}, 'an /odom message is missing from the bag'
    first, last = max(odom[0], commands[0]), min(odom[-1], commands[-1])
    assert last - first > 10e9
    assert [c for c in commands if first <= c <= last] == [o for o in odom if first <= o <= last]
    with Reader(tmp_path / 'bag') as reader:
        assert reader.message_count == sum(len(v) for v in messages.values())


def quad_topic_pub(values: str) -> subprocess.CompletedProcess:
    """The README's command, exactly: quad-topic pub --once /goal_pose ..."""
    return subprocess.run(
        [str(pathlib.Path(sys.prefix) / 'bin' / 'quad-topic'), 'pub', '--once', '/goal_pose',
         'geometry_msgs/msg/PoseStamped', values], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize('mode', [['--in-process', '--lock-step'],
                                  pytest.param(['--record'], marks=pytest.mark.wall_clock)],
                         ids=['in-process', 'separate-processes-recorded'])
def test_goals_from_quad_topic_are_flown_until_ctrl_c(tmp_path, mode):
    # Separate processes with a recorder: /goal_pose has two subscribers besides the planner's
    # ... and --once must still reach the planner. In real time, as the README runs it
    # (--wait-for-goal's default): lock-step would keep both cores busy with the sim and the
    # controller, and five processes starved that way discover a new participant seconds late
    # on a machine this small (measured: 3 first goals of 12 lost, at a load of 8). One process
    # discovers quickly even in lock-step, which keeps the test short.
    process = start_quad_fly(*mode, '--wait-for-goal', '--out', tmp_path)
    lines = []
    read_until(process, 'flying the goals published on /goal_pose', lines)
    for number, (x, y, z) in enumerate(((4.0, 4.0, 2.0), (4.5, 1.5, 1.0)), start=1):
        sent = quad_topic_pub(f'{{header: {{frame_id: map}}, pose: {{position: '
                              f'{{x: {x}, y: {y}, z: {z}}}}}}}')
        assert sent.returncode == 0, sent.stderr
        read_until(process, f'goal {number} ({x:g}, {y:g}, {z:g}) (graph) reached', lines)
    bad = quad_topic_pub('{header: {frame_id: map}, pose: {position: {x: .nan, y: 1, z: 1}}}')
    assert bad.returncode == 0, bad.stderr
    read_until(process, 'goal 3 (nan, 1, 1) (graph) refused', lines)
    assert process.poll() is None, 'a bad goal does not end the session'
    process.send_signal(signal.SIGINT)
    output, _ = process.communicate(timeout=FLIGHT_TIMEOUT_S)
    assert process.returncode == 0, ''.join(lines) + output
    report = report_of(tmp_path)
    assert report['goal'] == [4.5, 1.5, 1.0] and report['reached_goal']
    assert [g['outcome'] for g in report['goals']] == ['reached', 'reached', 'refused']
    assert report['final_distance_to_goal_m'] <= 0.05
    assert_no_survivors(report)


@pytest.mark.parametrize('args, words', [
    (['--goal', '1.6', '1.5', '1.0'], 'inside an obstacle'),
    (['--world', SEALED_GOAL], 'no collision-free path'),
], ids=['goal-in-obstacle', 'unreachable-goal'])
def test_planning_failures_end_with_exit_1_and_say_why(tmp_path, args, words):
    process = start_quad_fly('--in-process', '--out', tmp_path, *args)
    output, _ = process.communicate(timeout=FLIGHT_TIMEOUT_S)
    assert process.returncode == 1, output
    report = report_of(tmp_path)
    assert not report['reached_goal'] and words in report['failure']
    assert 'Traceback' not in output


def pid_of(line: str) -> int:
    return int(line.split('(pid ')[1].rstrip(')\n'))


def test_the_simulator_killed_mid_flight_ends_the_mission_and_closes_the_bag(tmp_path):
    """The sim's death ends the mission as the world ending would: no restart, the report says
    why, every other node is stopped, and the bag is closed with the flight."""
    process = start_quad_fly('--record', '--out', tmp_path)
    lines = []
    sim = read_until(process, 'started quad_sim', lines)
    # The second progress line: the recorder has had its time to find /trajectory, however
    # loaded the machine (it polls discovery every 0.1 s of a starved executor).
    for _ in range(2):
        read_until(process, '[flying]', lines)
    os.kill(pid_of(sim), signal.SIGKILL)
    output, _ = process.communicate(timeout=FLIGHT_TIMEOUT_S)
    assert process.returncode == 1, ''.join(lines) + output
    report = report_of(tmp_path)
    assert report['failure'].startswith('quad_sim exited with code -9'), report['failure']
    assert report['restarts'] == []
    assert report['processes']['quad_sim']['ended'] == 'exited'
    assert_no_survivors(report)
    messages = bag_messages(tmp_path / 'bag')
    assert messages['/odom'] and messages['/trajectory'], 'the bag was closed with the flight'


@pytest.mark.parametrize('mode', [[], pytest.param(['--realtime'], marks=pytest.mark.wall_clock)],
                         ids=['lock-step', 'real-time'])
def test_a_controller_killed_mid_flight_is_restarted_and_the_mission_reaches_its_goal(
        tmp_path, mode):
    """kill -9 of the controller mid-flight: quad-fly restarts it, the new one takes the
    trajectory in force from the latched /trajectory, and the mission reaches its goal. In
    lock-step no sim time passes while it is down (the sim waits for its command); in real
    time the vehicle rides its failsafe until it is back."""
    # The open room of the scenario tests: in real time the vehicle drifts on while it levels
    # itself, and stops its motors 2 s after the last command (a restart on this machine takes
    # about that long), so it needs room around its line.
    world = scenes.write_scene(tmp_path, 'room', scenes.field())
    process = start_quad_fly('--out', tmp_path / 'out', '--world', world, *mode)
    lines = []
    controller = read_until(process, 'started quad_control', lines)
    for _ in range(2):
        read_until(process, '[flying]', lines)
    os.kill(pid_of(controller), signal.SIGKILL)
    read_until(process, 'quad_control exited with code -9', lines)
    back = read_until(process, 'quad_control back after', lines)
    output, _ = process.communicate(timeout=FLIGHT_TIMEOUT_S)
    everything = ''.join(lines) + output
    report = report_of(tmp_path / 'out')
    restart, = report['restarts']
    assert restart['node'] == 'quad_control' and restart['reason'] == 'exited with code -9'
    assert restart['downtime_s'] > 0 and restart['pid'] != pid_of(controller), back
    assert f'restarted quad_control at sim {restart["died_sim_time_s"]:.2f} s' in everything
    if not mode:
        # The sim waited: at most the one period it was stepping when the controller died.
        assert restart['sim_time_down_s'] <= 0.002 + 1e-9, restart
        assert report['failsafe'] == []
        assert process.returncode == 0, everything
        assert report['reached_goal'] and report['final_distance_to_goal_m'] <= 0.05
    else:
        # Real time: the sim went on; once the command was older than command_timeout_s the
        # vehicle levelled itself (and stopped its motors if the restart took over 2 s).
        assert restart['sim_time_down_s'] > 0.5, restart
        assert report['failsafe'][0]['stage'] == 'levelling', report['failsafe']
        assert 'vehicle failsafe: levelling' in everything
        assert all(stage['until_time_s'] is not None for stage in report['failsafe']), \
            'the failsafe handed back to the restarted controller'
    assert_no_survivors(report)


@pytest.mark.wall_clock
def test_ctrl_c_ends_everything_and_keeps_what_was_recorded(tmp_path):
    process = start_quad_fly('--record', '--out', tmp_path)
    lines = []
    read_until(process, '[flying]', lines)
    process.send_signal(signal.SIGINT)
    output, _ = process.communicate(timeout=FLIGHT_TIMEOUT_S)
    assert process.returncode == 130, ''.join(lines) + output
    report = report_of(tmp_path)
    assert report['failure'] == 'interrupted' and not report['reached_goal']
    assert_no_survivors(report)
    stamps = [m.header.stamp.sec for _, m in bag_messages(tmp_path / 'bag')['/odom']]
    assert stamps and np.all(np.diff(stamps) >= 0)


@pytest.mark.parametrize('args, words', [
    (['--goal', '9', '9', '9'], 'outside the world bounds'),
    (['--world', '/nonexistent/world.json'], 'world.json'),
    (['--total-time', '-1'], 'total-time'),
    (['--params', '/nonexistent/params.yaml'], 'params.yaml'),
])
def test_bad_missions_exit_2_before_starting_anything(tmp_path, args, words):
    process = start_quad_fly('--out', tmp_path / 'out', *args)
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 2, output
    assert words in output and 'Traceback' not in output
    assert not (tmp_path / 'out').exists(), 'nothing is started or written'


@pytest.mark.wall_clock
def test_a_hung_controller_is_found_by_its_heartbeat_killed_and_restarted(tmp_path):
    """SIGSTOP freezes the controller as a hang would (its process lives, its DDS lease too):
    its heartbeat stops, quad-fly kills it after --hang-timeout and starts it again."""
    world = scenes.write_scene(tmp_path, 'room', scenes.field())
    process = start_quad_fly('--out', tmp_path / 'out', '--world', world, '--hang-timeout', '3')
    lines = []
    controller = read_until(process, 'started quad_control', lines)
    for _ in range(2):
        read_until(process, '[flying]', lines)
    os.kill(pid_of(controller), signal.SIGSTOP)
    read_until(process, 'quad_control hung: no heartbeat for', lines)
    read_until(process, 'quad_control back after', lines)
    output, _ = process.communicate(timeout=FLIGHT_TIMEOUT_S)
    report = report_of(tmp_path / 'out')
    assert process.returncode == 0, ''.join(lines) + output
    restart, = report['restarts']
    assert restart['reason'].startswith('hung (no heartbeat for'), restart
    assert restart['sim_time_down_s'] <= 0.002 + 1e-9, ''.join(lines) + output
    assert report['reached_goal']
    assert_no_survivors(report)


@pytest.mark.parametrize('node', ['quad_trajectory', 'quad_planner'])
def test_a_planner_or_trajectory_server_killed_mid_flight_comes_back_resending_nothing(
        tmp_path, node):
    """The new node takes the graph's latched state and sends nothing already in force (the
    trajectory server does not build the planner's latched path again, the planner does not
    plan again), and serves the next goal: one plan and one trajectory per goal, both reached.
    A world update came before the death (a crate in a corner, off the path): a restarted
    planner, which starts from the world file, gets it again from quad-fly."""
    crate = {'time': 0.5,
             'add_blocks': [{'name': 'crate', 'extents': [7.5, 7.9, 3.5, 3.9, 0.0, 0.4]}]}
    world = scenes.write_scene(tmp_path, 'room', scenes.field([crate]))
    there, back = scenes.FIELD_GOAL, scenes.FIELD_START
    process = start_quad_fly('--out', tmp_path / 'out', '--world', world,
                             '--goal', *there, '--goal', *back)
    lines = []
    started = read_until(process, f'started {node}', lines)
    for _ in range(2):
        read_until(process, '[flying]', lines)
    os.kill(pid_of(started), signal.SIGKILL)
    read_until(process, f'{node} exited with code -9', lines)
    output, _ = process.communicate(timeout=FLIGHT_TIMEOUT_S)
    report = report_of(tmp_path / 'out')
    assert process.returncode == 0, ''.join(lines) + output
    restart, = report['restarts']
    assert restart['node'] == node and restart['downtime_s'] > 0, restart
    assert [g['outcome'] for g in report['goals']] == ['reached', 'reached']
    assert len(report['trajectories']) == 2, 'a trajectory was sent again'
    assert [r['trigger'] for r in report['replans']] == ['goal', 'goal'], report['replans']
    assert report['final_distance_to_goal_m'] <= 0.05
    everything = ''.join(lines) + output
    resent = '1 world update(s) sent again to the restarted planner' in everything
    assert resent == (node == 'quad_planner'), everything
    assert_no_survivors(report)
