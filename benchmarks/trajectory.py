"""Benchmark of quad_trajectory: min-snap solve time against segment count, the segment-time
optimisation, the whole planning chain on the default world, the collision repair on every
shipped world, and rotorpy's MinSnap.

Baselines measured in the same run, reported as ratios:
- the seed's sparse QP solved by OSQP (quad_trajectory.minsnap OSQP) for the direct banded solve;
- the seed's finite-difference gradient for the analytic one in the time optimisation;
- rotorpy's MinSnap (dense cvxopt QPs, in its own interpreter, on the same waypoints and segment
  times; its trajectory is compared with ours too), when `import rotorpy` works here or
  --rotorpy-python / $ROTORPY_PYTHON names an interpreter with it; else skipped.

    .venv/bin/python benchmarks/trajectory.py [--rotorpy-python PATH] [--quick]

Prints the figures and writes benchmarks/results/trajectory.json.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import pathlib
import platform
import statistics
import sys
import time

import numpy as np

from common import RotorpyError, rotorpy_python, run_rotorpy, write_results
from quad_planner.planner import Planner
from quad_world.world import load_world
from quad_trajectory.builder import build_trajectory, initial_segment_durations, warm_up
from quad_trajectory.config import FINITE_DIFFERENCE, TrajectoryConfig
from quad_trajectory.minsnap import OSQP, MinSnapProblem, min_snap_cost, solve_min_snap
from quad_trajectory.time_optimization import optimize_segment_durations

ROOT = pathlib.Path(__file__).resolve().parents[1]
WORLD = ROOT / 'config' / 'worlds' / 'default.json'
WAYPOINT_COUNTS = (10, 30, 100, 300, 1000)
ROTORPY_COUNTS = (10, 30, 100)  # cvxopt's dense QPs: 100 waypoints take seconds already
QUICK_COUNTS = (10, 30, 100)
AVERAGE_SPEED = 1.0  # [m/s] rotorpy's v_avg: segment durations = length / speed, for both sides
CHAIN_BUDGET_S = 0.1
SEED = 20240605

# Runs in rotorpy's interpreter: JSON in on stdin, JSON out on stdout.
ROTORPY_RUNNER = r'''
import json, sys, time
import numpy as np
from rotorpy.trajectories.minsnap import MinSnap
job = json.load(sys.stdin)
points = np.array(job['points'])
elapsed = []
for _ in range(job['repeats']):
    began = time.perf_counter()
    trajectory = MinSnap(points, v_avg=job['v_avg'], v_max=job['v_max'], verbose=False)
    elapsed.append(time.perf_counter() - began)
samples = [trajectory.update(t)['x'].tolist() for t in job['times']]
json.dump({'elapsed_s': elapsed, 'durations': trajectory.delta_t.tolist(),
           'positions': samples}, sys.stdout)
'''


def random_walk(count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 3) waypoints with steps of 0.5..1.5 m in random directions (rotorpy merges
    points closer than 0.1 m; these never are)."""
    steps = rng.normal(size=(count - 1, 3))
    steps *= (rng.uniform(0.5, 1.5, count - 1) / np.linalg.norm(steps, axis=1))[:, None]
    return np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])


def times_at_speed(waypoints: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.diff(waypoints, axis=0), axis=1) / AVERAGE_SPEED


def best_of(function, repeats: int) -> float:
    elapsed = []
    for _ in range(repeats):
        began = time.perf_counter()
        function()
        elapsed.append(time.perf_counter() - began)
    return min(elapsed)


def repeats_for(count: int) -> int:
    return 20 if count <= 100 else 5


