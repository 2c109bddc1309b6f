"""One mission from start-up to report: the orchestrator's main loop (imports rclpy)."""
from __future__ import annotations

import collections
import contextlib
import math
import statistics
import time
import traceback

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

from quad_bringup.mission.flight_log import Outcome
from quad_bringup.mission.launch import GraphStartError, InProcessGraph, ProcessGraph
from quad_tools.messages import message_to_dict
from quad_bringup.mission.mission import ONBOARD, SETTLE_BEFORE_GOAL_S, Mission
from quad_bringup.mission.monitor import FlightMonitor, Phase
from quad_tools.record import RECORDER_NODE
from quad_tools.recorder import lost_messages
from quad_bringup.mission.supervision import STATUS_TOPICS as STATUS_OF
from quad_bringup.mission.report import (FlightRecord, FlownSpan, StreamSamples, build_report,
                                         write_plots, write_report)
from quad_bringup.mission.swarm_report import (SwarmRecord, build_swarm_report,
                                               write_swarm_plots)
from quad_common import names
from quad_common.cli import bad_input
from quad_common.ros_env import configure_ros_environment

EXIT_OK, EXIT_FAILED, EXIT_INTERRUPTED = 0, 1, 130
PROGRESS_PERIOD_S = 1.0  # [s] wall time between progress lines
SPIN_TIMEOUT_S = 0.05    # [s] longest wait of one executor turn of the orchestrator
CHECK_PERIOD_S = 0.1     # [s] wall time between checks of the processes and the timeouts
# [s] longest wall time spent reading the ground truth that is still queued when a node died:
# the monitor reads it losslessly and may lag behind the sim, so the sim time of the death is
# the newest one once the queue is read (in lock-step the sim has stopped; in real time it has
# not, and the budget bounds the wait).
DRAIN_BUDGET_S = 0.5
DRAIN_QUIET_S = 0.05     # [s] the queue counts as read when no newer sim time came for this long

# Who must subscribe to what before the goal is sent: the graph of docs/architecture.md.
REQUIRED_SUBSCRIPTIONS = (
    (names.GOAL_POSE, names.PLANNER_NODE), (names.PLANNED_PATH, names.TRAJECTORY_NODE),
    (names.TRAJECTORY, names.CONTROLLER_NODE), (names.ODOM, names.CONTROLLER_NODE),
    (names.CMD_ROTOR_SPEEDS, names.SIM_NODE),
)
# What the recorder must have subscribed to before the goal is sent (the rest of the graph's
# topics appear later, when first published, and are picked up by its discovery).
RECORDED_BEFORE_GOAL = (
    names.GOAL_POSE, names.WORLD_MARKERS, names.ODOM, names.CMD_ROTOR_SPEEDS, names.REFERENCE,
    names.TRACKING_ERROR, names.CLOCK, names.PLANNER_STATUS, names.TRAJECTORY_STATUS,
    names.SIM_STATUS, names.CONTROL_STATUS, names.GROUND_TRUTH, names.SIM_WIND)
STATUS_TOPICS = (names.PLANNER_STATUS, names.TRAJECTORY_STATUS, names.SIM_STATUS,
                 names.CONTROL_STATUS)


class FlightError(RuntimeError):
    """The flight cannot go on: a node died, a phase timed out."""


def _required(mission: Mission) -> tuple:
    """(status topics, (topic, subscribing node) pairs) the graph must show before the goal:
    the one vehicle's, or every vehicle's of a swarm under its namespace."""
    if not mission.swarm:
        return STATUS_TOPICS, REQUIRED_SUBSCRIPTIONS
    statuses, subscriptions = [], []
    onboard = mission.control == ONBOARD
    for vehicle in mission.vehicle_names:
        def topic(name, vehicle=vehicle):
            return names.vehicle_topic(vehicle, name)
        statuses += [topic(name) for name in STATUS_TOPICS]
        subscriptions += [(topic(names.GOAL_POSE), names.PLANNER_NODE),
                          (topic(names.PLANNED_PATH), names.TRAJECTORY_NODE)]
        if onboard:
            subscriptions.append((topic(names.TRAJECTORY), names.SIM_NODE))
        else:
            subscriptions += [(topic(names.TRAJECTORY), names.CONTROLLER_NODE),
                              (topic(names.ODOM), names.CONTROLLER_NODE),
                              (topic(names.CMD_ROTOR_SPEEDS), names.SIM_NODE)]
    return tuple(statuses), tuple(subscriptions)


