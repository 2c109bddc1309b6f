"""Benchmark of whole missions through quad-fly on the default world: the planning chain's stage
times and the flight's lock-step real-time factor, for the graph in separate processes (with and
without recording) and in one process.

The baseline, measured in the same run, is the bare ping-pong of the lock-step message types
between two processes (closed_loop.py's): at 500 Hz control its round trips per second / 500 is
the highest real-time factor any lock-step graph of two processes reaches on this machine now.
The targets (issue 6): the planning chain within 0.1 s, a real-time factor of at least 4 with
separate processes.

    .venv/bin/python benchmarks/flight.py [--runs N] [--ping-pong-seconds S]

Prints the figures and writes benchmarks/results/flight.json.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile

import closed_loop  # its ping-pong baseline and ROS environment (benchmarks/ is on sys.path)
from common import write_results

QUAD_FLY = pathlib.Path(sys.executable).parent / 'quad-fly'
CONTROL_RATE_HZ = 500.0
FLIGHT_TIMEOUT_S = 600
MODES = {'separate processes': [], 'separate processes, recording': ['--record'],
         'one process': ['--in-process']}
STAGES = ('map', 'search', 'pruning', 'min_snap', 'time_optimization', 'feasibility', 'repair')


def fly(arguments, env) -> dict:
    """One quad-fly run; its report."""
    with tempfile.TemporaryDirectory() as directory:
        out = pathlib.Path(directory) / 'flight'
        done = subprocess.run([str(QUAD_FLY), '--out', str(out), *arguments], env=env,
                              capture_output=True, text=True, timeout=FLIGHT_TIMEOUT_S)
        if done.returncode != 0:
            raise RuntimeError(f'quad-fly {" ".join(arguments)} failed ({done.returncode}):\n'
                               + done.stdout[-2000:])
        return json.loads((out / 'report.json').read_text())


def summarize(reports) -> dict:
    """Medians over the runs of one mode."""
    def median(key):
        return statistics.median(r[key] for r in reports)
    timings = {stage: statistics.median(r['stage_timings_s'][stage] for r in reports)
               for stage in STAGES + ('total', 'total_without_map')}
    return {'runs': len(reports), 'real_time_factor': median('real_time_factor'),
            'real_time_factors': [r['real_time_factor'] for r in reports],
            'tracking_error_rms_m': median('tracking_error_rms_m'),
            'flight_sim_time_s': median('flight_sim_time_s'),
            'stage_timings_s': timings}


def flight_ratios(results: dict) -> dict:
    """Each mode's real-time factor over the same run's ping-pong limit (higher is better)."""
    limit = results['lock_step_limit_rtf']
    return {f'{mode}: fraction of ping-pong': summary['real_time_factor'] / limit
            for mode, summary in results['modes'].items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=3, help='flights per mode')
    parser.add_argument('--ping-pong-seconds', type=float, default=5.0)
    args = parser.parse_args(argv)
    env = closed_loop.ros_environment()
    round_trips = closed_loop.ping_pong(args.ping_pong_seconds, env)
    limit = round_trips / CONTROL_RATE_HZ
    print(f'ping-pong baseline: {round_trips:.0f} round trips/s: a lock-step limit of '
          f'real-time factor {limit:.2f} at {CONTROL_RATE_HZ:g} Hz')
    results = {'ping_pong_round_trips_per_s': round_trips, 'lock_step_limit_rtf': limit,
               'modes': {}}
    for mode, arguments in MODES.items():
        summary = summarize([fly(arguments, env) for _ in range(args.runs)])
        results['modes'][mode] = summary
        timings = summary['stage_timings_s']
        print(f'{mode:>30}: real-time factor {summary["real_time_factor"]:.2f} '
              f'({summary["real_time_factor"] / limit:.0%} of the ping-pong limit; runs '
              f'{", ".join(f"{r:.2f}" for r in summary["real_time_factors"])}), planning chain '
              f'{1e3 * timings["total"]:.1f} ms ({1e3 * timings["total_without_map"]:.1f} ms '
              f'after the map), tracking RMS {1e3 * summary["tracking_error_rms_m"]:.3f} mm')
    stages = results['modes']['separate processes']['stage_timings_s']
    print('planning chain stages (median, separate processes): ' + ', '.join(
        f'{stage} {1e3 * stages[stage]:.1f} ms' for stage in STAGES))
    write_results('flight', results, flight_ratios)
    return 0


if __name__ == '__main__':
    sys.exit(main())
