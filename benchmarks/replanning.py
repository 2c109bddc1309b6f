"""Benchmark of replanning on the live graph: the wall time from an event (a goal, an obstacle
on the path ahead) to the new trajectory in force at the controller, on the default world, with
the graph in separate processes and in one process; and the map update each obstacle cost
against a full rebuild of the map.

The events come from this benchmark's own node, as from any other node of the graph (a
perception node, RViz): quad-fly runs with --wait-for-goal, and for each event the benchmark
notes the wall time it published it, the planner's answer (its switch time and planning time)
and the controller's /control/status naming that switch time (or a retry's) as accepted. Goal
events send the free goal farthest from the vehicle; obstacle events, alternating with them,
put a 0.2 m cube on the trajectory in force at least 1 s of sim time and 1.5 m ahead of the
vehicle (and take the previous one away). A replan around a cube that comes late brakes and
plans again: its latency is the one of the plan after the stop.
Targets (issue 10): median <= 50 ms and worst <= 100 ms in both modes.

    .venv/bin/python benchmarks/replanning.py [--events N] [--runs R] [--out DIR]

Prints the figures and writes benchmarks/results/replanning.json. Wall times on a shared
machine: compare the modes and the ratios within one run.
"""
from __future__ import annotations

import argparse
import math
import pathlib
import signal
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import closed_loop  # its ROS environment (benchmarks/ is on sys.path)
from common import write_results

QUAD_FLY = pathlib.Path(sys.executable).parent / 'quad-fly'
MODES = {'separate processes': [], 'one process': ['--in-process']}
GOALS = ((4.6, 4.6, 2.5), (0.4, 0.4, 1.0), (4.5, 1.5, 1.0), (4.6, 0.4, 1.5), (4.6, 2.5, 4.0),
         (2.0, 2.0, 4.5), (3.0, 3.0, 1.0))  # free at the default world's margin
AHEAD_S = 1.0           # [s] sim time ahead of the vehicle that an obstacle appears, at least
AHEAD_M = 1.5           # [m] and at least this far along the trajectory (more than a stop needs)
CUBE_HALF_M = 0.1       # [m] half the edge of an obstacle
SETTLE_S = 0.8          # [s] sim time between an event's trajectory in force and the next event
ANSWER_TIMEOUT_S = 10.0  # [s] wall time an event may wait for its trajectory
TARGETS_S = {'median': 0.050, 'worst': 0.100}


