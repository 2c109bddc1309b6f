"""Benchmark of the quad_planner search against a plain heapq A* in Python on the same maps.

Scenes (seeded, built here):
1. dense5: a dense 5 x 5 x 5 m block field at 0.1 m (50^3 voxels), corner to corner;
2. default: config/worlds/default.json, from its start to its goal;
3. grid100: a 10 x 10 x 10 m scene at 0.1 m (100^3 voxels), corner to corner.

Per scene: map build time, the compiled A* and Dijkstra (best of several runs after the kernels
are loaded), the baseline measured in the same run (a textbook A* with heapq, dicts and the
same graph: 26 neighbours without corner cutting, Euclidean costs and heuristic), expanded
nodes, path costs (must be equal) and the speed-up ratio; line-of-sight pruning time. On dense5
also scipy.sparse.csgraph's compiled Dijkstra including building the same graph explicitly (the
alternative the issue names; too big to build at 100^3). Kernel compile time is measured cold
in a subprocess with an empty numba cache, and warm (loading the cache).

    .venv/bin/python benchmarks/planner.py [--quick]

Prints the figures and writes benchmarks/results/planner.json. Timings are wall times on a
shared machine: compare the ratios, not the absolute numbers, between runs.
"""
from __future__ import annotations

import argparse
import heapq
import itertools
import math
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_WORLD = ROOT / 'config' / 'worlds' / 'default.json'
RESOLUTION_M = 0.1
MARGIN_M = 0.2
FAST_REPEATS = 5       # best of, for the compiled search
BASELINE_REPEATS = 3   # best of, for the baseline on the small scenes (once on grid100)
COST_TOLERANCE = 1e-9  # relative: equal path costs
SPEEDUP_TARGET = 20.0  # the requirement on the 100^3 grid
SEARCH_BYTES_PER_VOXEL = 8 + 4 + 1 + 1  # cost, heap slot, entry direction, padded free grid

from common import write_results  # noqa: E402
from quad_planner import kernels  # noqa: E402
from quad_world.occupancy import OccupancyMap  # noqa: E402
from quad_planner.pruning import prune  # noqa: E402
from quad_planner.search import plan  # noqa: E402
from quad_world.world import Block, World, load_world  # noqa: E402


# -- scenes ---------------------------------------------------------------------------------------

def block_field(seed: int, size_m: float, count: int, max_width_m: float) -> World:
    """Pillars from the floor and floating slabs, uniformly placed, seeded."""
    rng = np.random.default_rng(seed)
    blocks = []
    for index in range(count):
        low = rng.uniform(0.0, size_m - 0.5, 3)
        width = rng.uniform(0.2, max_width_m, 2)
        if index % 3:  # two thirds are pillars standing on the floor
            low[2] = 0.0
            height = rng.uniform(0.4, 1.0) * size_m
        else:
            height = rng.uniform(0.1, 0.4)
        high = np.minimum(low + [width[0], width[1], height], size_m)
        blocks.append(Block(np.stack([low, high], axis=1).ravel()))
    return World(bounds=[0, size_m, 0, size_m, 0, size_m], blocks=tuple(blocks))


def free_corner(grid: OccupancyMap, corner) -> np.ndarray:
    """The free voxel centre nearest to `corner` [m] (the scenes' start and goal)."""
    free = np.argwhere(~grid.occupied)
    centres = grid.center_of(free)
    return centres[np.argmin(np.linalg.norm(centres - corner, axis=1))]


def scenes(quick: bool):
    dense = block_field(seed=5, size_m=5.0, count=60, max_width_m=0.8)
    yield 'dense5', dense, None, None
    default = load_world(DEFAULT_WORLD)
    yield 'default', default, default.start, default.goal
    if not quick:
        yield 'grid100', block_field(seed=1, size_m=10.0, count=80, max_width_m=1.5), None, None


# -- baselines ------------------------------------------------------------------------------------

def move_box(di: int, dj: int, dk: int) -> tuple:
    """The voxels besides the start the move (di, dj, dk) touches: every corner of the box it
    spans. The search allows no corner cutting, so a move needs all of them free."""
    box = itertools.product(*[(0, d) if d else (0,) for d in (di, dj, dk)])
    return tuple(offset for offset in box if offset != (0, 0, 0))


STEPS = [(di, dj, dk, math.sqrt(di * di + dj * dj + dk * dk), move_box(di, dj, dk))
         for di, dj, dk in itertools.product((-1, 0, 1), repeat=3) if (di, dj, dk) != (0, 0, 0)]


