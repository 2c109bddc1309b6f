"""Benchmark of the swarm's deconfliction (issue 18): planning time for N = 4, 8, 16 and 32
vehicles on the antipodal swap in an open room, the makespan against the longest solo
trajectory, the closest approach on the exact polynomials, and the latency of a deconflicted
replan with 16 vehicles in flight.

The baseline, in the same run: each vehicle planned alone with today's planner and trajectory
core (quad_planner.Planner's search and pruning, then quad_trajectory's build_trajectory with its
collision repair), on the same map: the sum of their planning times, the longest of their
durations (the makespan a swarm would have if nobody were in anybody's way) and, for the
replans, the same vehicle replanned alone from the same moving state.

Targets (issue 18): 16 vehicles planned in <= 2 s; makespan <= 2x the longest solo trajectory;
separation >= 1.0 normalised (here as planned, proven on the exact polynomials: the flown ground
truth needs the swarm's simulator); replanning median <= 100 ms with 16 vehicles in flight.

    .venv/bin/python benchmarks/deconfliction.py [--counts 4 8 16 32] [--repeats R]

Prints the figures and writes benchmarks/results/deconfliction.json. Wall times on a shared
machine: read them against the same-run baselines.
"""
from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import time

import numpy as np

from common import write_results

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from quad_deconfliction.config import DeconflictionConfig  # noqa: E402
from quad_deconfliction.lattice import Lattice  # noqa: E402
from quad_deconfliction.motion import Motion  # noqa: E402
from quad_deconfliction.planning import SwarmPlanner  # noqa: E402
from quad_planner.planner import Planner  # noqa: E402
from quad_trajectory.builder import build_trajectory  # noqa: E402
from quad_trajectory.config import TrajectoryConfig  # noqa: E402
from quad_trajectory.timed_waypoints import TimedMinSnap  # noqa: E402
from quad_world.occupancy import OccupancyMap  # noqa: E402
from quad_world.world import Block  # noqa: E402
from tests.quad_deconfliction import scenes  # noqa: E402

COUNTS = (4, 8, 16, 32)
REPLAN_COUNT = 16
REPLAN_SWITCH_S = 2.0        # [s] into the flight: every vehicle is moving
REPLAN_GOAL_RAISE_M = 0.6    # [m] each event moves one vehicle's goal this much up
TARGETS = {'planning_16_s': 2.0, 'makespan_over_solo': 2.0, 'separation': 1.0,
           'replan_median_s': 0.100}


def solo_baseline(planner: Planner, requests) -> dict:
    """Every vehicle alone: today's planner and trajectory core on the same map."""
    began = time.perf_counter()
    trajectories = {}
    for request in requests:
        path = planner.plan(request.start, request.goal)
        built = build_trajectory(path.waypoints, TrajectoryConfig(), occupancy_map=planner.map)
        trajectories[request.name] = built.trajectory
    durations = {name: t.duration for name, t in trajectories.items()}
    return {'planning_time_s': time.perf_counter() - began, 'durations': durations,
            'longest_s': max(durations.values()), 'trajectories': trajectories}


def dynamics(motions) -> dict:
    """[m/s, m/s^2] the highest speed and acceleration of the trajectories, sampled at 1 ms."""
    speed = acceleration = 0.0
    for motion in motions:
        for _, trajectory in motion.pieces:
            times = np.arange(0.0, trajectory.duration, 1e-3)
            speed = max(speed, float(np.linalg.norm(trajectory.evaluate(times, 1)[:, :3],
                                                    axis=1).max()))
            acceleration = max(acceleration, float(np.linalg.norm(
                trajectory.evaluate(times, 2)[:, :3], axis=1).max()))
    return {'max_speed_mps': speed, 'max_acceleration_mps2': acceleration}