def scaling(counts, rng) -> list:
    rows = []
    for count in counts:
        waypoints = random_walk(count, rng)
        problem, times = MinSnapProblem(waypoints), times_at_speed(waypoints)
        repeats = repeats_for(count)
        direct = best_of(lambda: solve_min_snap(problem, times), repeats)
        gradient = best_of(lambda: min_snap_cost(problem, times, gradient=True), repeats)
        qp = best_of(lambda: solve_min_snap(problem, times, OSQP), max(2, repeats // 4))
        difference = np.abs(solve_min_snap(problem, times).costs
                            / solve_min_snap(problem, times, OSQP).costs - 1.0).max()
        rows.append({'waypoints': count, 'direct_s': direct, 'cost_and_gradient_s': gradient,
                     'osqp_s': qp, 'osqp_over_direct': qp / direct,
                     'direct_per_segment_us': 1e6 * direct / (count - 1),
                     'osqp_cost_relative_difference': float(difference)})
        print(f'  {count:5d} waypoints: direct {1e3 * direct:8.3f} ms '
              f'({1e6 * direct / (count - 1):6.1f} us/segment), cost+gradient '
              f'{1e3 * gradient:8.3f} ms, OSQP {1e3 * qp:8.2f} ms = {qp / direct:5.1f}x, '
              f'costs agree to {difference:.1e}')
    return rows


def growth_exponent(rows, key: str) -> float:
    """Slope of log(time) against log(segments) over the counts >= 100 (below, fixed
    per-call costs dominate): 1 is linear."""
    large = [r for r in rows if r['waypoints'] >= 100]
    if len(large) < 2:
        return float('nan')
    x = np.log([r['waypoints'] - 1 for r in large])
    y = np.log([r[key] for r in large])
    return float(np.polyfit(x, y, 1)[0])


def time_optimisation(cases, config: TrajectoryConfig) -> list:
    rows = []
    unlimited = dataclasses.replace(config, time_budget_s=1e9, max_iterations=1000)
    for name, waypoints in cases:
        problem = MinSnapProblem(waypoints)
        initial = initial_segment_durations(np.asarray(waypoints, dtype=float), config)
        row = {'case': name, 'waypoints': len(waypoints)}
        for label, settings in (('analytic', unlimited),
                                ('finite_difference', dataclasses.replace(
                                    unlimited, gradient=FINITE_DIFFERENCE)),
                                ('default_config', config)):
            runs = [optimize_segment_durations(problem, initial, settings.time_optimization())
                    for _ in range(5)]
            result = min(runs, key=lambda r: r.wall_time_s)
            row[label] = {'wall_time_s': result.wall_time_s, 'iterations': result.iterations,
                          'evaluations': result.evaluations, 'stop': result.stop_reason,
                          'initial_cost': result.initial_cost, 'cost': result.cost}
        row['finite_difference_over_analytic'] = (row['finite_difference']['wall_time_s']
                                                  / row['analytic']['wall_time_s'])
        analytic, default = row['analytic'], row['default_config']
        print(f'  {name:>22}: analytic {1e3 * analytic["wall_time_s"]:7.2f} ms, '
              f'{analytic["iterations"]:3d} it, cost {analytic["initial_cost"]:.4g} -> '
              f'{analytic["cost"]:.4g}; finite differences '
              f'{row["finite_difference_over_analytic"]:5.1f}x slower; default config '
              f'{1e3 * default["wall_time_s"]:6.2f} ms ({default["stop"]}, cost '
              f'{default["cost"] / analytic["cost"] - 1:+.1e} of the optimum)')
        rows.append(row)
    return rows


def chain(config: TrajectoryConfig, repeats: int) -> dict:
    """Map, A*, pruning, min-snap, time optimisation, repair, feasibility on the default world
    (warm: the planner's kernels compiled and the solver warmed up, as in the nodes)."""
    world = load_world(WORLD)
    maps, plans, builds, totals = [], [], [], []
    warm_up(config)
    for _ in range(repeats):
        began = time.perf_counter()
        planner = Planner(world)
        planned = planner.plan(world.start, world.goal)
        result = build_trajectory(planned.waypoints, config, planner.map)
        totals.append(time.perf_counter() - began - planner.compile_time_s)
        maps.append(planner.map_time_s)
        plans.append(planned.search_time_s + planned.pruning_time_s)
        builds.append(result)
    median = statistics.median
    summary = {
        'waypoints': int(planned.waypoints.shape[0]),
        'trajectory_waypoints': result.num_waypoints,
        'map_s': median(maps), 'search_and_pruning_s': median(plans),
        'trajectory_s': median(r.solve_time_s for r in builds),
        'min_snap_s': median(r.min_snap_time_s for r in builds),
        'time_optimization_s': median(r.time_optimization_time_s for r in builds),
        'repair_s': median(r.repair_time_s for r in builds),
        'feasibility_s': median(r.feasibility_time_s for r in builds),
        'total_s': median(totals), 'total_min_s': min(totals), 'budget_s': CHAIN_BUDGET_S,
        'iterations': result.iterations, 'repair_rounds': result.repair_rounds,
        'time_scale': result.time_scale, 'binding_limit': result.binding_limit,
        'total_time_s': result.total_time_s, 'cost_mean': result.cost_mean,
    }
    summary['total_over_budget'] = summary['total_s'] / CHAIN_BUDGET_S
    print(f'  map {1e3 * summary["map_s"]:.1f} ms + search/pruning '
          f'{1e3 * summary["search_and_pruning_s"]:.1f} ms + trajectory '
          f'{1e3 * summary["trajectory_s"]:.1f} ms (min-snap {1e3 * summary["min_snap_s"]:.2f}, '
          f'time optimisation {1e3 * summary["time_optimization_s"]:.1f}, repair '
          f'{1e3 * summary["repair_s"]:.1f}, feasibility {1e3 * summary["feasibility_s"]:.1f})'
          f' = {1e3 * summary["total_s"]:.1f} ms median, {1e3 * summary["total_min_s"]:.1f} ms '
          f'best, budget {1e3 * CHAIN_BUDGET_S:.0f} ms')
    print(f'  {summary["waypoints"]} waypoints -> {summary["trajectory_waypoints"]} after '
          f'{summary["repair_rounds"]} repair round(s); {summary["iterations"]} iterations; '
          f'{summary["total_time_s"]:.2f} s flight, {summary["binding_limit"] or "no"} limit '
          f'binding (stretch {summary["time_scale"]:.3f})')
    return summary


def shipped_worlds(config: TrajectoryConfig) -> dict:
    """Every world in config/worlds/ from its start to its goal: the pruned waypoints, the
    collision-repair rounds and the build time (warm, one run each)."""
    rows = {}
    for path in sorted(WORLD.parent.glob('*.json')):
        world = load_world(path)
        planner = Planner(world)
        planned = planner.plan(world.start, world.goal)
        result = build_trajectory(planned.waypoints, config, planner.map)
        rows[path.stem] = {'waypoints': planned.num_waypoints,
                           'trajectory_waypoints': result.num_waypoints,
                           'repair_rounds': result.repair_rounds,
                           'plan_s': planned.planning_time_s, 'build_s': result.solve_time_s}
        print(f'  {path.stem:>10}: {planned.num_waypoints:3d} waypoints -> '
              f'{result.num_waypoints:3d} after {result.repair_rounds} repair round(s); plan '
              f'{1e3 * planned.planning_time_s:5.1f} ms, build '
              f'{1e3 * result.solve_time_s:5.1f} ms')
    return rows


def compare_with_rotorpy(python: str, counts, rng) -> list:
    rows = []
    for count in counts:
        waypoints = random_walk(count, rng)
        times = times_at_speed(waypoints)
        # Both sides solve x, y, z and a (zero) yaw axis.
        problem = MinSnapProblem(np.column_stack([waypoints, np.zeros(count)]))
        ours = best_of(lambda: solve_min_snap(problem, times), repeats_for(count))
        trajectory = solve_min_snap(problem, times).trajectory
        sample_times = np.linspace(0.0, trajectory.duration, 200)
        # v_max high enough that rotorpy's midpoint speed inequalities stay inactive: then both
        # solve the same problem (rotorpy imposes C4, our optimum is C6).
        job = {'points': waypoints.tolist(), 'v_avg': AVERAGE_SPEED, 'v_max': 1e3,
               'repeats': 1 if count >= 100 else 3, 'times': sample_times.tolist()}
        try:
            answer = run_rotorpy(python, ROTORPY_RUNNER, job, timeout_s=1800)
        except RotorpyError as error:
            print(f'  {error}')
            return rows
        theirs = min(answer['elapsed_s'])
        difference = float(np.abs(np.array(answer['positions'])
                                  - trajectory.evaluate(sample_times)[:, :3]).max())
        same_times = bool(np.allclose(answer['durations'], times, rtol=1e-12))
        rows.append({'waypoints': count, 'rotorpy_s': theirs, 'ours_s': ours,
                     'rotorpy_over_ours': theirs / ours, 'max_position_difference_m': difference,
                     'same_segment_times': same_times})
        print(f'  {count:5d} waypoints: rotorpy {theirs:8.3f} s, ours {1e3 * ours:7.3f} ms = '
              f'{theirs / ours:8.0f}x faster; trajectories differ by <= {difference:.1e} m')
    return rows


def trajectory_ratios(results: dict) -> dict:
    """OSQP over the direct solve at the most waypoints, the finite-difference gradient over
    the analytic one per case, rotorpy's MinSnap over ours at the most waypoints (higher is
    better)."""
    largest = max(results['scaling'], key=lambda row: row['waypoints'])
    ratios = {'osqp_over_direct_largest': largest['osqp_over_direct']}
    for row in results['time_optimization']:
        ratios[f'{row["case"]}: finite difference over analytic'] = \
            row['finite_difference_over_analytic']
    if results.get('rotorpy'):
        rows = results['rotorpy'] if isinstance(results['rotorpy'], list) \
            else results['rotorpy'].get('rows', [])
        if rows:
            last = max(rows, key=lambda row: row['waypoints'])
            ratios['rotorpy_over_ours_largest'] = last['rotorpy_s'] / last['ours_s']
    return ratios


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rotorpy-python', help='an interpreter with rotorpy installed')
    parser.add_argument('--quick', action='store_true', help='up to 100 waypoints only')
    args = parser.parse_args(argv)
    rng = np.random.default_rng(SEED)
    config = TrajectoryConfig()
    counts = QUICK_COUNTS if args.quick else WAYPOINT_COUNTS
    results = {'machine': platform.processor() or platform.machine(),
               'python': platform.python_version(), 'cpus': os.cpu_count(),
               'load_average': os.getloadavg()}
    warm_up(config)
    print('min-snap solve against waypoint count (best of repeats; baseline: OSQP on the '
          "seed's sparse QP):")
    results['scaling'] = scaling(counts, rng)
    results['growth_exponent_direct'] = growth_exponent(results['scaling'], 'direct_s')
    results['growth_exponent_osqp'] = growth_exponent(results['scaling'], 'osqp_s')
    print(f'  growth exponent (log time / log segments, >= 100 waypoints): direct '
          f'{results["growth_exponent_direct"]:.2f}, OSQP {results["growth_exponent_osqp"]:.2f}'
          ' (1 = linear)')
    print('segment-time optimisation (baseline: the finite-difference gradient):')
    world = load_world(WORLD)
    planned = Planner(world).plan(world.start, world.goal)
    cases = [('default world', planned.waypoints), ('random walk, 10', random_walk(10, rng)),
             ('random walk, 30', random_walk(30, rng))]
    results['time_optimization'] = time_optimisation(cases, config)
    print('whole planning chain on config/worlds/default.json (warm):')
    results['chain'] = chain(config, repeats=3 if args.quick else 7)
    print('shipped worlds, start to goal (collision repair rounds):')
    results['worlds'] = shipped_worlds(config)
    python = rotorpy_python(args.rotorpy_python)
    if python is None:
        print('rotorpy: skipped (not importable here; give --rotorpy-python PATH or set '
              'ROTORPY_PYTHON)')
        results['rotorpy'] = None
    else:
        print(f'rotorpy MinSnap ({python}; same waypoints and segment durations, 4 axes each):')
        results['rotorpy'] = compare_with_rotorpy(python, ROTORPY_COUNTS, rng)
    write_results('trajectory', results, trajectory_ratios)
    return 0


if __name__ == '__main__':
    sys.exit(main())
