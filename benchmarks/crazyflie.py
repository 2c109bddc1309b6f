"""Benchmark of quad_crazyflie: what the firmware's high-level commander costs a simulator per
step, and what an export's float32 error figure costs quad-traj.

Baselines measured in the same run, reported as ratios:
- the controller's own per-step evaluation of the same trajectory
  (PiecewisePolynomial.evaluate_derivatives up to snap) for HighLevelCommander.step during an
  uploaded 31-piece trajectory (float32, pptraj.c's operations, with the body rates);
- the build of the trajectory (build_trajectory, no time optimisation) for the export's report
  (the float32 evaluation at every sample time against the exact trajectory).

    .venv/bin/python benchmarks/crazyflie.py [--quick]

Prints the figures and writes benchmarks/results/crazyflie.json.
"""
from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from common import write_results
from quad_crazyflie.commander import EstimatedState, HighLevelCommander
from quad_crazyflie.export import CrazyflieExport
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig

SEED = 20261218
PIECES = 31


def waypoints(count: int) -> np.ndarray:
    rng = np.random.default_rng(SEED)
    return np.cumsum(rng.uniform(-0.5, 0.5, (count, 3)), axis=0) + [0.0, 0.0, 1.0]


def per_call(function, calls: int, repeats: int) -> float:
    """[s] the median over `repeats` of the mean time of one of `calls` calls."""
    times = []
    for _ in range(repeats):
        began = time.perf_counter()
        for i in range(calls):
            function(i)
        times.append((time.perf_counter() - began) / calls)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true')
    args = parser.parse_args()
    calls, repeats = (300, 3) if args.quick else (2000, 7)

    began = time.perf_counter()
    trajectory = build_trajectory(waypoints(PIECES + 1),
                                  TrajectoryConfig(optimize_durations=False)).trajectory
    build_s = time.perf_counter() - began
    export = CrazyflieExport.of(trajectory)
    began = time.perf_counter()
    report = export.report()
    report_s = time.perf_counter() - began

    commander = HighLevelCommander()
    estimate = EstimatedState(np.zeros(3), np.zeros(3), 0.0)
    commander.step(0.0, estimate)
    commander.takeoff(1.0, 1.0, time_s=0.0)
    commander.upload_trajectory(1, 0, export.float32_pieces)
    commander.start_trajectory(1, time_s=1.0)
    period = trajectory.duration / calls
    step_s = per_call(lambda i: commander.step(1.0 + i * period, estimate), calls, repeats)
    evaluate_s = per_call(lambda i: trajectory.evaluate_derivatives(i * period, 4), calls,
                          repeats)
    results = {
        'machine': platform.machine(), 'python': platform.python_version(),
        'note': 'taken on a shared machine under load: compare the ratios',
        'pieces': report.pieces, 'max_position_error_m': report.max_position_error_m,
        'commander_step_us': step_s * 1e6, 'controller_evaluation_us': evaluate_s * 1e6,
        'commander_step_over_controller_evaluation': step_s / evaluate_s,
        'export_report_s': report_s, 'build_s': build_s,
        'export_report_over_build': report_s / build_s,
    }
    print(f'{PIECES}-piece trajectory: float32 error {report.max_position_error_m:.3g} m')
    print(f'commander step {step_s * 1e6:.1f} us = {step_s / evaluate_s:.2f}x the '
          f'controller\'s evaluation ({evaluate_s * 1e6:.1f} us)')
    print(f'export report {report_s * 1e3:.1f} ms = {report_s / build_s:.2f}x the build '
          f'({build_s * 1e3:.1f} ms)')
    write_results('crazyflie', results)


if __name__ == '__main__':
    main()