def swap_figures(count: int, repeats: int) -> dict:
    scene = scenes.swap(count)
    solo_planner = Planner(scene.world, scenes.MAP_RESOLUTION_M, scenes.MAP_MARGIN_M)
    swarm = SwarmPlanner(solo_planner.map, TimedMinSnap())
    times, plan = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        plan = swarm.plan(scene.requests, budget_s=60.0)
        times.append(time.perf_counter() - began)
    solo = solo_baseline(solo_planner, scene.requests)
    delays = [plan.vehicles[name].arrival_time - duration
              for name, duration in solo['durations'].items()]
    first, second, closest_time, closest_distance = plan.closest
    return {
        'vehicles': count, 'planning_time_s': statistics.median(times),
        'solo_planning_time_s': solo['planning_time_s'], 'makespan_s': plan.makespan,
        'longest_solo_s': solo['longest_s'], 'makespan_over_solo': plan.makespan /
        solo['longest_s'], 'held': list(plan.held), 'attempts': plan.attempts,
        'separation_lower_bound': plan.separation.lower_bound,
        'closest': {'pair': [first, second], 'time_s': closest_time,
                    'distance': closest_distance},
        'delay_against_solo_s': {'max': max(delays), 'mean': float(np.mean(delays))},
        **dynamics(plan.motions.values()),
        'solo_max_speed_mps': dynamics(
            Motion.single(t) for t in solo['trajectories'].values())['max_speed_mps'],
        'expansions': sum(v.expansions for v in plan.vehicles.values()),
        'repairs': sum(v.repairs for v in plan.vehicles.values())}


def replan_figures() -> dict:
    """Every vehicle of the 16-swap, one at a time, gets a goal 0.6 m above its own at 2 s."""
    scene = scenes.swap(REPLAN_COUNT)
    solo_planner = Planner(scene.world, scenes.MAP_RESOLUTION_M, scenes.MAP_MARGIN_M)
    swarm = SwarmPlanner(solo_planner.map, TimedMinSnap())
    plan = swarm.plan(scene.requests, budget_s=60.0)
    solo = solo_baseline(solo_planner, scene.requests)['trajectories']
    latencies, solo_latencies, outcomes, separations, replanned = [], [], [], [], []
    for request in scene.requests:
        goal = request.goal + np.array([0.0, 0.0, REPLAN_GOAL_RAISE_M])
        began = time.perf_counter()
        result = swarm.replan(plan.motions, plan.order, request.name, goal, REPLAN_SWITCH_S)
        latencies.append(time.perf_counter() - began)
        outcomes.append(result.vehicles[request.name].status)
        replanned.append(result.vehicles[request.name].motion)
        separations.append(result.separation.lower_bound)
        # Today's replan of the same event: the vehicle alone, from its solo trajectory's state.
        state = solo[request.name].evaluate_derivatives(REPLAN_SWITCH_S, 3)[:, :3]
        began = time.perf_counter()
        path = solo_planner.plan(state[0], goal)
        build_trajectory(path.waypoints, TrajectoryConfig(), occupancy_map=solo_planner.map,
                         start_velocity=state[1], start_acceleration=state[2],
                         start_jerk=state[3])
        solo_latencies.append(time.perf_counter() - began)
    return {'vehicles_in_flight': REPLAN_COUNT, 'events': len(latencies),
            'median_s': statistics.median(latencies), 'max_s': max(latencies),
            'solo_median_s': statistics.median(solo_latencies),
            'planned': outcomes.count('planned'), 'held': outcomes.count('held'),
            'separation_lower_bound': min(separations), **dynamics(replanned)}


def lattice_update_figures() -> dict:
    """A 0.4 m block appearing in the 16-swap's room: the lattice updated where the map changed,
    against the lattice built again (what a replan on the new map would pay otherwise)."""
    scene = scenes.swap(REPLAN_COUNT)
    before = OccupancyMap.from_world(scene.world, scenes.MAP_RESOLUTION_M, scenes.MAP_MARGIN_M)
    lattice = Lattice.of(before, DeconflictionConfig().lattice_spacing_m)
    block = Block([1.0, 1.4, 1.0, 1.4, 0.0, 3.0], name='appeared')
    after = before.updated(scenes.with_block(scene, block), [block])
    updates, rebuilds = [], []
    for _ in range(3):
        began = time.perf_counter()
        lattice.updated(after)
        updates.append(time.perf_counter() - began)
        began = time.perf_counter()
        Lattice.of(after, DeconflictionConfig().lattice_spacing_m)
        rebuilds.append(time.perf_counter() - began)
    return {'update_s': min(updates), 'rebuild_s': min(rebuilds)}