def heapq_astar(occupied: np.ndarray, start: tuple, goal: tuple):
    """A textbook A*: heapq open list, dict costs and parents, a closed set; the same graph as
    the search (26 neighbours, no corner cutting). Returns (cost in voxel edges or None,
    expanded nodes, path)."""
    nx, ny, nz = occupied.shape
    free = (~occupied).ravel().tolist()
    gi, gj, gk = goal
    cost = {start: 0.0}
    parent = {}
    closed = set()
    heap = [(math.dist(start, goal), 0.0, start)]
    expanded = 0
    while heap:
        _, g, node = heapq.heappop(heap)
        if node in closed:
            continue
        closed.add(node)
        expanded += 1
        if node == goal:
            path = [node]
            while path[-1] != start:
                path.append(parent[path[-1]])
            return g, expanded, path[::-1]
        i, j, k = node
        for di, dj, dk, step, box in STEPS:
            a, b, c = i + di, j + dj, k + dk
            if not (0 <= a < nx and 0 <= b < ny and 0 <= c < nz):
                continue
            neighbour = (a, b, c)
            if neighbour in closed or not all(free[((i + oi) * ny + j + oj) * nz + k + ok]
                                              for oi, oj, ok in box):
                continue
            new_cost = g + step
            if new_cost < cost.get(neighbour, math.inf):
                cost[neighbour] = new_cost
                parent[neighbour] = node
                estimate = math.sqrt((a - gi) ** 2 + (b - gj) ** 2 + (c - gk) ** 2)
                heapq.heappush(heap, (new_cost + estimate, new_cost, neighbour))
    return None, expanded, []