def _recorded_before_goal(mission: Mission) -> tuple:
    """What the recorder must have subscribed to before the goal is sent."""
    if not mission.swarm:
        return RECORDED_BEFORE_GOAL
    shared = (names.WORLD_MARKERS, names.CLOCK)
    per_vehicle = (names.GOAL_POSE, names.ODOM, names.PLANNER_STATUS, names.TRAJECTORY_STATUS,
                   names.SIM_STATUS, names.CONTROL_STATUS, names.GROUND_TRUTH)
    return shared + tuple(names.vehicle_topic(vehicle, topic)
                          for vehicle in mission.vehicle_names for topic in per_vehicle)


def _missing_connections(monitor: FlightMonitor, mission: Mission) -> list:
    """What is not up yet, in words, for the start-up wait and its timeout message; FlightError
    when a node already reported a failure (a controller refusing a mismatched vehicle)."""
    if monitor.phase is Phase.FAILED:
        raise FlightError(monitor.progress.failure)
    statuses, subscriptions = _required(mission)
    missing = [f'{topic} (no status from its node)' for topic in statuses
               if topic not in monitor.status]
    wanted = list(subscriptions)
    if mission.record:
        wanted += [(topic, RECORDER_NODE) for topic in _recorded_before_goal(mission)]
    for topic, node_name in wanted:
        subscribers = {info.node_name for info in monitor.get_subscriptions_info_by_topic(topic)}
        if node_name not in subscribers:
            missing.append(f'{node_name} subscribed to {topic}')
    if not monitor.streaming():
        missing.append(f'{names.GROUND_TRUTH} flowing (the sim stepping)')
    return missing


def _spin_for(executor, monitor: FlightMonitor, seconds: float) -> None:
    """Spin for `seconds` of wall time, judging the flight between callbacks."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
        monitor.update()


def _spin_until(executor, monitor, graph, condition, timeout_s: float, what: str) -> None:
    """Spin until condition() is empty/false; FlightError naming what never came."""
    deadline = time.monotonic() + timeout_s
    while True:
        pending = condition()
        if not pending:
            return
        failure = _supervise(executor, graph, monitor)
        if failure:
            raise FlightError(failure)
        if time.monotonic() > deadline:
            detail = '; '.join(pending) if isinstance(pending, list) else str(pending)
            raise FlightError(f'{what} within {timeout_s:g} s: {detail}')
        _spin_for(executor, monitor, CHECK_PERIOD_S)


def _drained_sim_time_s(executor, monitor: FlightMonitor) -> float:
    """[s] the newest sim time once the ground truth still queued for the monitor is read."""
    end = time.monotonic() + DRAIN_BUDGET_S
    latest, quiet_since = monitor.latest_time_ns(), time.monotonic()
    while time.monotonic() < end and time.monotonic() - quiet_since < DRAIN_QUIET_S:
        executor.spin_once(timeout_sec=DRAIN_QUIET_S / 5)
        if monitor.latest_time_ns() != latest:
            latest, quiet_since = monitor.latest_time_ns(), time.monotonic()
    return latest * 1e-9


def _lock_step_halt(monitor: FlightMonitor, record):
    """[s] the sim time a lock-step sim halted at while `record`'s node was down (its status
    names it while it waits), or None (it did not wait: real time). It runs on from there when
    the command stamped then comes: the sim time of the death and of the return. The sim's own
    account, since the monitor's ground truth may lag the sim by a queue."""
    for watch in monitor.watches.values():
        wait = watch.lock_step_wait
        if wait is not None and wait[0] > record.died_wall_s:
            return wait[1]
    return None


