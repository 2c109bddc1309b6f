"""Soak test of the live graph: an hour of sim time in lock-step of goals, obstacles appearing
ahead of the vehicle and vanishing, and node restarts; does anything grow, drift, get lost or
crash?

quad-fly runs with --wait-for-goal --lock-step --record in separate processes, and this
benchmark's node drives it as replanning.py does: goals (the free goal farthest from the
vehicle) alternate with 0.2 m cubes put on the trajectory ahead (the previous cube taken away).
Every --restart-every sim minutes it kills (SIGKILL) the planner, the trajectory server or the
controller in turn; quad-fly restarts it (docs/reliability.md). It samples the resident set
size of every process of the graph from /proc every few seconds.

Figures:
- per process (each node's process and each of its restarts, the recorder, quad-fly): peak RSS
  and its growth over its life, the median RSS of its last window against its first (windows
  of 10 sim minutes, or a quarter of its life when it lived less than 40);
- replanning latency (event to trajectory in force) over sim time: the median of each quarter
  of the run and the last against the first (drift), leaving out events within 5 s of sim time
  of a restart;
- what quad-fly's report says: restarts, the crash flag, messages lost by the recorder and by
  the monitor, the failure.
Targets (issue 21): RSS growth < 10 % for every process, no crash, no lost message, latency
without drift (last quarter's median <= 1.25 x the first's). quad-fly itself keeps the flight's
ground truth for its report, so its own growth is reported apart from the graph's processes.

    .venv/bin/python benchmarks/soak.py [--sim-minutes 60] [--restart-every 10] [--out DIR]

Prints the figures and writes benchmarks/results/soak.json. An hour of sim time takes about 40
minutes of wall time on the project's 2-core machine, and its bag a few GB in --out.
"""
from __future__ import annotations

import argparse
import os
import pathlib
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import closed_loop  # its ROS environment (benchmarks/ is on sys.path)
from common import write_results
from replanning import QUAD_FLY, EventSource, _record

RESTARTED = ('quad_planner', 'quad_trajectory', 'quad_control')
SAMPLE_PERIOD_S = 5.0        # [s] wall time between RSS samples
WINDOW_S = 600.0             # [s] sim time of the first and last windows of RSS growth
AROUND_RESTART_S = 5.0       # [s] sim time around a restart whose events the drift leaves out
TARGETS = {'rss_growth': 0.10, 'latency_drift': 1.25}
STARTED = re.compile(r'started (\w+) \(pid (\d+)\)')
RESTARTED_AS = re.compile(r'quad-fly: (\w+) .* restarted \(pid (\d+)')
BACK = re.compile(r'quad-fly: (\w+) back after')


class GraphWatch:
    """quad-fly's output read on a thread of its own (to its log, so that its pipe never fills),
    the pids it names, and the RSS of each sampled with the sim time."""

    def __init__(self, process: subprocess.Popen, log_path: pathlib.Path):
        self.process = process
        self.pids = {'quad-fly': process.pid}   # the live process of each node
        self.samples = {}                         # (node, pid) -> [(sim time [s], RSS [B])]
        self.back = threading.Event()
        self.ready = threading.Event()
        self._log = open(log_path, 'w')
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.process.stdout:
            self._log.write(line)
            self._log.flush()
            found = STARTED.search(line) or RESTARTED_AS.search(line)
            if found:
                self.pids[found.group(1)] = int(found.group(2))
            if BACK.search(line):
                self.back.set()
            if 'flying the goals published' in line:
                self.ready.set()

    def sample(self, sim_time_s: float) -> None:
        for node, pid in list(self.pids.items()):
            rss = resident_set_bytes(pid)
            if rss is not None:
                self.samples.setdefault((node, pid), []).append((sim_time_s, rss))

    def close(self) -> None:
        self._log.close()