class EventSource:
    """The benchmark's node: publishes goals and obstacles, follows the graph's answers."""

    def __init__(self, world):
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from quad_msgs.msg import (ControlStatus, PlannerStatus, PolynomialTrajectory,
                                   WorldUpdate)
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock

        from quad_common import names
        from quad_common.qos import LATCHED_READER, STREAM
        from quad_model.schedule import TrajectorySchedule
        self.world = world
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('replanning_benchmark', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.goal_publisher = self.node.create_publisher(PoseStamped, names.GOAL_POSE, STREAM)
        self.update_publisher = self.node.create_publisher(WorldUpdate, names.WORLD_UPDATES,
                                                           STREAM)
        self.schedule = TrajectorySchedule()
        self.planner_statuses, self.accepted = [], []  # (wall time, message)
        self.sim_time_s = 0.0
        subscribe = self.node.create_subscription
        subscribe(PlannerStatus, names.PLANNER_STATUS,
                  lambda m: self.planner_statuses.append((time.monotonic(), m)), LATCHED_READER)
        subscribe(ControlStatus, names.CONTROL_STATUS,
                  lambda m: self.accepted.append((time.monotonic(), m)), LATCHED_READER)
        subscribe(PolynomialTrajectory, names.TRAJECTORY, self._on_trajectory, LATCHED_READER)
        subscribe(Clock, names.CLOCK, self._on_clock, STREAM)
        self.PlannerStatus, self.PoseStamped = PlannerStatus, PoseStamped

    def _on_trajectory(self, msg) -> None:
        from quad_common.stamps import stamp_to_nanoseconds
        from quad_common.trajectories import trajectory_from_msg
        stamp = stamp_to_nanoseconds(msg.header.stamp)
        self.schedule.add(trajectory_from_msg(msg), stamp * 1e-9, stamp)

    def _on_clock(self, msg) -> None:
        self.sim_time_s = msg.clock.sec + msg.clock.nanosec * 1e-9

    def spin_sim(self, seconds: float) -> None:
        """Spin until `seconds` of sim time have passed (at most ANSWER_TIMEOUT_S of wall)."""
        end, deadline = self.sim_time_s + seconds, time.monotonic() + ANSWER_TIMEOUT_S
        while self.sim_time_s < end and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.005)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)

    def farthest_goal(self):
        """The goal of GOALS farthest from where the reference is now: a long way to fly."""
        entry = self.schedule.in_force(self.sim_time_s)
        here = np.zeros(3) if entry is None else entry.reference_at(self.sim_time_s).position
        return max(GOALS, key=lambda goal: np.linalg.norm(np.subtract(goal, here)))

    def send_goal(self, goal) -> float:
        msg = self.PoseStamped()
        msg.header.frame_id = 'map'
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = goal
        self.goal_publisher.publish(msg)
        return time.monotonic()

    def obstacle_ahead(self):
        """A cube on the trajectory in force, at least AHEAD_S and AHEAD_M ahead of the
        vehicle's reference, or None (the trajectory ends before)."""
        entry = self.schedule.in_force(self.sim_time_s)
        if entry is None:
            return None
        here = np.asarray(entry.reference_at(self.sim_time_s).position)
        for t in np.arange(self.sim_time_s + AHEAD_S, entry.end_time - AHEAD_S, 0.05):
            centre = np.asarray(entry.reference_at(t).position)
            if np.linalg.norm(centre - here) >= AHEAD_M:
                return [float(v) for c in centre for v in (c - CUBE_HALF_M, c + CUBE_HALF_M)]
        return None

    def send_update(self, add=(), remove=()) -> float:
        from quad_common.world_updates import world_update_to_msg
        from quad_world.updates import WorldUpdate
        from quad_world.world import Block
        blocks = tuple(Block(extents=np.array(extents), name=name) for name, extents in add)
        stamp = round(self.sim_time_s * 1e9)
        self.update_publisher.publish(world_update_to_msg(WorldUpdate(stamp, blocks,
                                                                      tuple(remove))))
        return time.monotonic()

    def answer(self, since: float, trigger: int):
        """(the planner's first answer with `trigger` after wall time `since`, wall time the
        controller accepted a trajectory of that plan or of its retries); (answer, None) when
        it was no plan or none came in force; (None, None) when the planner never answered."""
        from quad_common.stamps import stamp_to_nanoseconds
        retry, states = self.PlannerStatus.TRIGGER_RETRY, self.PlannerStatus
        deadline, first = time.monotonic() + ANSWER_TIMEOUT_S, None
        while time.monotonic() < deadline:
            self.spin(0.002)
            answers = [m for wall, m in self.planner_statuses
                       if wall >= since and m.state in self._answers()]
            # A retry's answer may be all that remains of a late first attempt's.
            first = next((m for m in answers if m.trigger in (trigger, retry)), None)
            if first is None:
                continue
            if first.state != states.SUCCEEDED:
                return first, None
            switches = {stamp_to_nanoseconds(m.switch_time) for m in answers
                        if m.state == states.SUCCEEDED and m.trigger in (trigger, retry)}
            accepted = next((wall for wall, m in self.accepted if wall >= since
                             and stamp_to_nanoseconds(m.accepted_stamp) in switches), None)
            if accepted is not None:
                return first, accepted
        return first, None

    def _answers(self):
        states = self.PlannerStatus
        return (states.SUCCEEDED, states.FAILED, states.BLOCKED, states.UPDATED)

    def close(self) -> None:
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def run_mode(arguments, events: int, env, out_dir: pathlib.Path) -> list:
    """One --wait-for-goal session of quad-fly with `events` events; their records. quad-fly's
    report and log go to `out_dir`."""
    import os
    from quad_world.world import load_world
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    world = load_world('default')
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    with open(out_dir.with_suffix('.log'), 'w') as log:
        process = subprocess.Popen([str(QUAD_FLY), '--wait-for-goal', '--out', str(out_dir),
                                    *arguments], env=env, stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True)
        try:
            for line in process.stdout:
                log.write(line)
                if 'flying the goals published' in line:
                    break
            source = EventSource(world)
            try:
                return _events(source, events)
            finally:
                source.close()
        finally:
            process.send_signal(signal.SIGINT)
            log.write(process.communicate(timeout=120)[0])


def _events(source: EventSource, count: int) -> list:
    """Goal, obstacle, goal, ...: each goal on its way for SETTLE_S of sim time before an
    obstacle appears ahead on its trajectory, each replan in force for as long before the
    next goal."""
    records, previous = [], None
    goal_trigger, map_trigger = (source.PlannerStatus.TRIGGER_GOAL,
                                 source.PlannerStatus.TRIGGER_MAP)
    source.spin(1.0)
    source.answer(source.send_goal(GOALS[0]), goal_trigger)  # from rest: not a replan
    source.spin_sim(SETTLE_S)
    for index in range(count):
        if index % 2:
            sent = source.send_goal(source.farthest_goal())
            records.append(_record('goal', sent, *source.answer(sent, goal_trigger)))
        else:
            cube = source.obstacle_ahead()
            if cube is None:
                records.append({'trigger': 'map', 'latency_s': None,
                                'outcome': 'no trajectory ahead to put an obstacle on'})
                continue
            name = f'rock{index}'
            sent = source.send_update(add=[(name, cube)], remove=[previous] if previous else [])
            records.append(_record('map', sent, *source.answer(sent, map_trigger)))
            previous = name
        source.spin_sim(SETTLE_S)
    return records