def _supervise(executor, graph, monitor: FlightMonitor) -> str:
    """Kill a hung node, restart a dead one (quad_bringup.mission.supervision), note the ones back;
    the failure that ends the mission ('' when none): the sim's or the recorder's end, or a
    node past its restart limit."""
    supervisor, now = monitor.supervisor, time.monotonic()
    for node_name, silent_s in monitor.heartbeats.hung(now):
        monitor.heartbeats.forget(node_name)
        supervisor.killed(node_name, f'hung (no heartbeat for {silent_s:.1f} s): killed')
        print(f'quad-fly: {node_name} hung: no heartbeat for {silent_s:.1f} s; killing it',
              flush=True)
        graph.process(node_name).kill()
    for process, code in graph.exited():
        reason = supervisor.reason(process.name, code)
        if not supervisor.may_restart(process.name):
            return (f'{supervisor.why_not(process.name, reason)}; last lines of '
                    f'{process.log_path}:\n{process.log_tail()}')
        process.restart(reason)
        monitor.heartbeats.forget(process.name)
        sim_s = _drained_sim_time_s(executor, monitor)
        supervisor.restarted(process.name, reason, now, sim_s, process.pid)
        print(f'quad-fly: {process.name} {reason} at sim {sim_s:.2f} s: restarted (pid '
              f'{process.pid}, restart {supervisor.count(process.name)} of '
              f'{supervisor.restart_limit})', flush=True)
    for record in supervisor.pending():
        seen = monitor.status_at.get(STATUS_OF[record.node])
        if seen is not None and seen > record.died_wall_s:
            sim_s = max(monitor.status_sim_ns[STATUS_OF[record.node]] * 1e-9, record.died_sim_s)
            halted = _lock_step_halt(monitor, record)
            if halted is not None:
                record.died_sim_s = sim_s = halted
            supervisor.back(record, seen, sim_s)
            print(f'quad-fly: {record.node} back after {seen - record.died_wall_s:.2f} s '
                  f'({sim_s - record.died_sim_s:.3f} s of sim time)', flush=True)
            if record.node == names.PLANNER_NODE:
                sent = monitor.resend_world_updates()
                if sent:
                    print(f'quad-fly: {sent} world update(s) sent again to the '
                          'restarted planner', flush=True)
                for goal in monitor.resend_unanswered_goals():
                    print(f'quad-fly: goal {goal.describe()} was never answered: sent again',
                          flush=True)
    return ''


def _progress_line(monitor: FlightMonitor) -> str:
    if len(monitor.watches) > 1:
        return _swarm_progress_line(monitor)
    progress = monitor.progress
    goal = ''
    if progress.current is not None:
        goal = (f', goal {progress.goals.index(progress.current) + 1}/{len(progress.goals)} '
                f'{monitor.distance_to_goal():5.2f} m away')
    return (f'quad-fly: [{monitor.phase.value}] sim {monitor.latest_time_ns() * 1e-9:7.2f} s'
            f'{goal}')


def _swarm_progress_line(monitor: FlightMonitor) -> str:
    """The swarm's line: vehicles reached out of N, and the slowest (farthest from its goal)."""
    swarm = monitor.progress
    slowest = swarm.remaining({name: watch.distance_to_goal()
                               for name, watch in monitor.watches.items()})
    line = (f'quad-fly: [{monitor.phase.value}] sim {monitor.latest_time_ns() * 1e-9:7.2f} s, '
            f'reached {len(swarm.reached())}/{len(swarm.vehicles)}')
    if slowest is not None:
        name, number, count, distance = slowest
        if number and math.isfinite(distance):
            line += f', slowest {name} (goal {number}/{count}, {distance:.2f} m away)'
        else:
            line += f', slowest {name} (its goal not planned yet)'
    return line


def _tell_goal_outcomes(monitor: FlightMonitor, told: dict) -> None:
    """A line for every goal whose outcome changed since the last call (`told` remembers); a
    swarm's name their vehicle."""
    for vehicle, watch in monitor.watches.items():
        who = '' if vehicle is None else f'{vehicle} '
        for number, record in enumerate(watch.progress.goals, start=1):
            if record.outcome is Outcome.PENDING or told.get((vehicle, number)) is record.outcome:
                continue
            told[(vehicle, number)] = record.outcome
            when = ''
            if record.outcome is Outcome.REACHED and record.reached_ns is not None:
                when = f' at {record.reached_ns * 1e-9:.2f} s'
            print(f'quad-fly: {who}goal {number} {record.describe()} ({record.source}) '
                  f'{record.outcome.value}{when}'
                  + (f': {record.reason}' if record.reason else ''), flush=True)