def resident_set_bytes(pid: int):
    """[B] VmRSS of a live process, None when it is gone."""
    try:
        with open(f'/proc/{pid}/status') as status:
            for line in status:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def growth(samples: list) -> dict:
    """Peak RSS and the growth of the median RSS from the first window to the last."""
    start, end = samples[0][0], samples[-1][0]
    window = min(WINDOW_S, (end - start) / 4)
    first = [rss for t, rss in samples if t <= start + window]
    last = [rss for t, rss in samples if t >= end - window]
    return {'peak_rss_mb': round(max(rss for _, rss in samples) / 2**20, 1),
            'life_sim_s': round(end - start, 1), 'samples': len(samples),
            'growth': (round(statistics.median(last) / statistics.median(first) - 1, 4)
                       if window > 0 and first and last else None)}


def drive(source: EventSource, watch: GraphWatch, args) -> tuple:
    """Events until --sim-minutes of sim time; (event records with their sim times, restart
    sim times)."""
    from quad_msgs.msg import PlannerStatus
    end_s, every_s = args.sim_minutes * 60.0, args.restart_every * 60.0
    records, restarts, previous, index = [], [], None, 0
    next_restart, next_sample = every_s, 0.0
    source.spin(1.0)
    source.answer(source.send_goal(source.farthest_goal()), PlannerStatus.TRIGGER_GOAL)
    while source.sim_time_s < end_s and watch.process.poll() is None:
        if time.monotonic() >= next_sample:
            watch.sample(source.sim_time_s)
            next_sample = time.monotonic() + SAMPLE_PERIOD_S
        if source.sim_time_s >= next_restart:
            restarts.append(restart(source, watch, RESTARTED[len(restarts) % len(RESTARTED)]))
            next_restart += every_s
        index += 1
        at = source.sim_time_s
        if index % 2:
            sent = source.send_goal(source.farthest_goal())
            record = _record('goal', sent, *source.answer(sent, PlannerStatus.TRIGGER_GOAL))
        else:
            cube = source.obstacle_ahead()
            if cube is None:
                source.spin_sim(1.0)
                continue
            name = f'rock{index}'
            sent = source.send_update(add=[(name, cube)], remove=[previous] if previous else [])
            record = _record('map', sent, *source.answer(sent, PlannerStatus.TRIGGER_MAP))
            previous = name
        records.append({**record, 'sim_time_s': round(at, 3)})
        source.spin_sim(2.0)
    watch.sample(source.sim_time_s)
    return records, restarts


def restart(source: EventSource, watch: GraphWatch, node: str) -> dict:
    """SIGKILL `node`'s process; wait (sim time and wall) until quad-fly says it is back."""
    at, pid = source.sim_time_s, watch.pids[node]
    watch.back.clear()
    os.kill(pid, signal.SIGKILL)
    deadline = time.monotonic() + 60.0
    while not watch.back.is_set() and time.monotonic() < deadline:
        source.spin(0.05)
    return {'node': node, 'sim_time_s': round(at, 3), 'back': watch.back.is_set()}


def latency_drift(records: list, restarts: list) -> dict:
    """The median latency of each quarter of the run, events near a restart left out."""
    near = [r['sim_time_s'] for r in restarts]
    kept = [r for r in records if r['latency_s'] is not None
            and all(abs(r['sim_time_s'] - t) > AROUND_RESTART_S for t in near)]
    if len(kept) < 8:
        return {'quarters_ms': None, 'drift': None, 'events': len(kept)}
    size = len(kept) // 4
    quarters = [kept[i * size:(i + 1) * size] for i in range(4)]
    medians = [statistics.median(r['latency_s'] for r in q) * 1e3 for q in quarters]
    return {'quarters_ms': [round(m, 1) for m in medians], 'drift': round(medians[-1] /
            medians[0], 3), 'events': len(kept)}


def soak(args, out: pathlib.Path) -> dict:
    from quad_world.world import load_world
    env = closed_loop.ros_environment()
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    flight = out / 'flight'
    process = subprocess.Popen(
        [str(QUAD_FLY), '--wait-for-goal', '--lock-step', '--record', '--restarts', '1000',
         '--out', str(flight)], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True)
    watch = GraphWatch(process, out / 'quad-fly.log')
    try:
        if not watch.ready.wait(timeout=120):
            raise RuntimeError(f'quad-fly never flew: see {out / "quad-fly.log"}')
        source = EventSource(load_world('default'))
        try:
            records, restarts = drive(source, watch, args)
        finally:
            source.close()
    finally:
        process.send_signal(signal.SIGINT)
        process.wait(timeout=300)
        watch.close()
    return summarize(records, restarts, watch, flight / 'report.json')


