"""The orchestrator's judgement of a mission (mission.progress, no ROS graph): goals in
order, goals from other nodes, refusals, blocked goals, scripted events, replans and their
latency, Ctrl-C, and a stuck graph."""
import math

import numpy as np
import pytest
from quad_msgs.msg import ControlStatus, PlannerStatus, SimStatus, TrajectoryStatus

from quad_bringup.mission.flight_log import Outcome
from quad_bringup.mission.monitor_criteria import SettleCriteria
from quad_bringup.mission.progress import MissionProgress, Phase
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.trajectories import trajectory_to_msg
from quad_trajectory.builder import build_trajectory
from quad_world.updates import WorldEvent
from quad_world.world import Block

CRITERIA = SettleCriteria(settle_time_s=0.5, settle_timeout_s=5.0)
G1, G2 = (1.0, 0.0, 1.0), (2.0, 0.0, 1.0)


def planner_status(state, goal, switch_ns=0, trigger=PlannerStatus.TRIGGER_GOAL, version=0,
                   error=PlannerStatus.ERROR_NONE, message=''):
    msg = PlannerStatus(state=state, trigger=trigger, error_code=error, message=message,
                        world_version=version, switch_time=nanoseconds_to_stamp(switch_ns))
    msg.goal.x, msg.goal.y, msg.goal.z = (math.nan,) * 3 if goal is None else goal
    return msg


def control_status(accepted_ns=0, in_force_ns=0, start_s=None, dropped=0, dropped_ns=0,
                   state=ControlStatus.TRACKING):
    return ControlStatus(state=state, accepted_stamp=nanoseconds_to_stamp(accepted_ns),
                         trajectory_stamp=nanoseconds_to_stamp(in_force_ns),
                         accepted_start_s=accepted_ns * 1e-9 if start_s is None else start_s,
                         dropped_trajectories=dropped,
                         last_dropped_stamp=nanoseconds_to_stamp(dropped_ns))


def line(start, goal):
    """A trajectory at rest from `start` to `goal` [m] (about 2 s for 1 m)."""
    return build_trajectory(np.array([start, goal]), ).trajectory


def planned(progress, goal, switch_ns, start, wall=0.0, trigger=PlannerStatus.TRIGGER_GOAL):
    """The planner answers `goal` and the graph puts its trajectory in force."""
    progress.on_planner_status(planner_status(PlannerStatus.SUCCEEDED, goal, switch_ns, trigger),
                               switch_ns, wall)
    trajectory = line(start, goal)
    progress.on_trajectory(trajectory_to_msg(trajectory, nanoseconds_to_stamp(switch_ns)))
    progress.on_trajectory_status(TrajectoryStatus(state=TrajectoryStatus.SUCCEEDED,
                                                   switch_time=nanoseconds_to_stamp(switch_ns)))
    progress.on_control_status(control_status(switch_ns), wall + 0.01)
    return trajectory


def hover_at(progress, position, from_ns, seconds=1.0):
    """The vehicle still at `position` for `seconds` of sim time, judged every 10 ms."""
    for now_ns in range(from_ns, from_ns + round(seconds * 1e9), 10_000_000):
        progress.judge(now_ns, position, (0.0, 0.0, 0.0))


def test_goals_are_flown_in_order_and_each_is_reached_after_settling():
    progress = MissionProgress([G1, G2], criteria=CRITERIA)
    assert np.array_equal(progress.next_goal(0, 0.0), G1)
    assert not progress.goal_done(), 'the first goal is not answered yet'
    trajectory = planned(progress, G1, 100_000_000, (0.0, 0.0, 1.0), wall=0.0)
    assert progress.current.outcome is Outcome.FLYING
    end_ns = 100_000_000 + round(trajectory.duration * 1e9)
    progress.judge(end_ns - 1_000_000, (0.9, 0.0, 1.0), (0.1, 0.0, 0.0))
    assert progress.phase is Phase.FLYING
    hover_at(progress, (1.0, 0.0, 1.0), end_ns, 0.45)
    assert progress.current.outcome is Outcome.FLYING, 'settling takes 0.5 s'
    hover_at(progress, (1.0, 0.0, 1.0), end_ns + 450_000_000, 0.1)
    assert progress.current.outcome is Outcome.REACHED and progress.goal_done()
    assert np.array_equal(progress.next_goal(end_ns, 5.0), G2)
    replan = progress.replans[0]
    assert replan.trigger == 'goal' and replan.outcome == 'in force'
    assert replan.latency_s == pytest.approx(0.01)