def _tell_goals(mission: Mission) -> None:
    if mission.swarm:
        flying = [spec.name for spec in mission.vehicles if spec.goals]
        print(f'quad-fly: {len(mission.vehicles)} vehicles ({mission.control} control); first '
              f'goals sent to {", ".join(flying) or "none"}', flush=True)
        return
    if mission.goals:
        goals = ', '.join(str(np.round(goal, 3).tolist()) for goal in mission.goals)
        print(f'quad-fly: goals {goals}; the first sent', flush=True)
    if mission.wait_for_goal or not mission.goals:
        print(f'quad-fly: flying the goals published on {names.GOAL_POSE} (RViz 2D Goal Pose, '
              'quad-topic pub)' + (' until Ctrl-C' if mission.wait_for_goal else ''), flush=True)


def _fly(monitor: FlightMonitor, executor, graph, mission: Mission) -> None:
    """From the first goal to a finished monitor (with --wait-for-goal: until interrupted);
    FlightError on a node death, a stuck graph or the flight's timeout."""
    monitor.start()
    _tell_goals(mission)
    limit = math.inf if mission.wait_for_goal else mission.timeouts.flight_wall_s
    deadline = time.monotonic() + limit
    next_progress = time.monotonic()
    told = {}
    while not monitor.finished:
        _spin_for(executor, monitor, CHECK_PERIOD_S)
        _tell_goal_outcomes(monitor, told)
        now = time.monotonic()
        if now >= next_progress and not monitor.finished:
            print(_progress_line(monitor), flush=True)
            next_progress += PROGRESS_PERIOD_S
        failure = _supervise(executor, graph, monitor) or monitor.progress.overdue(now)
        if failure:
            raise FlightError(failure)
        if now > deadline:
            raise FlightError(f'the flight took longer than {limit:g} s of wall time '
                              f'({monitor.phase.value})')


def _flown_spans(progress) -> list:
    """Each trajectory in force, until the next one took over."""
    entries = list(progress.flown.schedule)
    untils = [entry.start_time for entry in entries[1:]] + [math.inf]
    return [FlownSpan(entry.trajectory, entry.start_time, until, entry.stamp_ns)
            for entry, until in zip(entries, untils)]


def _flight_record(monitor: FlightMonitor, mission: Mission, wall_time_s: float,
                   processes: dict, watch=None) -> FlightRecord:
    """What the report needs of one vehicle (`watch`; None: the one vehicle's); built from
    checked records only, so that it always succeeds."""
    watch = watch or next(iter(monitor.watches.values()))
    progress = watch.progress
    odom = (StreamSamples(*watch.odom.arrays()) if len(watch.odom)
            else StreamSamples.empty())
    final = progress.final_goal()
    status = {name: None if msg is None else message_to_dict(msg) for name, msg in (
        ('planner', progress.plan_status), ('trajectory', progress.trajectory_status))}
    spec = next((v for v in mission.vehicles if v.name == watch.vehicle), None)
    return FlightRecord(
        world=mission.world, world_file=str(mission.world_file),
        vehicle=mission.vehicle.name, start=mission.start if spec is None else spec.start,
        goal=None if final is None or not np.all(np.isfinite(final.position)) else final.position,
        mode=mission.mode, odom=odom, flown=_flown_spans(progress),
        world_updates=list(monitor.world_updates),
        goals=[g.as_dict() for g in progress.goals], events=[e.as_dict() for e in progress.events],
        replans=[r.as_dict() for r in progress.replans],
        ignored_messages=list(progress.ignored), ignored_count=progress.ignored_count,
        environment=mission.environment,
        planner_status=status['planner'], trajectory_status=status['trajectory'],
        grid_path=watch.grid_path, waypoints=watch.planned_path,
        first_goal_ns=progress.first_goal_ns, end_ns=monitor.latest_time_ns(),
        flight_wall_time_s=wall_time_s, reached_goal=final is not None and final.outcome is
        Outcome.REACHED, crashed=progress.crashed, failure=progress.failure,
        odom_lost=watch.odom.lost, processes=processes, failsafe=list(progress.failsafe),
        restarts=[record.as_dict() for record in monitor.supervisor.restarts])