def csgraph_dijkstra(grid: OccupancyMap, start_cell, goal_cell):
    """scipy's compiled Dijkstra on the explicit graph of the search (26-connected, no corner
    cutting): (cost [voxel edges], graph build time [s], solve time [s], edges)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra
    began = time.perf_counter()
    free = ~grid.occupied
    shape = np.array(grid.shape)
    cells = np.argwhere(free)
    rows, cols, weights = [], [], []
    for di, dj, dk, step, box in STEPS:
        target = cells + (di, dj, dk)
        inside = np.all((target >= 0) & (target < shape), axis=1)
        source, target = cells[inside], target[inside]
        ok = np.ones(len(source), dtype=bool)
        for offset in box:
            ok &= free[tuple((source + offset).T)]
        rows.append(np.ravel_multi_index(tuple(source[ok].T), grid.shape))
        cols.append(np.ravel_multi_index(tuple(target[ok].T), grid.shape))
        weights.append(np.full(int(ok.sum()), step))
    size = int(np.prod(shape))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(size, size)).tocsr()
    built = time.perf_counter()
    source = np.ravel_multi_index(tuple(start_cell), grid.shape)
    target = np.ravel_multi_index(tuple(goal_cell), grid.shape)
    distances = dijkstra(graph, indices=source, min_only=True)
    solved = time.perf_counter()
    return float(distances[target]), built - began, solved - built, int(graph.nnz)


# -- measurements ---------------------------------------------------------------------------------

def best_of(repeats: int, function):
    times, result = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - began)
    return min(times), result


def measure_scene(name, world, start, goal, baseline_repeats):
    began = time.perf_counter()
    grid = OccupancyMap.from_world(world, RESOLUTION_M, MARGIN_M)
    _ = grid.padded_free
    map_time = time.perf_counter() - began
    if start is None:
        start = free_corner(grid, world.low)
        goal = free_corner(grid, world.high)
    fast = {}
    for algorithm in ('astar', 'dijkstra'):
        seconds, result = best_of(FAST_REPEATS, lambda: plan(grid, start, goal, algorithm))
        fast[algorithm] = dict(time_s=seconds, expanded_nodes=result.expanded_nodes,
                               cost_m=result.cost_m, cells=len(result.cells))
    found = plan(grid, start, goal)
    pruning_time, pruned = best_of(FAST_REPEATS, lambda: prune(grid, found.points))
    start_cell = tuple(int(v) for v in grid.index_of(start)[0])
    goal_cell = tuple(int(v) for v in grid.index_of(goal)[0])
    baseline_time, (baseline_cost, baseline_expanded, _) = best_of(
        baseline_repeats, lambda: heapq_astar(grid.occupied, start_cell, goal_cell))
    baseline_cost_m = baseline_cost * grid.resolution
    equal = all(abs(fast[a]['cost_m'] - baseline_cost_m) <= COST_TOLERANCE * baseline_cost_m
                for a in fast)
    figures = dict(
        shape=list(grid.shape), voxels=int(grid.occupied.size),
        occupied_fraction=float(grid.occupied.mean()), start=list(map(float, start)),
        goal=list(map(float, goal)), map_time_s=map_time, search=fast,
        baseline=dict(time_s=baseline_time, expanded_nodes=baseline_expanded,
                      cost_m=baseline_cost_m),
        costs_equal=equal, speedup_astar=baseline_time / fast['astar']['time_s'],
        speedup_dijkstra=baseline_time / fast['dijkstra']['time_s'],
        pruning=dict(time_s=pruning_time, waypoints=len(pruned.waypoints),
                     waypoints_length_m=pruned.length_m, path_length_m=found.length_m),
        search_memory_mb=SEARCH_BYTES_PER_VOXEL * np.prod(np.array(grid.shape) + 2) / 1e6)
    if name == 'dense5':
        cost, build, solve, edges = csgraph_dijkstra(grid, start_cell, goal_cell)
        figures['csgraph_dijkstra'] = dict(
            build_time_s=build, solve_time_s=solve, edges=edges,
            cost_m=cost * grid.resolution,
            ratio_to_astar=(build + solve) / fast['astar']['time_s'])
    return figures


COLD_COMPILE = '''
import time
began = time.perf_counter()
from quad_planner import kernels
imported = time.perf_counter()
compile_s = kernels.warm_up()
print(imported - began, compile_s)
'''


def compile_times():
    """(cold compile [s] with an empty numba cache, warm load [s] from the project's cache)."""
    kernels.warm_up()  # make sure the project's cache is filled
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        output = subprocess.run([sys.executable, '-c', COLD_COMPILE], env=env, check=True,
                                capture_output=True, text=True, timeout=600).stdout.split()
    warm = subprocess.run([sys.executable, '-c', COLD_COMPILE], check=True,
                          capture_output=True, text=True, timeout=600).stdout.split()
    return float(output[1]), float(warm[1]), float(warm[0])


def report(name, figures):
    search, baseline = figures['search'], figures['baseline']
    print(f'\n{name}: {"x".join(map(str, figures["shape"]))} voxels, '
          f'{100 * figures["occupied_fraction"]:.1f}% occupied, map built in '
          f'{1e3 * figures["map_time_s"]:.1f} ms')
    print(f'  {"search":<22}{"time [ms]":>12}{"expanded":>12}{"cost [m]":>14}')
    for label, row in (('A* (numba)', search['astar']), ('Dijkstra (numba)',
                                                         search['dijkstra']),
                       ('A* (heapq baseline)', baseline)):
        print(f'  {label:<22}{1e3 * row["time_s"]:>12.2f}{row["expanded_nodes"]:>12}'
              f'{row["cost_m"]:>14.6f}')
    print(f'  speed-up vs baseline: A* {figures["speedup_astar"]:.1f}x, Dijkstra '
          f'{figures["speedup_dijkstra"]:.1f}x; equal costs: {figures["costs_equal"]}')
    pruning = figures['pruning']
    print(f'  line-of-sight pruning: {1e3 * pruning["time_s"]:.3f} ms, '
          f'{search["astar"]["cells"]} cells -> {pruning["waypoints"]} waypoints, '
          f'{pruning["path_length_m"]:.3f} m -> {pruning["waypoints_length_m"]:.3f} m')
    print(f'  search memory: {figures["search_memory_mb"]:.1f} MB '
          f'({SEARCH_BYTES_PER_VOXEL} B per voxel)')
    if 'csgraph_dijkstra' in figures:
        cs = figures['csgraph_dijkstra']
        print(f'  scipy csgraph Dijkstra: graph {1e3 * cs["build_time_s"]:.1f} ms '
              f'({cs["edges"]} edges) + solve {1e3 * cs["solve_time_s"]:.1f} ms = '
              f'{cs["ratio_to_astar"]:.1f}x the numba A*; cost {cs["cost_m"]:.6f} m')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--quick', action='store_true', help='skip the 100^3 scene')
    args = parser.parse_args(argv)
    cold, warm, import_s = compile_times()
    print(f'kernels: cold compile {cold:.2f} s, load from cache {warm:.3f} s '
          f'(import {import_s:.2f} s)')
    results = dict(machine=platform.platform(), python=platform.python_version(),
                   compile=dict(cold_s=cold, cached_s=warm, import_s=import_s), scenes={})
    for name, world, start, goal in scenes(args.quick):
        repeats = 1 if name == 'grid100' else BASELINE_REPEATS
        results['scenes'][name] = measure_scene(name, world, start, goal, repeats)
        report(name, results['scenes'][name])
    print()
    write_results('planner', results)
    failures = [name for name, f in results['scenes'].items() if not f['costs_equal']]
    if 'grid100' in results['scenes'] and \
            results['scenes']['grid100']['speedup_astar'] < SPEEDUP_TARGET:
        failures.append(f'grid100 speed-up below {SPEEDUP_TARGET:g}x')
    if failures:
        print(f'FAILED: {", ".join(failures)}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
