"""Benchmark of what the live Foxglove view costs a lock-step flight: the real-time factor of
quad-fly on the default world (separate processes, lock-step) with --foxglove against the same
flight without it, in the same run, flights of the modes alternating.

Two views are measured: the bridge with nobody connected (it then subscribes to no stream), and
the worst case, a client (the tests' protocol client) that subscribes to every channel as it is
advertised and reads everything until the flight ends. The target (issue 12): the watched view
costs the lock-step real-time factor at most 10 %. Also reported: what the client received per
second of sim time on the control-rate streams (decimated to 50 Hz).

    .venv/bin/python benchmarks/foxglove.py [--runs N]

Prints the figures and writes benchmarks/results/foxglove.json.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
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
STREAMS = ('/odom', '/cmd_rotor_speeds', '/reference', '/tracking_error', '/tf')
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


def fly_once(arguments, env, watch=None) -> tuple:
    """One quad-fly run; `watch`: None, or (port, the topics to watch or None for every
    channel). Its report and, when watched, messages per second of sim time per topic."""
    with tempfile.TemporaryDirectory() as directory:
        out = pathlib.Path(directory) / 'flight'
        watcher = Watcher(*watch) if watch is not None else None
        if watcher is not None:
            watcher.start()
        done = subprocess.run([str(QUAD_FLY), '--out', str(out), *arguments], env=env,
                              capture_output=True, text=True, timeout=FLIGHT_TIMEOUT_S)
        if done.returncode != 0:
            raise RuntimeError(f'quad-fly {" ".join(arguments)} failed ({done.returncode}):\n'
                               + done.stdout[-2000:])
        received = {}
        if watcher is not None:
            watcher.join(timeout=30)
            received = {topic: _rate(messages)
                        for topic, messages in watcher.client.messages.items()}
        return json.loads((out / 'report.json').read_text()), received


def _rate(messages) -> float:
    """Messages per second of sim time, from their (sim-time) log times."""
    times = sorted(log_time for log_time, _ in messages)
    span = (times[-1] - times[0]) * 1e-9 if len(times) > 1 else 0.0
    return (len(times) - 1) / span if span > 0 else 0.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=3, help='flights per mode')
    args = parser.parse_args(argv)
    env = closed_loop.ros_environment()
    env['ROS_DOMAIN_ID'] = os.environ.get('ROS_DOMAIN_ID', env['ROS_DOMAIN_ID'])
    layout = layout_topics(load_layout())
    # name: (quad-fly options, watched topics: None nobody, ALL every channel, or a set)
    modes = {'without the view': ([], None),
             'view, nobody watching': (['--foxglove'], None),
             'view, the layout watched': (['--foxglove'], layout),
             'view, every channel watched': (['--foxglove'], ALL),
             'one process, without the view': (['--in-process'], None),
             'one process, every channel watched': (['--in-process', '--foxglove'], ALL)}
    factors = {mode: [] for mode in modes}
    received = []
    for _ in range(args.runs):
        for mode, (arguments, topics) in modes.items():
            port = free_port()
            extra = ['--lock-step'] + sum((['--foxglove', str(port)] if a == '--foxglove'
                                           else [a] for a in arguments), [])
            watch = None if topics is None else (port, None if topics is ALL else topics)
            report, counts = fly(extra, env, watch)
            factors[mode].append(report['real_time_factor'])
            if topics is ALL and '--in-process' not in arguments:
                received.append({topic: counts.get(topic, 0.0) for topic in STREAMS})
    results = {'target_cost': TARGET_COST, 'layout_topics': sorted(layout), 'modes': {}}
    print(f'lock-step flights of the default world, {args.runs} per mode, modes alternating')
    for mode, values in factors.items():
        baseline = statistics.median(factors['one process, without the view'
                                             if mode.startswith('one process')
                                             else 'without the view'])
        median = statistics.median(values)
        cost = 1.0 - median / baseline
        results['modes'][mode] = {'real_time_factor': median, 'real_time_factors': values,
                                  'cost': cost}
        print(f'{mode:>36}: real-time factor {median:.2f} (runs '
              f'{", ".join(f"{v:.2f}" for v in values)}), cost {cost:+.1%} of its baseline')
    rates = {topic: statistics.median(r[topic] for r in received) for topic in STREAMS}
    results['watched_messages_per_sim_second'] = rates
    print('the watching client received per second of sim time: '
          + ', '.join(f'{topic} {rate:.1f}' for topic, rate in rates.items()))
    watched_modes = ('view, the layout watched', 'view, every channel watched')
    watched = max(results['modes'][m]['cost'] for m in watched_modes)
    results['within_target'] = watched <= TARGET_COST
    results['failed_flights_flown_again'] = FAILED_FLIGHTS
    print(f'watched view (the worse of layout and every channel, separate processes): '
          f'{watched:+.1%} of the lock-step real-time factor '
          f'({"within" if watched <= TARGET_COST else "OVER"} the {TARGET_COST:.0%} target)')
    write_results('foxglove', results)
    return 0


if __name__ == '__main__':
    sys.exit(main())
