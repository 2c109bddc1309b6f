"""Benchmark of what the live Foxglove view costs a lock-step flight: the real-time factor of
quad-fly on the default world (lock-step) with --foxglove against the same flight without it, in
the same run, flights of the modes alternating; with the nodes as separate processes and all in
one process (--in-process).

Three views are measured in each: the bridge with nobody connected (it then subscribes to no
stream, and the nodes publish none of their copies for viewers), a client (the tests' protocol
client) watching the shipped layout's channels, and one watching every channel as it is
advertised; the clients read everything until the flight ends. The target (issue 12): a watched
view costs the lock-step real-time factor at most 10 %. Also reported: what the client received
per second of sim time on the streams (the copies for viewers, decimated to 50 Hz of sim time).

    .venv/bin/python benchmarks/foxglove.py [--runs N]

Prints the figures and writes benchmarks/results/foxglove.json.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile
import threading

import closed_loop  # its ROS environment (benchmarks/ is on sys.path)
from common import ROOT, write_results

sys.path.insert(0, str(ROOT))  # the tests' Foxglove client
from quad_bringup.foxglove_layout import layout_topics, load_layout  # noqa: E402
from tests.foxglove_client import FoxgloveClient, free_port  # noqa: E402
from websockets.exceptions import ConnectionClosed  # noqa: E402

QUAD_FLY = pathlib.Path(sys.executable).parent / 'quad-fly'
FLIGHT_TIMEOUT_S = 600
TARGET_COST = 0.10
STREAMS = ('/odom', '/sim/ground_truth', '/cmd_rotor_speeds', '/reference', '/tracking_error',
           '/tf')
ALL = 'every channel'


class Watcher(threading.Thread):
    """Subscribes to every channel (or those of `topics`) as it appears and reads until the
    server goes away."""

    def __init__(self, port: int, topics=None):
        super().__init__(daemon=True)
        self.port, self.topics = port, topics
        self.client = None

    def run(self) -> None:
        try:
            self.client = FoxgloveClient(f'ws://127.0.0.1:{self.port}', timeout_s=120.0)
            subscribed = set()
            while True:
                self.client.poll(0.05)
                self.client.subscribe_refused()
                new = set(self.client.topics) - subscribed
                if self.topics is not None:
                    new &= self.topics
                if new:
                    self.client.subscribe(sorted(new))
                    subscribed |= new
        except (ConnectionClosed, OSError, TimeoutError):
            return


FAILED_FLIGHTS = []  # the output of flights that failed and were flown again


def fly(arguments, env, watch=None, tries: int = 3) -> tuple:
    """One quad-fly run (flown again, up to `tries` in all, if it fails: failures are
    reported); its report and, when watched, the messages received per topic."""
    for _ in range(tries - 1):
        try:
            return fly_once(arguments, env, watch)
        except RuntimeError as error:
            FAILED_FLIGHTS.append(str(error))
            print(f'a flight failed and is flown again: {str(error).splitlines()[-5:]}')
    return fly_once(arguments, env, watch)


def cpu_s(who=resource.RUSAGE_CHILDREN) -> float:
    """[s] CPU time (user + system) of the ended child processes and their waited-for ones, or
    (RUSAGE_SELF) of this process: the watching client's thread, the rest of it idle."""
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def fly_once(arguments, env, watch=None) -> tuple:
    """One quad-fly run; `watch`: None, or (port, the topics to watch or None for every
    channel). Its report (with 'cpu_s': the CPU time of quad-fly and its node processes, start-up
    included; 'client_cpu_s': this process's, the client's) and, when watched, messages per
    second of sim time per topic."""
    with tempfile.TemporaryDirectory() as directory:
        out = pathlib.Path(directory) / 'flight'
        watcher = Watcher(*watch) if watch is not None else None
        if watcher is not None:
            watcher.start()
        cpu_before, client_before = cpu_s(), cpu_s(resource.RUSAGE_SELF)
        done = subprocess.run([str(QUAD_FLY), '--out', str(out), *arguments], env=env,
                              capture_output=True, text=True, timeout=FLIGHT_TIMEOUT_S)
        flight_cpu_s = cpu_s() - cpu_before
        client_cpu_s = cpu_s(resource.RUSAGE_SELF) - client_before
        if done.returncode != 0:
            raise RuntimeError(f'quad-fly {" ".join(arguments)} failed ({done.returncode}):\n'
                               + done.stdout[-2000:])
        received = {}
        if watcher is not None:
            watcher.join(timeout=30)
            received = {topic: _rate(messages)
                        for topic, messages in watcher.client.messages.items()}
        report = json.loads((out / 'report.json').read_text())
        report['cpu_s'], report['client_cpu_s'] = flight_cpu_s, client_cpu_s
        return report, received


def _rate(messages) -> float:
    """Messages per second of sim time, from their (sim-time) log times."""
    times = sorted(log_time for log_time, _ in messages)
    span = (times[-1] - times[0]) * 1e-9 if len(times) > 1 else 0.0
    return (len(times) - 1) / span if span > 0 else 0.0