def _swarm_record(monitor: FlightMonitor, mission: Mission, wall_time_s: float,
                  processes: dict) -> SwarmRecord:
    swarm = monitor.progress
    return SwarmRecord(
        vehicles={name: _flight_record(monitor, mission, wall_time_s, processes, watch)
                  for name, watch in monitor.watches.items()},
        control=mission.control, separation=mission.world.separation,
        reached_goal=monitor.phase is Phase.SUCCEEDED, failure=swarm.failure,
        failed_vehicle=swarm.failed_vehicle, first_goal_ns=swarm.first_goal_ns,
        end_ns=monitor.latest_time_ns(), flight_wall_time_s=wall_time_s, processes=processes,
        restarts=[record.as_dict() for record in monitor.supervisor.restarts])


def _bag_summary(mission: Mission):
    """The bag's path and what its recorder lost, once it is closed (None without one)."""
    if not mission.record:
        return None
    if not (mission.bag_path / 'metadata.yaml').exists():
        return {'path': str(mission.bag_path), 'lost_messages': None,
                'error': 'the recorder did not close the bag'}
    return {'path': str(mission.bag_path), 'lost_messages': lost_messages(mission.bag_path)}


def _goals_line(report: dict) -> str:
    """How many goals ended how, and the replans by trigger with their latencies."""
    outcomes = collections.Counter(goal['outcome'] for goal in report['goals'])
    triggers = collections.Counter(replan['trigger'] for replan in report['replans'])
    latencies = sorted(r['latency_s'] for r in report['replans'] if r['latency_s'] is not None)
    line = ('  goals: ' + (', '.join(f'{n} {outcome}' for outcome, n in outcomes.items()) or
                           'none')
            + '; replans: ' + (', '.join(f'{trigger} {n}' for trigger, n in triggers.items())
                               or 'none'))
    if latencies:
        line += (f' (latency median {1e3 * statistics.median(latencies):.0f} ms, worst '
                 f'{1e3 * latencies[-1]:.0f} ms)')
    return line


def _goal_text(goal: dict) -> str:
    position = goal['position']
    where = ('not a point' if position is None
             else '(' + ', '.join(f'{v:g}' for v in position) + ')')
    sent = '' if goal['sent_time_s'] is None else f', sent at {goal["sent_time_s"]:.2f} s'
    return f'{where} ({goal["source"]}{sent})'


def _restart_line(restart: dict) -> str:
    back = ('not back' if restart['downtime_s'] is None else
            f'down {restart["downtime_s"]:.2f} s ({restart["sim_time_down_s"]:.3f} s of sim time)')
    return (f'  restarted {restart["node"]} at sim {restart["died_sim_time_s"]:.2f} s '
            f'({restart["reason"]}): {back}')


def _failsafe_line(stage: dict) -> str:
    until = '' if stage['until_time_s'] is None else f' to {stage["until_time_s"]:.2f} s'
    return (f'  vehicle failsafe: {stage["stage"].replace("_", " ")} from '
            f'{stage["from_time_s"]:.2f} s{until} (sim time)')