def ratios(results: dict) -> dict:
    by_count = {row['vehicles']: row for row in results['swap']}
    sixteen = by_count[16]
    return {
        'planning_16_target_over_time': TARGETS['planning_16_s'] / sixteen['planning_time_s'],
        'solo_planning_over_swarm_16': sixteen['solo_planning_time_s']
        / sixteen['planning_time_s'],
        'makespan_target_over_ratio_16': TARGETS['makespan_over_solo']
        / sixteen['makespan_over_solo'],
        'separation_16': sixteen['separation_lower_bound'],
        'replan_target_over_median': TARGETS['replan_median_s'] / results['replan']['median_s'],
        'solo_replan_over_swarm_replan': results['replan']['solo_median_s']
        / results['replan']['median_s'],
        'lattice_rebuild_over_update': results['lattice']['rebuild_s']
        / results['lattice']['update_s']}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--counts', type=int, nargs='+', default=list(COUNTS))
    parser.add_argument('--repeats', type=int, default=1,
                        help='plans per count (the median is reported)')
    args = parser.parse_args(argv)
    if 16 not in args.counts or args.repeats < 1:
        parser.error('--counts must include 16 (the targets are at 16) and --repeats be >= 1')
    rows = []
    for count in args.counts:
        row = swap_figures(count, args.repeats)
        rows.append(row)
        print(f"swap {count:2d}: planned in {row['planning_time_s']:.3f} s (solo plans "
              f"{row['solo_planning_time_s']:.3f} s), makespan {row['makespan_s']:.2f} s = "
              f"{row['makespan_over_solo']:.2f}x the longest solo {row['longest_solo_s']:.2f} s,"
              f" separation >= {row['separation_lower_bound']:.3f}, held {row['held']}, max "
              f"speed {row['max_speed_mps']:.2f} m/s (solo {row['solo_max_speed_mps']:.2f}), "
              f"max acceleration {row['max_acceleration_mps2']:.1f} m/s^2")
    replan = replan_figures()
    print(f"replanning with {replan['vehicles_in_flight']} in flight: median "
          f"{1e3 * replan['median_s']:.1f} ms, max {1e3 * replan['max_s']:.1f} ms (solo replan "
          f"median {1e3 * replan['solo_median_s']:.1f} ms), {replan['planned']} planned, "
          f"{replan['held']} held, separation >= {replan['separation_lower_bound']:.3f}, max "
          f"speed {replan['max_speed_mps']:.2f} m/s, max acceleration "
          f"{replan['max_acceleration_mps2']:.2f} m/s^2")
    lattice = lattice_update_figures()
    print(f"a new block: lattice updated in {1e3 * lattice['update_s']:.1f} ms, rebuilt in "
          f"{1e3 * lattice['rebuild_s']:.1f} ms")
    sixteen = next(row for row in rows if row['vehicles'] == 16)
    met = {'planning_16_s': sixteen['planning_time_s'] <= TARGETS['planning_16_s'],
           'makespan_over_solo': all(r['makespan_over_solo'] <= TARGETS['makespan_over_solo']
                                     for r in rows),
           'separation': all(r['separation_lower_bound'] >= TARGETS['separation'] and
                             not r['held'] for r in rows)
           and replan['separation_lower_bound'] >= TARGETS['separation'],
           'replan_median_s': replan['median_s'] <= TARGETS['replan_median_s']}
    print('targets: ' + ', '.join(f"{k} {'met' if v else 'MISSED'}" for k, v in met.items()))
    write_results('deconfliction', {'swap': rows, 'replan': replan, 'lattice': lattice,
                                    'targets': TARGETS,
                                    'met': met, 'date': time.strftime('%Y-%m-%d'),
                                    'note': 'wall times on a shared 2-core machine'}, ratios)
    return 0 if all(met.values()) else 1


if __name__ == '__main__':
    sys.exit(main())