def summarize(records, restarts, watch: GraphWatch, report_path: pathlib.Path) -> dict:
    import json
    report = json.loads(report_path.read_text()) if report_path.exists() else {}
    processes = {f'{node} (pid {pid})': growth(samples)
                 for (node, pid), samples in watch.samples.items() if len(samples) >= 2}
    graph = [p['growth'] for name, p in processes.items()
             if not name.startswith('quad-fly') and p['growth'] is not None]
    drift = latency_drift(records, restarts)
    bag = report.get('bag') or {}
    return {
        'sim_time_s': max((r['sim_time_s'] for r in records), default=0.0),
        'events': len(records), 'in_force': sum(r['latency_s'] is not None for r in records),
        'restarts': restarts, 'restarts_in_report': len(report.get('restarts', [])),
        'processes': processes, 'max_graph_rss_growth': max(graph, default=None),
        'latency': drift, 'crashed': report.get('crashed'), 'failure': report.get('failure'),
        'lost_messages': {'recorder': bag.get('lost_messages'),
                          'monitor_odom': report.get('odom_messages_lost')},
        'targets': TARGETS, 'records': records}


def verdict(results: dict) -> list:
    """What missed its target, in words (empty: every target met)."""
    misses = []
    growth_max = results['max_graph_rss_growth']
    if growth_max is None or growth_max >= TARGETS['rss_growth']:
        misses.append(f'RSS growth {growth_max} (target < {TARGETS["rss_growth"]:.0%})')
    if results['crashed'] is not False:
        misses.append(f'crashed: {results["crashed"]}')
    lost = results['lost_messages']
    if lost['recorder'] != {} or lost['monitor_odom'] != 0:
        misses.append(f'lost messages: {lost}')
    drift = results['latency']['drift']
    if drift is None or drift > TARGETS['latency_drift']:
        misses.append(f'latency drift {drift} (target <= {TARGETS["latency_drift"]})')
    if not all(r['back'] for r in results['restarts']):
        misses.append('a restarted node never came back')
    return misses


def print_figures(results: dict) -> None:
    print(f'soak: {results["sim_time_s"] / 60:.1f} sim minutes, {results["events"]} events '
          f'({results["in_force"]} in force), {len(results["restarts"])} restarts')
    for name, figures in results['processes'].items():
        grown = 'n/a' if figures['growth'] is None else f'{figures["growth"]:+.1%}'
        print(f'  {name:28s} peak {figures["peak_rss_mb"]:7.1f} MB, growth {grown} over '
              f'{figures["life_sim_s"] / 60:.1f} sim min')
    latency = results['latency']
    print(f'  latency medians by quarter [ms]: {latency["quarters_ms"]}, drift '
          f'{latency["drift"]}')
    print(f'  crashed {results["crashed"]}, lost {results["lost_messages"]}, failure '
          f'{results["failure"]!r}')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--sim-minutes', type=float, default=60.0,
                        help='[min] sim time of the soak (default 60)')
    parser.add_argument('--restart-every', type=float, default=10.0,
                        help='[min] sim time between node restarts (default 10)')
    parser.add_argument('--out', help='where the flight, its bag and log go (default: a '
                        'temporary directory, removed)')
    args = parser.parse_args(argv)
    if not (args.sim_minutes > 0 and args.restart_every > 0):
        parser.error('--sim-minutes and --restart-every must be > 0')
    with tempfile.TemporaryDirectory(prefix='soak-') as scratch:
        out = pathlib.Path(args.out or scratch)
        out.mkdir(parents=True, exist_ok=True)
        results = soak(args, out)
    print_figures(results)
    misses = verdict(results)
    results['missed'] = misses
    write_results('soak', results)
    for miss in misses:
        print(f'soak: missed: {miss}', file=sys.stderr)
    return 1 if misses else 0


if __name__ == '__main__':
    sys.exit(main())