def _summary(report: dict, out_dir) -> str:
    timings = report['stage_timings_s']

    def ms(value):
        return 'n/a' if not value else f'{1e3 * value:.1f} ms'

    def mm(value):
        return 'n/a' if value is None else f'{1e3 * value:.3f} mm'

    def number(value, unit, digits=2):
        return 'n/a' if value is None else f'{value:.{digits}f} {unit}'
    stages = ', '.join(f'{name.replace("_", " ")} {ms(timings[name])}' for name in (
        'search', 'pruning', 'min_snap', 'time_optimization', 'feasibility', 'repair'))
    return '\n'.join([
        f'quad-fly: {"REACHED THE GOAL" if report["reached_goal"] else "FAILED"}'
        + (f': {report["failure"]}' if report['failure'] else ''),
        _goals_line(report),
        *[f'  refused: {_goal_text(goal)}: {goal["reason"]}'
          for goal in report.get('refused_goals', ())],
        *[_failsafe_line(stage) for stage in report.get('failsafe', ())],
        *[_restart_line(restart) for restart in report.get('restarts', ())],
        f'  planning chain {ms(timings.get("total_without_map"))} for the last plan ({stages}); '
        f'map {ms(timings["map"])} at start-up',
        f'  path {number(report["path_length_m"], "m")}, {report["num_waypoints"]} waypoints, '
        f'trajectory {number(report["trajectory_duration_s"], "s")}',
        f'  tracking error RMS {mm(report["tracking_error_rms_m"])}, max '
        f'{mm(report["tracking_error_max_m"])}; min clearance {mm(report["min_clearance_m"])}',
        f'  flight: {number(report["flight_sim_time_s"], "s")} sim in '
        f'{number(report["flight_wall_time_s"], "s")} wall (real-time factor '
        f'{number(report["real_time_factor"], "", 1).strip()}), final position '
        f'{report["final_position"]}',
        *([f'  bag: {report["bag"]["path"]}'
           + (f' (lost before recording: {report["bag"]["lost_messages"]})'
              if report['bag']['lost_messages'] else '')] if report['bag'] else []),
        f'  report: {out_dir}/report.json',
    ])


def _swarm_summary(report: dict, out_dir) -> str:
    swarm = report['swarm']
    closest = swarm['min_separation']
    outcome = 'EVERY VEHICLE REACHED ITS GOALS' if report['reached_goal'] else 'FAILED'
    lines = [f'quad-fly: {outcome}' + (f': {report["failure"]}' if report['failure'] else ''),
             f'  {swarm["reached"]}/{swarm["vehicles"]} vehicles reached their goals '
             f'({swarm["control"]} control); makespan '
             + ('n/a' if swarm['makespan_s'] is None else f'{swarm["makespan_s"]:.2f} s')]
    if closest is not None:
        lines.append(f'  closest approach {closest["normalised_distance"]:.2f} of the separation '
                     f'({", ".join(closest["pair"])} at {closest["sim_time_s"]:.2f} s)'
                     + (': A CONFLICT' if closest['conflict'] else ''))
    planned = swarm.get('planned_min_separation')
    if planned is not None:
        lines.append(f'  planned closest approach {planned["normalised_distance"]:.2f} '
                     f'({", ".join(planned["pair"])} at {planned["sim_time_s"]:.2f} s, proven '
                     f'>= {planned["proven_lower_bound"]:.2f})')
    delays = swarm.get('delay_against_solo') or {}
    for name, vehicle in report['vehicles'].items():
        rms = vehicle['tracking_error_rms_m']
        delay = delays.get(name)
        lines.append(f'  {name}: {"reached" if vehicle["reached_goal"] else "not reached"}, '
                     f'tracking error RMS '
                     + ('n/a' if rms is None else f'{1e3 * rms:.1f} mm')
                     + ('' if delay is None else f', {delay["delay_s"]:+.2f} s against its solo '
                        'plan')
                     + (f': {vehicle["failure"]}' if vehicle['failure'] else ''))
    rtf = report['real_time_factor']
    lines.append(f'  flight: {report["flight_sim_time_s"] or 0:.2f} s sim in '
                 f'{report["flight_wall_time_s"]:.2f} s wall (real-time factor '
                 + ('n/a' if rtf is None else f'{rtf:.1f}') + ')')
    if report['bag']:
        lines.append(f'  bag: {report["bag"]["path"]}')
    lines.append(f'  report: {out_dir}/report.json')
    return '\n'.join(lines)


def _write_swarm_outputs(record: SwarmRecord, out_dir) -> None:
    """A swarm's report.json, plots and summary; a report is written whatever else fails."""
    try:
        report = build_swarm_report(record)
    except Exception as error:  # the flight's record must never be lost to a report bug
        report = {'failure': record.failure, 'reached_goal': record.reached_goal,
                  'report_error': f'{type(error).__name__}: {error}'}
        write_report(report, out_dir)
        print(f'quad-fly: the report is incomplete ({report["report_error"]}): '
              f'{out_dir}/report.json', flush=True)
        return
    write_report(report, out_dir)
    try:
        write_swarm_plots(record, out_dir)
    except Exception as error:
        print(f'quad-fly: plots not written: {type(error).__name__}: {error}', flush=True)
    print(_swarm_summary(report, out_dir), flush=True)


