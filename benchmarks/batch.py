"""Benchmark of quad-batch: missions per minute on this machine, against the same missions flown
one after another with quad-fly in the same run, and the core engine's speed-up over the graph.

The missions are a controller sweep: the default world's mission with the position gain scaled
by each of --gains factors (a params file each, the `params` factor of the spec). They are flown
three times:
- serially: `quad-fly --in-process --params G` one after another (the baseline);
- `quad-batch --engine graph` on a local Ray with one mission per core (Ray's start-up counted:
  the command's whole wall time);
- `quad-batch --engine core` (the pure cores in one loop, without ROS).
Target (issue 20): the graph batch's rate >= 0.8 x cores x the serial rate. Figures on a shared
machine are under load: the ratios are what to compare, each to its baseline of the same run.

    .venv/bin/python benchmarks/batch.py [--gains 0.8 0.9 1.1 1.2] [--max-parallel N]

Prints the figures and writes benchmarks/results/batch.json.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import yaml

from common import ROOT, write_results

BIN = pathlib.Path(sys.executable).parent
POSITION_GAIN = (16.0, 16.0, 30.0)  # [1/s^2] config/controller.yaml's, scaled by the sweep
TARGET_EFFICIENCY = 0.8
TIMEOUT_S = 900


def write_sweep(folder: pathlib.Path, factors) -> pathlib.Path:
    """The gain files and the spec of the sweep; returns the spec."""
    names = []
    for factor in factors:
        name = f'gains_{factor:g}.yaml'
        gains = [round(g * factor, 6) for g in POSITION_GAIN]
        (folder / name).write_text(yaml.safe_dump(
            {'quad_control': {'ros__parameters': {'position_gain': gains}}}))
        names.append(name)
    spec = folder / 'sweep.yaml'
    spec.write_text(yaml.safe_dump({'factors': {'params': names}, 'timeout_s': 600}))
    return spec


def timed(command, env) -> tuple:
    """([s] wall time, exit code) of a command run from the repository's root (Ray puts the
    driver's working directory on its workers' sys.path: benchmarks/foxglove.py would shadow the
    Foxglove SDK). Exit 1 is a failed mission (a late plan under load...): flown all the same,
    and counted; anything else stops the benchmark."""
    began = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT_S, env=env,
                          cwd=ROOT)
    elapsed = time.monotonic() - began
    if done.returncode not in (0, 1):
        raise SystemExit(f'{command[0]} failed ({done.returncode}): '
                         f'{(done.stdout + done.stderr)[-2000:]}')
    return elapsed, done.returncode


def not_succeeded(table: pathlib.Path) -> int:
    with open(table) as stream:
        return sum(row['status'] != 'succeeded' for row in csv.DictReader(stream))


def per_minute(missions: int, seconds: float) -> float:
    return 60.0 * missions / seconds


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--gains', type=float, nargs='+', default=[0.8, 0.9, 1.1, 1.2])
    parser.add_argument('--max-parallel', type=int, default=os.cpu_count())
    args = parser.parse_args()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    missions, cores = len(args.gains), args.max_parallel
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as directory:
        folder = pathlib.Path(directory)
        spec = write_sweep(folder, args.gains)
        serial_s, serial_failed = 0.0, 0
        for index, factor in enumerate(args.gains):
            seconds, code = timed([str(BIN / 'quad-fly'), '--in-process', '--params',
                                   str(folder / f'gains_{factor:g}.yaml'), '--out',
                                   str(folder / f'serial_{index}')], env)
            serial_s, serial_failed = serial_s + seconds, serial_failed + (code != 0)
        graph_s, _ = timed([str(BIN / 'quad-batch'), str(spec), '--out', str(folder / 'graph'),
                            '--max-parallel', str(cores)], env)
        core_s, _ = timed([str(BIN / 'quad-batch'), str(spec), '--out', str(folder / 'core'),
                           '--max-parallel', str(cores), '--engine', 'core'], env)
        failed = {'serial': serial_failed,
                  'graph_batch': not_succeeded(folder / 'graph' / 'missions.csv'),
                  'core_batch': not_succeeded(folder / 'core' / 'missions.csv')}
    serial_rate, graph_rate = per_minute(missions, serial_s), per_minute(missions, graph_s)
    core_rate = per_minute(missions, core_s)
    efficiency = graph_rate / (cores * serial_rate)
    results = {
        'missions': missions, 'cores': cores, 'gain_factors': args.gains,
        'load_average_before': list(load_before), 'load_average_after': list(os.getloadavg()),
        'serial_quad_fly_s': serial_s, 'graph_batch_s': graph_s, 'core_batch_s': core_s,
        'serial_missions_per_min': serial_rate, 'graph_batch_missions_per_min': graph_rate,
        'core_batch_missions_per_min': core_rate,
        'graph_batch_over_serial': graph_rate / serial_rate,
        'efficiency_vs_cores_x_serial': efficiency,
        'target_efficiency': TARGET_EFFICIENCY, 'target_met': efficiency >= TARGET_EFFICIENCY,
        'core_over_graph_speed_up': core_rate / graph_rate, 'missions_not_succeeded': failed,
    }
    print(json.dumps(results, indent=2))
    write_results('batch', results)
    return 0


if __name__ == '__main__':
    sys.exit(main())