def _record(kind: str, sent: float, status, accepted) -> dict:
    from quad_msgs.msg import PlannerStatus
    if accepted is not None:
        outcome = 'in force'
    elif status is None:
        outcome = 'no answer from the planner'
    elif status.state == PlannerStatus.SUCCEEDED:  # the trajectory server refused it, or late
        outcome = f'planned, never in force within {ANSWER_TIMEOUT_S:g} s'
    else:
        outcome = f'state {status.state}: {status.message}'
    record = {'trigger': kind, 'latency_s': None if accepted is None else accepted - sent,
              'outcome': outcome}
    if status is not None:
        record['search_s'] = status.search_time_s + status.pruning_time_s
        record['updated_only'] = status.state == PlannerStatus.UPDATED
    return record


def map_updates(events: int) -> dict:
    """OccupancyMap.updated against a full rebuild for cubes like the benchmark's, added to the
    default world at random free points (seeded)."""
    from quad_world.occupancy import OccupancyMap
    from quad_world.world import Block, World, load_world
    world = load_world('default')
    grid = OccupancyMap.from_world(world, 0.1, 0.2)
    rng = np.random.default_rng(10)
    updates, rebuilds = [], []
    for index in range(events):
        centre = rng.uniform(world.low + 0.5, world.high - 0.5)
        cube = Block(extents=np.array([v for c in centre
                                       for v in (c - CUBE_HALF_M, c + CUBE_HALF_M)]))
        after = World(bounds=world.bounds, blocks=world.blocks + (cube,))
        began = time.perf_counter()
        updated = grid.updated(after, [cube])
        updates.append(time.perf_counter() - began)
        began = time.perf_counter()
        rebuilt = OccupancyMap.from_world(after, 0.1, 0.2)
        rebuilds.append(time.perf_counter() - began)
        assert np.array_equal(updated.occupied, rebuilt.occupied)
    update, rebuild = statistics.median(updates), statistics.median(rebuilds)
    return {'update_median_s': update, 'rebuild_median_s': rebuild,
            'speedup': rebuild / update, 'updates': events}


def summarize(records: list) -> dict:
    measured = [r['latency_s'] for r in records if r['latency_s'] is not None]
    summary = {'events': len(records), 'in_force': len(measured),
               'records': records}
    if measured:
        summary.update(median_s=statistics.median(measured), worst_s=max(measured),
                       meets_targets=statistics.median(measured) <= TARGETS_S['median']
                       and max(measured) <= TARGETS_S['worst'])
        for kind in ('goal', 'map'):
            latencies = [r['latency_s'] for r in records
                         if r['trigger'] == kind and r['latency_s'] is not None]
            if latencies:
                summary[f'{kind}_median_s'] = statistics.median(latencies)
                summary[f'{kind}_worst_s'] = max(latencies)
    return summary


def replanning_ratios(results: dict) -> dict:
    """The map update over a full rebuild, and the events in force per mode (higher is
    better; the latencies have no same-run baseline, their targets are in the figures)."""
    ratios = {'map_update_speedup_over_rebuild': results['map_update']['speedup']}
    for mode, summary in results['modes'].items():
        ratios[f'{mode}: events in force'] = summary['in_force'] / max(summary['events'], 1)
    return ratios


def ms(value) -> str:
    return 'n/a' if value is None or (isinstance(value, float) and math.isnan(value)) \
        else f'{1e3 * value:.1f} ms'


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--events', type=int, default=16, help='events per session')
    parser.add_argument('--runs', type=int, default=2, help='sessions per mode')
    parser.add_argument('--out', type=pathlib.Path,
                        help="keep quad-fly's reports and logs here (default: a temporary "
                        'directory)')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as directory:
        return _run(args, args.out or pathlib.Path(directory))


def _run(args, out: pathlib.Path) -> int:
    env = closed_loop.ros_environment()
    results = {'targets_s': TARGETS_S, 'modes': {}}
    for mode, arguments in MODES.items():
        slug = mode.replace(' ', '-')
        records = [r for run in range(args.runs) for r in run_mode(
            arguments, args.events, env, out / f'{slug}-{run + 1}')]
        summary = summarize(records)
        results['modes'][mode] = summary
        print(f'{mode:>20}: {summary["in_force"]}/{summary["events"]} events in force; '
              f'latency median {ms(summary.get("median_s"))}, worst '
              f'{ms(summary.get("worst_s"))} (goals: {ms(summary.get("goal_median_s"))} / '
              f'{ms(summary.get("goal_worst_s"))}, obstacles: '
              f'{ms(summary.get("map_median_s"))} / {ms(summary.get("map_worst_s"))}); '
              f'targets {ms(TARGETS_S["median"])} / {ms(TARGETS_S["worst"])}')
        for record in records:
            if record['latency_s'] is None:
                print(f'{"":>22}{record["trigger"]}: {record["outcome"]}')
    results['map_update'] = map_update = map_updates(20)
    print(f'map update for a 0.2 m cube on the default world: {ms(map_update["update_median_s"])}'
          f' against a full rebuild of {ms(map_update["rebuild_median_s"])} '
          f'({map_update["speedup"]:.1f}x)')
    write_results('replanning', results, replanning_ratios)
    return 0


if __name__ == '__main__':
    sys.exit(main())