# name: (quad-fly options, watched topics: None nobody, ALL every channel, LAYOUT the layout's)
LAYOUT = 'the layout'
MODES = {}
for _prefix, _options in (('', []), ('one process, ', ['--in-process'])):
    MODES[f'{_prefix}without the view'] = (_options, None)
    MODES[f'{_prefix}view, nobody watching'] = (_options + ['--foxglove'], None)
    MODES[f'{_prefix}view, the layout watched'] = (_options + ['--foxglove'], LAYOUT)
    MODES[f'{_prefix}view, every channel watched'] = (_options + ['--foxglove'], ALL)
WATCHED = [mode for mode, (_, topics) in MODES.items() if topics is not None]


def baseline_of(mode: str) -> str:
    return 'one process, without the view' if mode.startswith('one process') \
        else 'without the view'


def foxglove_ratios(results: dict) -> dict:
    """Each view's real-time factor over its baseline flight without the view, same run
    (higher is better; 1 is free)."""
    return {f'{mode}: over its baseline': figures['ratio']
            for mode, figures in results['modes'].items() if figures['baseline'] != mode}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=3, help='flights per mode')
    parser.add_argument('--graph', choices=('both', 'separate', 'one-process'), default='both',
                        help='separate processes, one process, or both (default)')
    args = parser.parse_args(argv)
    modes = {mode: value for mode, value in MODES.items() if args.graph == 'both'
             or (args.graph == 'one-process') == mode.startswith('one process')}
    env = closed_loop.ros_environment()
    env['ROS_DOMAIN_ID'] = os.environ.get('ROS_DOMAIN_ID', env['ROS_DOMAIN_ID'])
    layout = layout_topics(load_layout())
    factors = {mode: [] for mode in modes}
    cpu = {mode: [] for mode in modes}
    client_cpu = {mode: [] for mode in modes}
    received = {mode: [] for mode in WATCHED if mode in modes}
    for _ in range(args.runs):
        for mode, (arguments, topics) in modes.items():
            port = free_port()
            extra = ['--lock-step'] + sum((['--foxglove', str(port)] if a == '--foxglove'
                                           else [a] for a in arguments), [])
            watch = None if topics is None else (port, layout if topics is LAYOUT else None)
            report, counts = fly(extra, env, watch)
            factors[mode].append(report['real_time_factor'])
            cpu[mode].append(report['cpu_s'])
            client_cpu[mode].append(report['client_cpu_s'])
            if mode in received:
                received[mode].append(counts)
    results = {'target_cost': TARGET_COST, 'layout_topics': sorted(layout), 'runs': args.runs,
               'graph': args.graph, 'modes': {}}
    print(f'lock-step flights of the default world, {args.runs} per mode, modes alternating')
    for mode, values in factors.items():
        baselines = factors[baseline_of(mode)]
        median = statistics.median(values)
        ratio = median / statistics.median(baselines)
        # Each flight against the baseline flight of its round (flown just before it): the
        # machine's load drifts over minutes, so adjacent flights compare better.
        paired = statistics.median(v / b for v, b in zip(values, baselines))
        flight_cpu_s = statistics.median(cpu[mode])
        extra_cpu_s = flight_cpu_s - statistics.median(cpu[baseline_of(mode)])
        results['modes'][mode] = {'real_time_factor': median, 'real_time_factors': values,
                                  'baseline': baseline_of(mode), 'ratio': ratio,
                                  'cost': 1.0 - ratio, 'paired_ratio': paired,
                                  'paired_cost': 1.0 - paired, 'cpu_s': flight_cpu_s,
                                  'cpu_s_runs': cpu[mode], 'extra_cpu_s': extra_cpu_s,
                                  'client_cpu_s': statistics.median(client_cpu[mode])}
        print(f'{mode:>42}: real-time factor {median:.2f} (runs '
              f'{", ".join(f"{v:.2f}" for v in values)}), {ratio:.3f} of its baseline '
              f'(cost {1.0 - ratio:+.1%}; paired by round {1.0 - paired:+.1%}); CPU '
              f'{flight_cpu_s:.1f} s per flight ({extra_cpu_s:+.2f} s), client '
              f'{statistics.median(client_cpu[mode]):.2f} s')
    rates = {mode: {topic: statistics.median(r.get(topic, 0.0) for r in received[mode])
                    for topic in STREAMS} for mode in received}
    results['watched_messages_per_sim_second'] = rates
    for mode in received:
        print(f'{mode}: the client received per second of sim time '
              + ', '.join(f'{topic} {rate:.1f}' for topic, rate in rates[mode].items()
                          if rate))
    watched = max(results['modes'][m]['cost'] for m in received)
    results['worst_watched_cost'] = watched
    results['within_target'] = watched <= TARGET_COST
    results['failed_flights_flown_again'] = FAILED_FLIGHTS
    print(f'watched view (the worst of layout and every channel, separate processes and one '
          f'process): {watched:+.1%} of the lock-step real-time factor '
          f'({"within" if watched <= TARGET_COST else "OVER"} the {TARGET_COST:.0%} target)')
    write_results('foxglove' if args.graph == 'both' else f'foxglove_{args.graph}', results,
                  foxglove_ratios)
    return 0


if __name__ == '__main__':
    sys.exit(main())