def _write_outputs(record, out_dir) -> None:
    """report.json, the plots and the summary; a report is written whatever else fails."""
    if isinstance(record, SwarmRecord):
        _write_swarm_outputs(record, out_dir)
        return
    try:
        report = build_report(record)
    except Exception as error:  # the flight's record must never be lost to a report bug
        report = {'failure': record.failure, 'reached_goal': record.reached_goal,
                  'crashed': record.crashed, 'goals': record.goals, 'events': record.events,
                  'replans': record.replans, 'report_error': f'{type(error).__name__}: {error}'}
        write_report(report, out_dir)
        print(f'quad-fly: the report is incomplete ({report["report_error"]}): '
              f'{out_dir}/report.json', flush=True)
        return
    write_report(report, out_dir)
    try:
        write_plots(record, out_dir)
    except Exception as error:
        print(f'quad-fly: plots not written: {type(error).__name__}: {error}', flush=True)
    print(_summary(report, out_dir), flush=True)


@contextlib.contextmanager
def _ros_context():
    """A context whose shutdown the orchestrator controls: signals are its own to handle, so
    that Ctrl-C stops the nodes in order instead of tearing the context down under them."""
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


def run_flight(mission: Mission, generated_params, interrupted_type=KeyboardInterrupt) -> int:
    """Fly `mission`; returns the exit code. The report is written whatever happens."""
    configure_ros_environment()
    with _ros_context() as context:
        executor = EventsExecutor(context=context)
        try:
            graph = (InProcessGraph(mission, generated_params, context) if mission.in_process
                     else ProcessGraph(mission, generated_params))
        except GraphStartError as error:
            return bad_input('quad-fly', error)
        monitor = FlightMonitor(mission, context=context)
        executor.add_node(monitor)
        graph.add_to(executor)
        for name, pid in graph.pids().items():
            print(f'quad-fly: started {name} (pid {pid})', flush=True)
        print(f'quad-fly: {mission.mode}; waiting for the nodes', flush=True)
        code = EXIT_FAILED
        try:
            _spin_until(executor, monitor, graph, lambda: _missing_connections(monitor, mission),
                        mission.timeouts.startup_wall_s, 'the graph did not come up')
            ready_ns = monitor.latest_time_ns() + round(SETTLE_BEFORE_GOAL_S * 1e9)
            _spin_until(executor, monitor, graph, lambda: monitor.latest_time_ns() < ready_ns,
                        mission.timeouts.startup_wall_s, 'the sim did not advance')
            _fly(monitor, executor, graph, mission)
            code = EXIT_OK if monitor.phase is Phase.SUCCEEDED else EXIT_FAILED
        except FlightError as error:
            monitor.progress.fail(str(error))
        except Exception as error:  # a bug of quad-fly's own: the flight's record is kept
            traceback.print_exc()
            monitor.progress.fail(f'quad-fly internal error: {type(error).__name__}: {error}')
        except (interrupted_type, KeyboardInterrupt, ExternalShutdownException):
            if monitor.progress.interrupt():
                code = EXIT_OK if monitor.phase is Phase.SUCCEEDED else EXIT_FAILED
            else:
                code = EXIT_INTERRUPTED
        first = monitor.progress.goals[0].sent_wall_s if monitor.progress.goals else None
        wall_time = time.monotonic() - first if first is not None else 0.0
        pids = graph.pids()
        processes = {name: {'pid': pids.get(name), 'ended': ended}
                     for name, ended in graph.stop().items()}
        record = (_swarm_record if mission.swarm else _flight_record)(
            monitor, mission, wall_time, processes)
        record.bag = _bag_summary(mission)
        executor.remove_node(monitor)
        monitor.destroy_node()
        executor.shutdown()
    _write_outputs(record, mission.out_dir)
    return code