def test_a_refused_goal_from_another_node_changes_nothing_and_does_not_end_the_mission():
    progress = MissionProgress([G1], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    trajectory = planned(progress, G1, 100_000_000, (0.0, 0.0, 1.0))
    progress.on_planner_status(planner_status(
        PlannerStatus.FAILED, None, error=PlannerStatus.ERROR_INVALID_GOAL,
        message='goal (nan, 1, 1) is not a finite point'), 200_000_000, 1.0)
    mission, refused = progress.goals
    assert refused.source == 'graph' and refused.outcome is Outcome.REFUSED
    assert 'not a finite point' in refused.reason and refused.as_dict()['position'] is None
    assert progress.current is mission and mission.outcome is Outcome.FLYING
    hover_at(progress, G1, 100_000_000 + round(trajectory.duration * 1e9))
    progress.conclude()
    assert progress.final_goal() is mission and progress.phase is Phase.SUCCEEDED


def refuse(progress, goal, now_ns, wall, message='goal is inside an obstacle'):
    progress.on_planner_status(planner_status(
        PlannerStatus.FAILED, goal, error=PlannerStatus.ERROR_GOAL_OCCUPIED, message=message),
        now_ns, wall)


def test_an_event_goal_refused_1_s_into_the_flight_leaves_the_goal_in_force():
    """The issue's scene: a second goal, inside an obstacle, comes 1 s into the flight; the
    planner refuses it, the vehicle reaches the first goal, and the mission succeeded."""
    inside = (3.5, 0.5, 1.0)
    progress = MissionProgress([G1], [WorldEvent(1.0, 0, goal=inside)], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    trajectory = planned(progress, G1, 100_000_000, (0.0, 0.0, 1.0))
    assert len(progress.due_events(1_000_000_000, 1.0)) == 1
    refuse(progress, inside, 1_000_000_000, 1.0)
    first, second = progress.goals
    assert second.source == 'event' and second.outcome is Outcome.REFUSED
    assert progress.current is first and first.outcome is Outcome.FLYING
    hover_at(progress, G1, 100_000_000 + round(trajectory.duration * 1e9))
    progress.conclude()
    assert progress.phase is Phase.SUCCEEDED and progress.failure == ''
    assert progress.final_goal() is first and progress.refused_goals() == [second]


def test_a_refused_last_mission_goal_ends_on_the_goal_before_it():
    progress = MissionProgress([G1, G2], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    trajectory = planned(progress, G1, 100_000_000, (0.0, 0.0, 1.0))
    end_ns = 100_000_000 + round(trajectory.duration * 1e9)
    hover_at(progress, G1, end_ns)
    assert progress.goal_done()
    progress.next_goal(end_ns + 1_000_000_000, 5.0)
    refuse(progress, G2, end_ns + 1_000_000_000, 5.0)
    progress.conclude()
    assert progress.phase is Phase.SUCCEEDED
    assert [g.outcome for g in progress.goals] == [Outcome.REACHED, Outcome.REFUSED]


def test_a_mission_whose_every_goal_is_refused_fails_on_the_last():
    progress = MissionProgress([G1], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    refuse(progress, G1, 0, 0.0)
    progress.conclude()
    assert progress.phase is Phase.FAILED
    assert progress.failure == 'goal (1, 0, 1) refused: planner: goal is inside an obstacle'


def test_a_goal_from_another_node_replaces_the_one_in_flight():
    progress = MissionProgress([G1], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    planned(progress, G1, 100_000_000, (0.0, 0.0, 1.0))
    planned(progress, G2, 900_000_000, (0.5, 0.0, 1.0), wall=2.0)
    first, second = progress.goals
    assert first.outcome is Outcome.REPLACED and second.outcome is Outcome.FLYING
    assert second.source == 'graph' and progress.current is second
    assert [r.switch_ns for r in progress.replans] == [100_000_000, 900_000_000]


def test_a_new_goal_the_trajectory_server_cannot_fly_gives_the_old_one_back():
    progress = MissionProgress([G1], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    planned(progress, G1, 100_000_000, (0.0, 0.0, 1.0))
    progress.on_planner_status(planner_status(PlannerStatus.SUCCEEDED, G2, 900_000_000),
                               800_000_000, 1.0)
    progress.on_trajectory_status(TrajectoryStatus(
        state=TrajectoryStatus.FAILED, error_code=TrajectoryStatus.ERROR_INFEASIBLE,
        message='no time scaling', switch_time=nanoseconds_to_stamp(900_000_000)))
    first, second = progress.goals
    assert second.outcome is Outcome.REFUSED and 'no time scaling' in second.reason
    assert progress.current is first and first.outcome is Outcome.FLYING
    assert progress.replans[-1].outcome.startswith('failed')


def test_a_blocked_goal_brakes_hovers_and_waits_for_the_events_still_to_come():
    door = WorldEvent(2.0, 0, add_blocks=(Block(extents=np.array([3, 4, 0, 1, 0, 3.0]),
                                                name='door'),))
    opens = WorldEvent(6.0, 1, remove_blocks=('door',))
    progress = MissionProgress([G2], [door, opens], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    planned(progress, G2, 100_000_000, (0.0, 0.0, 1.0))
    assert progress.due_events(1_000_000_000, 1.0) == []
    assert progress.due_events(2_000_000_000, 2.0) == [door]
    assert not progress.goal_done(), 'waiting for the planner to take the update'
    progress.on_planner_status(planner_status(
        PlannerStatus.BLOCKED, G2, 2_100_000_000, PlannerStatus.TRIGGER_MAP, version=1,
        error=PlannerStatus.ERROR_UNREACHABLE, message='no path remains'), 2_000_000_000, 2.02)
    assert progress.events[0].outcome == 'applied' and progress.phase is Phase.BRAKING
    progress.on_trajectory(trajectory_to_msg(line((0.8, 0.0, 1.0), (0.9, 0.0, 1.0)),
                                             nanoseconds_to_stamp(2_100_000_000)))
    progress.on_control_status(control_status(2_100_000_000), 2.05)
    stop = progress.replans[-1]
    assert (stop.trigger, stop.outcome) == ('map', 'stop')
    assert stop.latency_s == pytest.approx(0.05), 'from the update quad-fly published'
    hover_at(progress, (0.9, 0.0, 1.0), 5_000_000_000)
    assert progress.phase is Phase.HOVERING and progress.current.hovering
    progress.conclude()
    assert not progress.finished, 'the door may open again'
    progress.due_events(6_000_000_000, 6.0)
    progress.on_planner_status(planner_status(
        PlannerStatus.UPDATED, G2, version=2, trigger=PlannerStatus.TRIGGER_MAP), 0, 6.01)
    assert progress.events[1].outcome == 'applied'
    progress.conclude()
    assert progress.phase is Phase.FAILED and 'blocked' in progress.failure


def test_a_refused_update_is_reported_against_its_event():
    bad = WorldEvent(1.0, 0, remove_blocks=('ghost',))
    progress = MissionProgress([G1], [bad], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    progress.due_events(1_000_000_000, 1.0)
    progress.on_planner_status(planner_status(
        PlannerStatus.FAILED, None, trigger=PlannerStatus.TRIGGER_MAP,
        error=PlannerStatus.ERROR_INVALID_UPDATE, message="no block named 'ghost'"), 0, 1.1)
    assert progress.events[0].outcome == "refused: no block named 'ghost'"
    assert progress.goals[0].outcome is Outcome.PENDING, 'the goal is not touched'


def test_a_late_plan_is_retried_and_its_latency_counts_from_the_first_trigger():
    progress = MissionProgress([G1], criteria=CRITERIA)
    progress.next_goal(0, 10.0)
    progress.on_planner_status(planner_status(PlannerStatus.SUCCEEDED, G1, 100_000_000), 0, 10.0)
    progress.on_trajectory_status(TrajectoryStatus(
        state=TrajectoryStatus.FAILED, error_code=TrajectoryStatus.ERROR_LATE,
        message='ready after its switch time', switch_time=nanoseconds_to_stamp(100_000_000)))
    assert progress.current.outcome is Outcome.FLYING, 'a late plan does not refuse the goal'
    planned(progress, G1, 300_000_000, (0.0, 0.0, 1.0), wall=10.2,
            trigger=PlannerStatus.TRIGGER_RETRY)
    first, retry = progress.replans
    assert first.outcome.startswith('late') and retry.trigger == 'retry' and retry.attempt == 2
    assert retry.latency_s == pytest.approx(0.21)


def test_a_dropped_trajectory_leaves_the_schedule():
    progress = MissionProgress([G1], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    planned(progress, G1, 100_000_000, (0.0, 0.0, 1.0))
    progress.on_trajectory(trajectory_to_msg(line((0.2, 0.0, 1.0), G1),
                                             nanoseconds_to_stamp(500_000_000)))
    progress.on_planner_status(planner_status(PlannerStatus.SUCCEEDED, G1, 500_000_000,
                                              PlannerStatus.TRIGGER_MAP), 0, 1.0)
    progress.on_control_status(control_status(100_000_000, 100_000_000, dropped=1,
                                              dropped_ns=500_000_000), 1.1)
    assert [entry.stamp_ns for entry in progress.flown.schedule] == [100_000_000]
    assert progress.replans[-1].outcome.startswith('dropped')


def test_ctrl_c_ends_a_wait_for_goal_session_on_its_last_goal():
    progress = MissionProgress(wait_for_goal=True, criteria=CRITERIA)
    assert not progress.interrupt() and progress.failure == 'interrupted'
    progress = MissionProgress(wait_for_goal=True, criteria=CRITERIA)
    trajectory = planned(progress, G1, 100_000_000, (0.0, 0.0, 1.0))
    assert progress.goals[0].source == 'graph'
    hover_at(progress, G1, 100_000_000 + round(trajectory.duration * 1e9))
    assert progress.interrupt() and progress.phase is Phase.SUCCEEDED


def test_a_crash_or_a_controller_fault_ends_the_mission():
    progress = MissionProgress([G1], criteria=CRITERIA)
    progress.on_sim_status(SimStatus(state=SimStatus.CRASHED, message='hit block 3'))
    assert progress.crashed and progress.failure == 'the vehicle crashed: hit block 3'
    progress = MissionProgress([G1], criteria=CRITERIA)
    progress.on_control_status(control_status(state=ControlStatus.FAULT), 0.0)
    assert progress.phase is Phase.FAILED and 'refuses to fly' in progress.failure


def test_a_stuck_graph_is_named():
    progress = MissionProgress([G1], criteria=CRITERIA, planning_timeout_s=30.0)
    progress.next_goal(0, 100.0)
    assert progress.overdue(129.0) == ''
    assert 'did not answer the goal (1, 0, 1)' in progress.overdue(131.0)
    progress.on_planner_status(planner_status(PlannerStatus.SUCCEEDED, G1, 100_000_000), 0, 131.0)
    assert progress.overdue(140.0) == ''
    assert 'no trajectory came' in progress.overdue(131.0 + 31.0)


def test_the_vehicle_failsafe_stages_are_recorded_from_the_sim_status():
    progress = MissionProgress([G1], criteria=CRITERIA)

    def sim_status(time_s, failsafe, message=''):
        progress.on_sim_status(SimStatus(state=SimStatus.RUNNING, sim_time_s=time_s,
                                         failsafe=failsafe, command_age_s=0.5,
                                         message=message))
    sim_status(1.0, SimStatus.FAILSAFE_OFF)
    sim_status(2.0, SimStatus.FAILSAFE_LEVELLING, 'failsafe: levelling')
    sim_status(2.5, SimStatus.FAILSAFE_LEVELLING, 'the same stage, again')
    sim_status(3.5, SimStatus.FAILSAFE_MOTORS_STOPPED)
    sim_status(4.0, SimStatus.FAILSAFE_OFF)
    assert [(s['stage'], s['from_time_s'], s['until_time_s']) for s in progress.failsafe] == [
        ('levelling', 2.0, 3.5), ('motors_stopped', 3.5, 4.0)]
    assert progress.failsafe[0]['message'] == 'failsafe: levelling'
    assert not progress.finished, 'the failsafe alone does not end the mission'


def test_goals_a_dead_planner_never_answered_are_given_back_to_send_again():
    progress = MissionProgress([G1], [WorldEvent(0.5, 0, goal=G2)], criteria=CRITERIA)
    progress.next_goal(0, 0.0)
    progress.on_planner_status(planner_status(PlannerStatus.PLANNING, G1), 0, 0.1)
    progress.due_events(500_000_000, 0.5)
    assert progress.planning and not progress.goal_done()
    unanswered = progress.unanswered_goals(40.0)
    assert [g.source for g in unanswered] == ['mission', 'event']
    assert all(g.sent_wall_s == 40.0 for g in unanswered), 'the planning timeout starts again'
    assert not progress.planning and progress.overdue(45.0) == ''
    planned(progress, G1, 100_000_000, (0.0, 0.0, 1.0))
    assert progress.unanswered_goals(50.0) == [progress.goals[1]], 'answered ones are not'
